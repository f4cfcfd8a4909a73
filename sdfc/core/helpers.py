"""The numpy evaluation of every GLSL helper the compiled lines call, by name
(``HELPERS``): the helpers of ``shaders/`` translated by ``sdfc.core.formulas``, read
on first use.  The numpy reference runs the lines with them; the acceleration
grids use them to bound their members while building."""

from __future__ import annotations

from collections.abc import Callable, Iterator, MutableMapping

import numpy as np

from .formulas import numpy_helpers


class _Helpers(MutableMapping):
    """Helper name -> numpy callable; ``max`` is GLSL's built-in on two floats.
    An entry set here (a test putting a broken helper in place) overrides the
    translation until it is deleted."""

    def __init__(self) -> None:
        self._own: dict[str, Callable] = {"max": np.maximum}

    def __setitem__(self, name: str, fn: Callable) -> None:
        self._own[name] = fn

    def __delitem__(self, name: str) -> None:
        if name in self._own:
            del self._own[name]
        elif name in numpy_helpers():
            pass  # the translation stays: deleting restores it
        else:
            raise KeyError(name)

    def __getitem__(self, name: str) -> Callable:
        found = self._own.get(name)
        return numpy_helpers()[name] if found is None else found

    def _names(self) -> dict[str, None]:
        return {**dict.fromkeys(numpy_helpers()), **dict.fromkeys(self._own)}

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __len__(self) -> int:
        return len(self._names())


HELPERS: MutableMapping[str, Callable] = _Helpers()
