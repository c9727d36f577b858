"""A small parameter-sweep engine: points in, results out, on a local process pool or on Ray.

A sweep is a list of *points* (dicts of JSON-able parameters) and a top-level, picklable function
``fn(point) -> dict``. :func:`run_sweep` evaluates ``fn`` on every point and returns the results in
the order of the points.

- **Backends.** ``local`` (default): a :class:`concurrent.futures.ProcessPoolExecutor` with the
  ``spawn`` start method, embedded, nothing to start. ``ray``: one Ray task per point, on an existing
  cluster (``address="ray://..."`` or ``"auto"``) or on a local Ray started in-process with
  ``num_cpus=workers`` (and shut down afterwards). Every worker runs numba on one thread, so the
  parallelism is over points, never inside one.
- **Results file.** With ``results_path`` each result is appended as it completes, one JSON line per
  point (``{"key", "fn", "point", "result", "wall_s", "sum"}``), flushed and fsynced. The key is the
  sha1 of the point's sorted, compact JSON (:func:`point_key`), so it is stable across runs and
  machines; ``sum`` is the sha256 of the rest of the line (:func:`line_checksum`). A rerun reads the
  file and only computes the points without a valid line: an interrupted sweep loses nothing. Lines
  that cannot be read (torn by a kill, not UTF-8, not JSON) or whose checksum does not match (edited
  or damaged) are ignored with one warning, so their points are computed again. One file holds the
  results of one function (lines written by another are ignored), and a point's key says nothing
  about the code version: put it into the points (``viscogym reproduce`` does) or delete the file
  after changing ``fn``. One process may write a file at a time; ``viscogym reproduce`` locks its
  output folder.
- **Workers.** Pool workers ignore Ctrl-C: on an interrupt (or any error) the parent ends them at
  once and re-raises. They end themselves when the parent dies, even by SIGKILL (Linux
  ``PR_SET_PDEATHSIG``, and a thread that watches the parent pid). The pool starts them with
  ``spawn``: numba's OpenMP threading layer does not survive a fork. On Ray, an interrupt force-cancels
  the pending tasks; resume in a new Ray session (a new process, as after Ctrl-C), not in the same
  one: Ray 2.61 can lease the next task to a worker that its force cancel is still killing, and that
  task then fails with WorkerCrashedError (3 to 7 of 20 interrupt-and-resume cycles in one session,
  none of 20 with a new session between; neither retries nor a graceful cancel avoid it).
- **Determinism.** Results are reduced to plain JSON types (:func:`plain`: floats, ints, bools,
  strings, lists, dicts; numpy scalars and arrays converted; NaN and infinities become ``None``), and
  a fresh result is passed through the same JSON round trip as a stored one, so a deterministic
  ``fn`` gives bit-identical results on every backend and on a rerun from the file. (Across machines
  with different CPUs numba may compile different instructions; bit-identity is then not promised.)
- **Progress.** A tqdm bar counts points done (stored ones included) and estimates the time left from
  the points computed in this run.

Example::

    from viscogym.reproduce.sweep import run_sweep
    results = run_sweep(my_fn, [{"alpha": a} for a in (0.1, 0.2)], results_path="out/sweep.jsonl")
"""
from __future__ import annotations

import concurrent.futures as cf
import ctypes
import hashlib
import json
import math
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
import warnings
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence

from viscogym.utils import files

BACKENDS = ("local", "ray")
SINGLE_THREAD_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                     "MKL_NUM_THREADS": "1"}


class SweepConfigError(ValueError):
    """Arguments a sweep cannot run with: a worker count below 1, a Ray address nobody answers at,
    a results file that cannot be read. The message is one line naming the value."""


class SweepError(RuntimeError):
    """A point's function raised; ``point`` and ``key`` name it. Finished results are kept."""

    def __init__(self, point: dict, key: str, cause: BaseException):
        self.point, self.key = point, key
        super().__init__(f"sweep point {json.dumps(point, sort_keys=True)[:300]} (key {key[:12]}) failed: "
                         f"{type(cause).__name__}: {cause}")


class SweepResults(list):
    """The results in input order (a list), with ``computed`` (points evaluated in this run),
    ``reused`` (points read from the results file) and ``wall_s`` (seconds of this run)."""

    computed: int = 0
    reused: int = 0
    wall_s: float = 0.0


