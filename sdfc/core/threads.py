"""The process's worker threads for numpy work cut into independent parts
(numpy releases the GIL in its loops): the reference evaluator's blocks of
points; a mesh's sample positions, marching cubes and STL records."""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from typing import TypeVar

from . import lazy
from .errors import UsageError, one_line

futures = lazy.module("concurrent.futures")  # with the first pool: not on a render's path

T = TypeVar("T")
R = TypeVar("R")

# The most worker threads $SDFC_NUMPY_THREADS may ask for.
MAX_THREADS = 256
_workers: dict[int, tuple[futures.ThreadPoolExecutor | None, int]] = {}


def _workers_here() -> tuple[futures.ThreadPoolExecutor | None, int]:
    """This process's pool and its thread count: $SDFC_NUMPY_THREADS threads,
    default the CPU count, no pool for one.  One pool per process id: a
    forked child has none of its parent's threads."""
    pid = os.getpid()
    if pid not in _workers:
        raw = os.environ.get("SDFC_NUMPY_THREADS", "").strip()
        if raw and not (raw.isdigit() and 0 < int(raw) <= MAX_THREADS):
            raise UsageError(f"SDFC_NUMPY_THREADS must be a whole number from 1 to "
                             f"{MAX_THREADS}, got {one_line(raw)!r}")
        count = int(raw) if raw else (os.cpu_count() or 1)
        _workers.clear()
        workers = futures.ThreadPoolExecutor(count, "sdfc-numpy") if count > 1 else None
        _workers[pid] = (workers, count)
    return _workers[pid]


def pool() -> futures.ThreadPoolExecutor | None:
    """The worker threads (None for one: work runs in the calling thread)."""
    return _workers_here()[0]


def threads() -> int:
    """How many threads ``parallel_map`` runs on."""
    return _workers_here()[1]


def parallel_map(fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
    """``map(fn, items)`` on the pool's threads (in this thread without one)."""
    p = pool()
    return p.map(fn, items) if p is not None else map(fn, items)


def map_ahead(fn: Callable[[T], R], items: Iterable[T], ahead: int = 0) -> Iterator[R]:
    """``map(fn, items)`` in order on the pool's threads with at most ``ahead``
    items (default twice the threads) done or under way before they are
    taken: a stream of large results in bounded memory, made while the
    caller consumes the earlier ones."""
    p = pool()
    if p is None:
        yield from map(fn, items)
        return
    ahead = ahead or 2 * threads()
    pending: deque = deque()
    for item in items:
        pending.append(p.submit(fn, item))
        if len(pending) >= ahead:
            yield pending.popleft().result()
    while pending:
        yield pending.popleft().result()


def spans(n: int, least: int = 1024, most: int | None = None) -> list[tuple[int, int]]:
    """0..n cut into a span per thread (none shorter than ``least`` but for a
    single one; more spans where one would be longer than ``most``), in order."""
    parts = max(1, min(threads(), n // least), -(-n // most) if most else 1)
    cuts = [n * k // parts for k in range(parts + 1)]
    return [(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a]


def each_span(fn: Callable[[int, int], object], n: int) -> None:
    """``fn(a, b)`` for each of ``spans(n)`` on the threads, back when all are done."""
    for _ in parallel_map(lambda span: fn(*span), spans(n)):
        pass
