"""Running a batch of render jobs, with nothing lost.

``run(plan, executor)`` renders the jobs of a ``manifest.Plan`` on one of three
executors and writes a JSON report:

- ``InProcess``: this process, one EGL context;
- ``Processes(n, devices)``: n worker processes started with the ``spawn``
  method (an EGL context must never be forked), each with its own context,
  pinned round-robin to ``devices`` on a machine with several GPUs;
- ``Dask(address)``: the workers of a Dask distributed cluster.

Workers live for the whole batch, so each compiles a scene topology once and
re-renders every other frame by uniforms only.  Every file is written under a
temporary name and renamed when complete; Ctrl-C or SIGTERM stops the workers,
removes their temporary files and still writes the report; the temporary files
of a killed process (SIGKILL, out of memory) are removed by the next run.
``resume=True`` skips the jobs whose files all exist and are complete.  A job
that fails is reported with its error and the others go on.  SIGUSR1 to the
batch process or to one of its workers prints the stack of each of its threads
to standard error, for a batch that seems stuck (``show_stacks_on_sigusr1``).
"""

from __future__ import annotations

import faulthandler
import json
import multiprocessing
import os
import signal
import socket
import sys
import tempfile
import threading
import time
import uuid
from collections import OrderedDict, deque
from collections.abc import Callable, Iterator
from concurrent.futures import (
    FIRST_COMPLETED,
    Future,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    wait,
)
from concurrent.futures.process import BrokenProcessPool
from datetime import UTC, datetime
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import numpy as np
from msgspec import Struct
from msgspec.structs import replace
from tqdm import tqdm

from ..core import files, outputs
from ..core.errors import (
    BatchError,
    GLContextError,
    SdfcError,
    UsageError,
    catch_sigterm,
    one_line,
    restore_sigterm,
    stopping_signal,
)
from ..gl import runner as gl
from ..scene import Animation
from .manifest import Job, Plan, Sequence, check_report

DIED = "its worker process died (killed, or out of memory)"
# How long the workers of a broken pool have to end on their own (their jobs
# stop at SIGTERM and remove their temporary files) before they are killed.
REAP_SECONDS = 10.0


# ------------------------------------------------------------------ one job
_ANIMATIONS: OrderedDict[str, Animation] = OrderedDict()
_STOPPING = False


def run_job(job: Job) -> dict:
    """Render one job and write its files; never raises for a failed job (the
    result says ``"status": "failed"`` and why)."""
    result, image = render_job(job)
    return result if image is None else write_job(job, result, image)


def render_job(job: Job) -> tuple[dict, dict | None]:
    """The first half of ``run_job``: the job's result so far and its images (None
    if it failed)."""
    if _STOPPING:
        raise SystemExit(143)
    result = _result(job, "failed")
    if job.error is not None:
        result["error"] = job.error
        return result, None
    t0 = time.perf_counter()
    try:
        anim = _animation(job)
        scene = anim.scene(job.time)
        w, h = job.size or (scene.settings.width, scene.settings.height)
        t1 = time.perf_counter()
        before = _programs() if job.backend == "gl" else 0
        image = scene.render(w, h, backend=job.backend,
                             curvature=outputs.needs_curvature(job.aovs),
                             geometry=outputs.needs_geometry(job.aovs))
        result["compiled"] = _programs() - before if job.backend == "gl" else 0
        t2 = time.perf_counter()
        result["timings"] = {"load_s": round(t1 - t0, 6), "render_s": round(t2 - t1, 6)}
        result["depth_range"] = job.depth_range or (0.0, scene.settings.max_distance)
        result["curvature_scale"] = scene.settings.curvature_scale
        return result, image
    except Exception as exc:
        _failed(result, exc)
        return result, None


def write_job(job: Job, result: dict, image: dict) -> dict:
    """The second half of ``run_job``: encode and write the job's files."""
    t0 = time.perf_counter()
    depth_range = result.pop("depth_range")
    curvature_scale = result.pop("curvature_scale")
    try:
        for aov, path in job.outputs:
            data = outputs.encode(aov, image, job.bits, depth_range, job.compression,
                                  curvature_scale)
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            files.write_bytes(path, data)
    except Exception as exc:
        _failed(result, exc)
        return result
    timings = result["timings"]
    timings["write_s"] = round(time.perf_counter() - t0, 6)
    timings["total_s"] = round(sum(timings.values()), 6)
    result.update(status="ok", hit=round(float(image["hit"].mean()), 6),
                  steps=round(float(image["steps"].mean()), 3))
    return result