# --------------------------------------------------------------------------------- plain values
def plain(value: Any) -> Any:
    """``value`` as plain JSON types: numpy scalars to float/int/bool, arrays and tuples to lists,
    dict keys to strings, non-finite floats to None. Raises TypeError for anything else."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    try:  # numpy without importing it here
        import numpy as np
    except ImportError:  # pragma: no cover
        np = None
    if np is not None:
        if isinstance(value, np.bool_):
            return bool(value)
        if isinstance(value, np.integer):
            return int(value)
        if isinstance(value, np.floating):
            return plain(float(value))
        if isinstance(value, np.ndarray):
            return plain(value.tolist())
    raise TypeError(f"sweep values must be JSON-able, got {type(value).__name__}: {value!r}")


def _dumps(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def roundtrip(value: Any) -> Any:
    """The value exactly as it reads back from a results file."""
    return json.loads(_dumps(plain(value)))


def point_key(point: dict) -> str:
    """Stable key of a point: sha1 of its sorted, compact JSON."""
    return hashlib.sha1(_dumps(plain(point)).encode()).hexdigest()


def line_checksum(record: dict) -> str:
    """sha256 of a results line's canonical JSON without its ``sum``: key, function, point (with the
    code fingerprint when the caller puts one there), result and wall time."""
    return hashlib.sha256(_dumps({k: v for k, v in record.items() if k != "sum"}).encode()).hexdigest()


def function_name(fn: Callable) -> str:
    return f"{getattr(fn, '__module__', '?')}:{getattr(fn, '__qualname__', repr(fn))}"


# --------------------------------------------------------------------------------- results file
class ResultsFile:
    """Append-only JSON-lines store of finished points (see the module docstring)."""

    def __init__(self, path: str | os.PathLike, fn_name: str):
        self.path = Path(path)
        self.fn_name = fn_name

    def load(self) -> dict[str, Any]:
        """Results by key. Lines of other functions are skipped. Unreadable lines (a torn last line
        from an interrupted write, bytes that are not UTF-8 JSON) and lines whose checksum does not
        match are skipped with one warning; the next append starts a fresh line."""
        out: dict[str, Any] = {}
        unreadable = wrong = 0
        if not os.path.lexists(self.path):
            return out
        if os.path.islink(self.path):      # appending would write through it, to wherever it points
            raise SweepConfigError(f"{self.path}: is a symbolic link; expected the sweep's results file (or none)")
        try:   # bounded, a regular file only (a symlink to /dev/zero or a FIFO is refused, never read)
            data = files.read_bytes(self.path, "results file", RESULTS_FILE_LIMIT)
        except files.UserFileError as err:
            raise SweepConfigError(f"{err}; expected a JSON-lines file (or none)") from None
        for raw in data.splitlines():
            if not raw.strip():
                continue
            try:  # UnicodeDecodeError is a ValueError
                rec = json.loads(raw.decode("utf-8"))
                key, result, ok = rec["key"], rec["result"], rec.get("sum") == line_checksum(rec)
            except (ValueError, KeyError, TypeError, RecursionError):
                unreadable += 1
                continue
            if not ok:
                wrong += 1
            elif rec.get("fn", self.fn_name) == self.fn_name:
                out[key] = result
        if unreadable or wrong:
            what = [f"{wrong} line(s) whose checksum does not match (edited or damaged)"] if wrong else []
            what += [f"{unreadable} unreadable line(s) (an interrupted write, or not UTF-8 JSON)"] if unreadable else []
            warnings.warn(f"{self.path}: skipped {' and '.join(what)}; points without a valid line are computed again",
                          RuntimeWarning, stacklevel=3)
        return out

    def append(self, key: str, point: dict, result: Any, wall_s: float) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        rec = roundtrip({"key": key, "fn": self.fn_name, "point": point, "result": result,
                         "wall_s": round(float(wall_s), 6)})
        line = _dumps({**rec, "sum": line_checksum(rec)})
        fd = files.open_own(self.path, os.O_RDWR | os.O_CREAT | os.O_APPEND, "results file")
        with os.fdopen(fd, "a+b") as fh:
            fh.seek(0, os.SEEK_END)
            if fh.tell():
                fh.seek(-1, os.SEEK_END)
                if fh.read(1) != b"\n":  # a torn line from an interrupted write: start afresh
                    fh.write(b"\n")
            fh.write(line.encode("utf-8") + b"\n")
            fh.flush()
            os.fsync(fh.fileno())


# --------------------------------------------------------------------------------- workers
def _single_thread() -> None:
    for name, value in SINGLE_THREAD_ENV.items():
        os.environ[name] = value
    if "numba" in sys.modules:  # already imported with more threads: use one (thread-local setting)
        import numba
        # and leave its pool size as it was: every compilation rereads NUMBA_NUM_THREADS and raises
        # if it changed once the threads run (a cold cache compiles in the workers)
        os.environ["NUMBA_NUM_THREADS"] = str(numba.config.NUMBA_NUM_THREADS)
        numba.set_num_threads(1)


PR_SET_PDEATHSIG = 1   # linux/prctl.h


def _worker_init(parent: int) -> None:
    """Set-up of a pool worker: one numba thread, Ctrl-C left to the parent, exit when it dies."""
    _single_thread()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
    if os.getppid() != parent:  # the parent died before that took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True, name="watch-parent").start()


def _watch_parent(parent: int) -> None:
    """Fallback where PR_SET_PDEATHSIG does not exist: an orphan is re-parented, so its ppid changes."""
    while os.getppid() == parent:
        time.sleep(0.5)
    os._exit(1)


def _call(fn: Callable, point: dict) -> tuple[Any, float]:
    """Run one point in a worker: one numba thread, plain result, wall seconds."""
    _single_thread()
    t0 = time.perf_counter()
    result = fn(point)
    _single_thread()
    return plain(result), time.perf_counter() - t0


def _local_backend(fn, todo, workers, on_done):
    ctx = multiprocessing.get_context("spawn")  # never fork: see the module docstring
    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init,
                                  initargs=(os.getpid(),))
    try:
        futures = {pool.submit(_call, fn, point): (key, point) for key, point in todo}
        for fut in cf.as_completed(futures):
            key, point = futures[fut]
            try:
                result, wall = fut.result()
            except Exception as err:
                raise SweepError(point, key, err) from err
            on_done(key, point, result, wall)
    except BaseException:
        # stop now: a running point's result would be thrown away anyway (Python < 3.14 has no
        # public way to end the workers)
        for proc in list((pool._processes or {}).values()):
            proc.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


RESULTS_FILE_LIMIT = 256 * 1024 * 1024
"""Largest results file read back (bytes): some hundred thousand points of the paper's sweeps."""
RAY_ADDRESSES = "expected host:port of a running Ray cluster (its GCS, port 6379 by default), ray://host:10001 or auto"
RAY_TRIES = "RAY_gcs_server_port_wait_time_s"
HTTP2_PREFACE = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes.fromhex("000000040000000000")  # + empty SETTINGS


