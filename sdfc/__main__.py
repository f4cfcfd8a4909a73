"""The ``sdfc`` command's process: ``python -m sdfc`` and the ``sdfc`` script.

sdfc runs numpy's work on threads of its own (``sdfc.core.threads``) and keeps
its matrix products under OpenBLAS's threshold for threads, so OpenBLAS's own
threads would only cost their start (up to a tenth of a second of a command on
a busy machine) and spin beside llvmpipe's: the command asks for one, unless
OPENBLAS_NUM_THREADS says otherwise.  Set before anything imports numpy.

The imports make objects that live as long as the process, among which the
garbage collector finds nothing to free: it is off while they load (some 70
collections, 15-20 ms of a command) and leaves them out of its later walks
(``gc.freeze``).
"""

import gc
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

gc.disable()
try:
    from .cli import run  # noqa: E402
finally:
    gc.freeze()
    gc.enable()

if __name__ == "__main__":
    run()