def _failed(result: dict, exc: Exception) -> None:
    result["status"] = "failed"
    if isinstance(exc, GLContextError):
        result.update(error=str(exc), fatal=True)
    elif isinstance(exc, SdfcError):
        result["error"] = str(exc)
    elif isinstance(exc, MemoryError):
        result["error"] = "out of memory"
    else:  # a bug, a full disk or a driver failure: report it, go on with the rest
        result["error"] = f"{type(exc).__name__}: {exc}".strip()


def _result(job: Job, status: str, error: str | None = None) -> dict:
    return {"index": job.index, **job.describe(), "status": status, "error": error,
            "outputs": dict(job.outputs), "timings": {}, "compiled": 0,
            "worker": f"{socket.gethostname()}:{os.getpid()}"}


def _animation(job: Job) -> Animation:
    """The job's scene data, parsed once per worker (frames of a variant share it)."""
    anim = _ANIMATIONS.get(job.key)
    if anim is None:
        anim = Animation(job.data, job.source, os.path.dirname(os.path.abspath(job.source)))
        _ANIMATIONS[job.key] = anim
        while len(_ANIMATIONS) > 32:
            _ANIMATIONS.popitem(last=False)
    else:
        _ANIMATIONS.move_to_end(job.key)
    return anim


def _programs() -> int:
    return gl.program_count()


# ------------------------------------------------------------------ executors
class InProcess:
    """Runs the jobs one after the other in this process; a job's files are
    encoded and written on a thread of their own while the next frame renders."""

    name = "this process"

    def __init__(self, device: int | None = None) -> None:
        if device is not None:
            os.environ["SDFC_DEVICE"] = str(device)

    def run(self, jobs: list[Job]) -> Iterator[dict]:
        """Yield each job's result as it completes, in order."""
        # Leaving the with block (even on Ctrl-C) waits for the files in hand.
        with ThreadPoolExecutor(1, thread_name_prefix="sdfc-write") as writer:
            queued: deque[Future] = deque()
            for job in jobs:
                result, image = render_job(job)
                if image is None:
                    queued.append(Future())
                    queued[-1].set_result(result)
                else:
                    queued.append(writer.submit(write_job, job, result, image))
                while queued and (len(queued) > 2 or queued[0].done()):
                    yield queued.popleft().result()
            while queued:
                yield queued.popleft().result()

    def abort(self) -> None:
        """Stop at once (nothing but the file writer runs in the background here)."""

    def close(self) -> None:
        """Release what the executor holds."""


def show_stacks_on_sigusr1() -> None:
    """SIGUSR1 makes this process print every thread's Python stack to its
    standard error (the descriptor, whatever ``sys.stderr`` is now) and go on,
    where the platform has the signal and the process a standard error."""
    stream = sys.__stderr__
    if not hasattr(signal, "SIGUSR1") or stream is None:
        return
    try:
        faulthandler.register(signal.SIGUSR1, file=stream, all_threads=True)
    except (OSError, ValueError):  # no descriptor behind it
        pass