def check_address(address: str | None, timeout: float = 5.0) -> None:
    """Refuse a Ray address that does not answer like a gRPC server (Ray's GCS and Ray Client are)
    within ``timeout`` seconds: ray.init would retry for minutes. "auto", "local" and None are left
    to Ray."""
    if address in (None, "auto", "local"):
        return
    host, _, port = address.split("://", 1)[-1].rstrip("/").rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise SweepConfigError(f"Ray address {address!r}: {RAY_ADDRESSES}")
    try:
        with socket.create_connection((host.strip("[]"), int(port)), timeout=timeout) as sock:
            sock.sendall(HTTP2_PREFACE)
            reply = sock.makefile("rb").read(9)   # an HTTP/2 server's first frame is its SETTINGS
    except OSError as err:
        raise SweepConfigError(f"Ray address {address}: no answer ({err.strerror or err}); {RAY_ADDRESSES}") from None
    if len(reply) < 9 or reply[3] != 0x04:
        raise SweepConfigError(f"Ray address {address}: something answers there, but not as Ray does (no HTTP/2); "
                               f"{RAY_ADDRESSES}")


def _ray_backend(fn, todo, workers, address, on_done):
    check_address(address)
    try:
        import ray
    except ImportError as err:  # pragma: no cover
        raise RuntimeError("the ray backend needs ray: pip install 'viscogym[sweep]'") from err
    started = False
    if not ray.is_initialized():
        if address:
            # something answers there, but maybe not Ray: Ray tries once a second, 20 times by default
            users = os.environ.get(RAY_TRIES)
            os.environ[RAY_TRIES] = users or "5"
            try:
                ray.init(address=address, runtime_env={"env_vars": dict(SINGLE_THREAD_ENV)})
            except ConnectionError as err:
                raise SweepConfigError(f"Ray address {address}: {err}; {RAY_ADDRESSES}") from None
            finally:
                if users is None:
                    del os.environ[RAY_TRIES]
        else:
            ray.init(num_cpus=workers, include_dashboard=False,
                     runtime_env={"env_vars": dict(SINGLE_THREAD_ENV)})
        started = True
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(_call)
        refs = {task.remote(fn, point): (key, point) for key, point in todo}
        pending = list(refs)
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    key, point = refs[ref]
                    try:
                        result, wall = ray.get(ref)
                    except Exception as err:
                        raise SweepError(point, key, getattr(err, "cause", None) or err) from err
                    on_done(key, point, result, wall)
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
    finally:
        if started:
            ray.shutdown()


# --------------------------------------------------------------------------------- entry point
def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover
        return max(1, os.cpu_count() or 1)


def run_sweep(fn: Callable[[dict], dict], points: Sequence[dict], *, results_path: str | os.PathLike | None = None,
              backend: str = "local", workers: int | None = None, address: str | None = None,
              progress: bool = True, desc: str = "sweep",
              on_result: Callable[[dict, Any], None] | None = None,
              check: Callable[[dict, Any], str | None] | None = None) -> SweepResults:
    """Evaluate ``fn`` on every point and return the results in input order.

    ``results_path``: the JSON-lines file results are appended to as they complete, and read from
    on a rerun (points already there are not recomputed). ``backend``: "local" or "ray".
    ``workers``: processes (local) or CPUs of a Ray started here (default: the CPUs available).
    ``address``: an existing Ray cluster. ``on_result(point, result)`` is called after each new result
    has been stored; an exception it raises stops the sweep (unfinished points are cancelled, stored
    ones kept). Points with equal keys are evaluated once. A point whose ``fn`` raises stops the sweep
    with :class:`SweepError`; unusable arguments raise :class:`SweepConfigError`. ``check(point,
    result)``: why a stored result cannot be one of ``point`` (a line's checksum shows damage, not a
    crafted line), or None; such results are computed again, with one warning.
    """
    if backend not in BACKENDS:
        raise SweepConfigError(f"backend {backend!r}: expected one of {BACKENDS}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SweepConfigError(f"workers {workers!r}: expected an integer >= 1, or None for all CPUs")
    t0 = time.perf_counter()
    points = list(points)
    keys = [point_key(p) for p in points]
    store = ResultsFile(results_path, function_name(fn)) if results_path is not None else None
    known: dict[str, Any] = store.load() if store else {}
    if check is not None:
        misfits = {}
        for key, point in zip(keys, points):
            reason = check(plain(point), known[key]) if key in known else None
            if reason:
                misfits[key] = reason
                del known[key]
        if misfits:
            warnings.warn(f"{results_path}: {len(misfits)} stored result(s) do not fit their point (e.g. "
                          f"{next(iter(misfits.values()))}); they are computed again", RuntimeWarning, stacklevel=2)
    todo, seen = [], set()
    for key, point in zip(keys, points):
        if key not in known and key not in seen:
            seen.add(key)
            todo.append((key, plain(point)))
    unique = len(set(keys))
    reused = unique - len(todo)
    workers = min(workers or default_workers(), max(1, len(todo)))

    from tqdm.auto import tqdm
    bar = tqdm(total=unique, initial=reused, desc=desc, unit="pt", disable=not progress, smoothing=0.05,
               dynamic_ncols=True)
    computed = 0

    def on_done(key, point, result, wall):
        nonlocal computed
        result = roundtrip(result)
        if store:
            store.append(key, point, result, wall)
        known[key] = result
        computed += 1
        bar.update(1)
        if on_result is not None:
            on_result(point, result)

    try:
        if todo:
            if backend == "local":
                _local_backend(fn, todo, workers, on_done)
            else:
                _ray_backend(fn, todo, workers, address, on_done)
    finally:
        bar.close()
    out = SweepResults(known[k] for k in keys)
    out.computed, out.reused, out.wall_s = computed, reused, time.perf_counter() - t0
    return out


def run_points_serially(fn: Callable[[dict], dict], points: Iterable[dict]) -> list:
    """Evaluate ``fn`` in this process, with the same plain-JSON reduction (for debugging)."""
    return [roundtrip(fn(p)) for p in points]