def _init_worker(devices: tuple[int, ...], counter: Any, parent: int) -> None:
    """A worker process's start: the parent handles Ctrl-C; SIGTERM ends the job at
    hand cleanly (temporary files removed); SIGUSR1 shows its stacks; pick this
    worker's device."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _stop)
    show_stacks_on_sigusr1()
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True,
                     name="sdfc-parent-watch").start()
    if devices:
        with counter.get_lock():
            i = counter.value
            counter.value += 1
        os.environ["SDFC_DEVICE"] = str(devices[i % len(devices)])
    np.seterr(all="ignore")


def _exit_with_parent(parent: int) -> None:
    """End this worker when the batch process ``parent`` is gone (killed with
    SIGKILL, say, perhaps before this worker had started): an orphan would
    otherwise wait for work forever.  The next run removes a temporary file it
    may leave."""
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)


def _stop(signum: int, frame: Any) -> None:
    global _STOPPING
    _STOPPING = True
    raise SystemExit(128 + signum)


class Processes:
    """Runs the jobs on ``workers`` processes (spawned, each with its own EGL
    context); ``devices`` pins them round-robin to EGL devices."""

    def __init__(self, workers: int, devices: tuple[int, ...] = ()) -> None:
        if workers < 1:
            raise UsageError(f"--jobs: expected a number of processes >= 1, got {workers}")
        self.workers = workers
        self.devices = tuple(devices)
        self.name = f"{workers} worker processes" + (
            f" on devices {', '.join(map(str, self.devices))}" if self.devices else "")
        self._ctx = multiprocessing.get_context("spawn")
        self._counter = self._ctx.Value("i", 0)
        self._pool: ProcessPoolExecutor | None = None

    def _new_pool(self, jobs: int | None = None) -> ProcessPoolExecutor:
        """A pool of ``self.workers`` processes, or fewer where there are fewer
        ``jobs`` for them (each worker starts at once)."""
        if self._pool is not None:  # broken: a worker died
            self._reap()
            self._pool.shutdown(wait=True, cancel_futures=True)
        workers = self.workers if jobs is None else max(1, min(self.workers, jobs))
        self._pool = ProcessPoolExecutor(workers, mp_context=self._ctx,
                                         initializer=_init_worker,
                                         initargs=(self.devices, self._counter, os.getpid()))
        # Every worker and the pool's manager thread started before the first
        # job, so that the manager watches all the workers from its first wait.
        # Spawned on demand, the worker a submit starts can join after the
        # manager has listed those it waits on: its death then wakes nothing (a
        # hang where it held the result queue's lock, see _reap).
        for start in ("_launch_processes", "_start_executor_manager_thread"):
            getattr(self._pool, start, lambda: None)()
        return self._pool

    def run(self, jobs: list[Job]) -> Iterator[dict]:
        """Yield each job's result as it completes.  When a worker dies, the jobs it
        may have held are run again one at a time, so that only the job that kills
        its worker is reported as failed."""
        pending = deque(jobs)
        pool = self._pool or self._new_pool(len(jobs))
        while pending:
            inflight: dict = {}
            suspects: list[Job] = []
            broken = False
            while (pending or inflight) and not broken:
                while pending and len(inflight) < 2 * self.workers:
                    job = pending.popleft()
                    try:
                        inflight[pool.submit(run_job, job)] = job
                    except BrokenProcessPool:  # it broke since the last look
                        pending.appendleft(job)
                        broken = True
                        break
                if not inflight:
                    continue
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                for future in done:
                    job = inflight.pop(future)
                    try:
                        yield future.result()
                    except BrokenProcessPool:
                        suspects.append(job)
                        broken = True
                    except Exception as exc:
                        yield _result(job, "failed", f"{type(exc).__name__}: {exc}")
            if not broken:
                break
            # The pool is broken: collect what it still held, run those jobs again
            # one at a time in a new pool (a new one again after each death), then
            # go on with the rest.
            wait(inflight)
            for future, job in inflight.items():
                try:
                    yield future.result()
                except BrokenProcessPool:
                    suspects.append(job)
                except Exception as exc:
                    yield _result(job, "failed", f"{type(exc).__name__}: {exc}")
            left = len(pending) + len(suspects)  # the jobs a new pool has yet to run
            pool = self._new_pool(left)
            for job in sorted(suspects, key=lambda j: j.index):
                try:
                    yield pool.submit(run_job, job).result()
                except BrokenProcessPool:
                    yield _result(job, "failed", DIED)
                    pool = self._new_pool(left)
                left -= 1

    def _reap(self) -> None:
        """End every process of the broken pool.  The pool's own thread asks them
        to (SIGTERM) and waits until none is alive, but a worker killed while it
        sent a result back holds the result queue's lock for good: a sibling
        that then sends its own waits on that lock forever (and the SystemExit
        of SIGTERM only makes it try again), and so would the pool's shutdown.
        Those still alive after ``REAP_SECONDS`` are killed: their jobs run
        again, and the batch's last sweep removes a temporary file one leaves."""
        children = list((getattr(self._pool, "_processes", None) or {}).values())
        deadline = time.monotonic() + REAP_SECONDS
        for child in children:
            child.join(timeout=max(0.0, deadline - time.monotonic()))
        for child in children:
            if child.is_alive():
                child.kill()
                child.join(timeout=5)

    def abort(self) -> None:
        """Stop the workers now: each removes the temporary file it was writing."""
        if self._pool is None:
            return
        # The pool's own processes (not any other child of this process).
        children = list((getattr(self._pool, "_processes", None) or {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for child in children:
            child.terminate()
        for child in children:
            child.join(timeout=10)
            if child.is_alive():
                child.kill()
                child.join(timeout=5)

    def close(self) -> None:
        """Shut the worker processes down."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


_GL_THREAD: ThreadPoolExecutor | None = None
_GL_LOCK = threading.Lock()


def _on_gl_thread(fn: Callable, *args: Any) -> Any:
    """Run ``fn`` on this process's one GL thread (an EGL context is current on the
    thread that made it; Dask runs tasks on a pool of threads)."""
    global _GL_THREAD
    with _GL_LOCK:
        if _GL_THREAD is None:
            _GL_THREAD = ThreadPoolExecutor(1, thread_name_prefix="sdfc-gl")
    return _GL_THREAD.submit(fn, *args).result()


def dask_task(job: Job, data: dict) -> dict:
    """The Dask task of one job: render it on the worker's GL thread, where the
    compiled programs of earlier tasks stay warm."""
    return _on_gl_thread(run_job, replace(job, data=data))


class Dask:
    """Runs the jobs on a Dask distributed cluster (``tcp://HOST:PORT`` of its
    scheduler).  Workers write the files themselves: the output folder must be
    the same path on every worker (a shared file system)."""

    def __init__(self, address: str, timeout: float = 30.0) -> None:
        try:
            from distributed import Client
        except ImportError:
            raise UsageError("--scheduler needs Dask: pip install 'sdfc[dask]'") from None
        _check_reachable(address)
        try:
            self.client = Client(address, timeout=timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise UsageError(f"--scheduler {address}: cannot reach the Dask scheduler "
                             f"({exc})") from None
        self.address = address
        self.name = f"Dask at {address}"
        self._futures: list = []

    def run(self, jobs: list[Job]) -> Iterator[dict]:
        """Yield each job's result as it completes."""
        from distributed import as_completed

        token = uuid.uuid4().hex[:12]
        scattered: dict[str, Any] = {}
        by_future = {}
        for job in jobs:
            data = None
            if job.data is not None:
                if job.key not in scattered:
                    scattered[job.key] = self.client.scatter([job.data], hash=False)[0]
                data = scattered[job.key]
            future = self.client.submit(dask_task, replace(job, data=None), data,
                                        key=f"sdfc-{token}-{job.index}", pure=False)
            by_future[future] = job
        self._futures = list(by_future)
        for future in as_completed(self._futures, loop=self.client.loop):
            job = by_future[future]
            try:
                yield future.result()
            except Exception as exc:  # KilledWorker, a lost worker, a cancelled task
                text = str(exc) or type(exc).__name__
                yield _result(job, "failed", f"the Dask task failed: {text}")

    def abort(self) -> None:
        """Cancel the tasks not yet done (running ones finish their files)."""
        if self._futures:
            self.client.cancel(self._futures)

    def close(self) -> None:
        """Disconnect from the scheduler."""
        self.client.close()


def _check_reachable(address: str) -> None:
    """Fail at once, with a clear message, when nothing listens at a tcp:// address
    (Dask itself would retry until its timeout)."""
    parts = urlsplit(address if "://" in address else f"tcp://{address}")
    if parts.scheme != "tcp":
        return
    try:
        port = parts.port
    except ValueError:
        port = None
    if not parts.hostname or port is None:
        raise UsageError(f"--scheduler: expected tcp://HOST:PORT, got {address!r}")
    try:
        socket.create_connection((parts.hostname, port), timeout=10).close()
    except OSError as exc:
        raise UsageError(f"--scheduler {address}: cannot reach the Dask scheduler "
                         f"({exc.strerror or exc})") from None


# ------------------------------------------------------------------ progress
class Progress:
    """A tqdm bar (count, rate, ETA) on a terminal, a log line per job otherwise,
    nothing but failures with ``quiet``."""

    def __init__(self, total: int, quiet: bool = False, stream: Any = None) -> None:
        self.stream = stream or sys.stderr
        self.total = total
        self.count = 0
        self.bar = None
        self.quiet = quiet
        if not quiet and hasattr(self.stream, "isatty") and self.stream.isatty():
            self.bar = tqdm(total=total, unit="frame", desc="sdfc batch", file=self.stream,
                            dynamic_ncols=True)

    def update(self, result: dict) -> None:
        """Count one finished (or skipped) job."""
        self.count += 1
        failed = result["status"] == "failed"
        line = f"[{self.count}/{self.total}] {result['id']}: {result['status']}"
        if failed:
            line += f": {result['error']}"
        elif result["timings"]:
            line += f" ({result['timings']['total_s']:.2f} s)"
        if self.bar is not None:
            if failed:
                self.bar.write(f"sdfc: {line}", file=self.stream)
            self.bar.update(1)
        elif failed or not self.quiet:
            print(f"sdfc: {line}", file=self.stream, flush=True)

    def note(self, text: str) -> None:
        """A line about the batch (not a job)."""
        if self.bar is not None:
            self.bar.write(f"sdfc: {text}", file=self.stream)
        elif not self.quiet:
            print(f"sdfc: {text}", file=self.stream, flush=True)

    def warn(self, text: str) -> None:
        """A line about a failure that is not a job's: shown even when quiet."""
        if self.bar is not None:
            self.bar.write(f"sdfc: {text}", file=self.stream)
        else:
            print(f"sdfc: {text}", file=self.stream, flush=True)

    def close(self) -> None:
        """Remove the bar."""
        if self.bar is not None:
            self.bar.close()


# ------------------------------------------------------------------ the batch
class Outcome(Struct):
    """What a batch did: the report (as written), and how it ended."""

    report: dict
    report_path: str | None
    failed: int
    fatal: str | None = None
    interrupted: int | None = None  # the signal number

    @property
    def exit_code(self) -> int:
        """0 all done; 3 no GL context; 5 some jobs failed; 128 + signal if stopped."""
        if self.interrupted is not None:
            return 128 + self.interrupted
        if self.fatal is not None:
            return GLContextError.exit_code
        return BatchError.exit_code if self.failed else 0


def run(plan: Plan, executor: Any = None, *, resume: bool = False,
        progress: Progress | None = None, report_path: str | None = None,
        shard: str | None = None) -> Outcome:
    """Run every job of ``plan`` (see the module docstring); the report goes to
    ``report_path`` (default: the plan's), always, even when interrupted."""
    files.sync_wanted()  # a malformed $SDFC_SYNC stops the batch before any job
    executor = executor or InProcess()
    report_path = report_path or plan.report
    started = datetime.now(UTC)
    wall_start = time.time()
    t0 = time.perf_counter()
    jobs = list(plan.jobs)
    results: dict[int, dict] = {}
    folders = sorted({str(Path(p).parent) for j in jobs for _, p in j.outputs}
                     | {str(Path(s.output).parent) for s in plan.sequences})
    for folder in folders:
        files.sweep(folder)
    todo = []
    for job in jobs:
        if resume and job.outputs and all(outputs.is_complete(p) for _, p in job.outputs):
            results[job.index] = _result(job, "skipped")
        else:
            todo.append(job)
    progress = progress or Progress(len(jobs), quiet=True)
    for index in results:
        progress.update(results[index])
    fatal = None
    interrupted = None
    crashed: Exception | None = None
    previous = catch_sigterm()
    sequences: list[dict] = []
    stream = executor.run(todo)
    try:
        try:
            for result in stream:
                results[result["index"]] = result
                progress.update(result)
                if result.get("fatal"):
                    fatal = result["error"]
                    executor.abort()
                    break
            if fatal is None:
                sequences = [_assemble(seq, results, resume, progress)
                             for seq in plan.sequences]
        except KeyboardInterrupt as exc:
            interrupted = stopping_signal(exc)
            progress.note("interrupted: stopping the workers")
            executor.abort()
        except Exception as exc:  # the executor itself broke: report, then re-raise
            crashed = exc
            executor.abort()
        finally:
            stream.close()  # a stream left early finishes the files it holds
            executor.close()
    finally:
        restore_sigterm(previous)
        progress.close()
        for folder in folders:
            files.sweep(folder)
    if interrupted is not None or fatal is not None or crashed is not None:
        _salvage(jobs, results, wall_start)
    rows = []
    for job in jobs:
        rows.append(results.get(job.index) or _result(job, "not run"))
    counts = {s: sum(1 for r in rows if r["status"] == s)
              for s in ("ok", "skipped", "failed", "not run")}
    failed = counts["failed"] + sum(1 for s in sequences if s["status"] == "failed")
    status = ("interrupted" if interrupted is not None else "no GL context" if fatal
              else f"executor failed: {type(crashed).__name__}: {crashed}" if crashed
              else "failed" if failed else "ok")
    report = {
        "status": status,
        "manifest": plan.source,
        "executor": getattr(executor, "name", type(executor).__name__),
        "shard": shard,
        "started": started.isoformat(timespec="seconds"),
        "wall_s": round(time.perf_counter() - t0, 3),
        "summary": {"jobs": len(rows), **{k.replace(" ", "_"): v for k, v in counts.items()},
                    "sequences": len(sequences),
                    "programs_compiled": sum(r.get("compiled", 0) for r in rows),
                    "workers": len({r["worker"] for r in rows
                                    if r["status"] == "ok" and r["worker"]})},
        "jobs": [{k: v for k, v in r.items() if k not in ("index", "fatal")} for r in rows],
        "sequences": sequences,
    }
    if report_path:
        written = _write_report(report_path, report, progress)
        if written != report_path:
            failed += 1  # the report is part of the batch's output
            report_path = written
    if crashed is not None:
        raise crashed
    return Outcome(report, report_path, failed, fatal, interrupted)


def _write_report(path: str, report: dict, progress: Progress) -> str | None:
    """Write the report at ``path``; when it cannot be written there (a read-only
    folder, a full disk, a file that is not an earlier report), in the temporary
    folder instead, saying so: the path written, or None."""
    text = json.dumps(report, indent=1) + "\n"
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        check_report(path)
        files.write_text(path, text)
        return path
    except (SdfcError, OSError) as exc:
        reason = str(exc) if isinstance(exc, SdfcError) else (exc.strerror or str(exc))
    fallback = os.path.join(tempfile.gettempdir(),
                            f"sdfc-report-{os.getpid()}-{int(time.time())}.json")
    try:
        files.write_text(fallback, text)
    except (SdfcError, OSError):
        progress.warn(f"error: cannot write the report to {one_line(path)} ({one_line(reason)})"
                      " nor to the temporary folder")
        return None
    progress.warn(f"error: cannot write the report to {one_line(path)} ({one_line(reason)}); "
                  f"wrote it to {fallback}")
    return fallback


def _salvage(jobs: list[Job], results: dict[int, dict], since: float) -> None:
    """After an interruption: a job without a result whose files are all complete
    and were written by this run (modified since ``since``, the run's start) was
    finished when the batch stopped; report it as done, not as "not run"."""
    for job in jobs:
        if job.index in results or not job.outputs:
            continue
        try:
            done = all(outputs.is_complete(p) and os.stat(p).st_mtime >= since - 0.05
                       for _, p in job.outputs)
        except OSError:
            done = False
        if done:
            row = _result(job, "ok")
            row["worker"] = None
            row["note"] = "finished when the batch stopped (its files are complete)"
            results[job.index] = row


def _assemble(seq: Sequence, results: dict[int, dict], resume: bool,
              progress: Progress) -> dict:
    """Make one video or contact sheet from its colour frames on disk."""
    row = {"kind": seq.kind, "output": seq.output, "frames": len(seq.frames),
           "status": "failed", "error": None}
    statuses = [results.get(i, {}).get("status") for i in seq.members]
    bad = sum(1 for s in statuses if s not in ("ok", "skipped"))
    if bad:
        row["error"] = f"{bad} of its {len(statuses)} frames failed"
        progress.warn(f"{seq.output}: not made: {row['error']}")
        return row
    if resume and all(s == "skipped" for s in statuses) and outputs.is_complete(seq.output):
        row["status"] = "skipped"
        return row
    t0 = time.perf_counter()
    try:
        frames = [outputs.read_rgb8(path) for _, path in seq.frames]
        if seq.kind == "video":
            data = outputs.video(frames, Path(seq.output).suffix.lower(), seq.fps)
        else:
            data = outputs.contact_sheet(frames, [f"frame {n}" for n, _ in seq.frames],
                                         seq.columns, seq.width)
        Path(seq.output).parent.mkdir(parents=True, exist_ok=True)
        files.write_bytes(seq.output, data)
    except SdfcError as exc:
        row["error"] = str(exc)
    except (OSError, ValueError, RuntimeError) as exc:
        row["error"] = f"{type(exc).__name__}: {exc}"
    else:
        row.update(status="ok", seconds=round(time.perf_counter() - t0, 3))
        progress.note(f"wrote {seq.output} ({len(frames)} frames)")
    if row["error"]:
        progress.warn(f"{seq.output}: failed: {row['error']}")
    return row


