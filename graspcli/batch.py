"""Batch analysis: every spec under some paths → one batch result file, a summary, nothing lost.

Roles:

* **workers** run :func:`analyze_chunk` on a few specs at a time: spec text →
  :func:`graspcli.spec.load_spec` (each spec) → :func:`graspcli.pipeline.analyze_many` (the
  chunk's specs of one structure analyzed as one stack per analyzer) + provenance → the
  result trees stacked by structure (:class:`graspcli.io.batchfile.Stack`), or with
  ``per_spec`` the bytes of one HDF5 result file per spec (written with
  :func:`graspcli.io.hdf5.write_result` into a private scratch folder). Workers need no
  access to the spec folder or OUTDIR, so a Dask cluster needs no shared file system;
* the **coordinator** (:func:`run_batch`, the ``graspcli batch`` process) discovers the specs,
  hashes them, skips the ones already done (``resume``), hands the rest to a
  :class:`concurrent.futures.Executor` — a local :class:`~concurrent.futures.ProcessPoolExecutor`
  (:class:`LocalBackend`) or ``dask.distributed``'s ``Client(ADDRESS).get_executor()``
  (:class:`DaskBackend`), one code path — and is the only process that writes into OUTDIR:
  ``results.h5`` (every spec's results, :mod:`graspcli.io.batchfile`), ``summary.csv`` and
  ``summary.h5``, together and atomically (temporary files, fsync, renames) at the end; with
  ``per_spec`` each spec's file as it arrives, then the two summaries.

Interruption: SIGINT and SIGTERM only set a flag (the workers ignore SIGINT, so a terminal's
Ctrl-C reaches the coordinator alone); the coordinator stops submitting, cancels what has not
started, waits for the specs in progress and writes their results, then the summary, and
exits with 128 + the signal number. A second signal stops the waiting. Since no file is ever
written in place, every result under OUTDIR is complete, and ``resume`` skips each spec whose
result exists (in results.h5, or its own file with ``per_spec``) with the same spec sha256,
graspcli version and format version.

A worker that dies (a killed Dask worker, a crashed local process) loses no spec: Dask
reschedules its tasks itself; a broken local pool is replaced and the specs it held are
submitted again (at most :data:`MAX_ATTEMPTS` times each).
"""

from __future__ import annotations

import csv
import glob
import io
import math
import os
import platform
import signal
import tempfile
import threading
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, CancelledError, Executor, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator, Sequence

import h5py
import numpy as np

from graspcli import FORMAT_VERSION, __version__, pipeline
from graspcli.errors import ExitStatus, GraspcliError, NumericalError, ResultFileError, SpecError
from graspcli.errors import describe_os_error
from graspcli.io import batchfile
from graspcli.io.atomic import os_error, replacing_all, temporary_prefix, write_bytes
from graspcli.io.hdf5 import write_result
from graspcli.results import Array, Group, units_text
from graspcli.spec import load_spec, read_source

__all__ = ["SpecFile", "SpecTask", "Row", "Outcome", "BatchReport", "BatchSetupError", "LocalBackend",
           "DaskBackend", "discover", "analyze_task", "analyze_chunk", "run_batch", "summary_rows", "file_rows",
           "key_figure", "SUMMARY_COLUMNS", "SPEC_SUFFIXES"]

SPEC_SUFFIXES = (".yaml", ".yml")
SUMMARY_CSV = "summary.csv"
SUMMARY_H5 = "summary.h5"
#: Times one spec is handed to a worker before a worker failure is recorded as its error.
MAX_ATTEMPTS = 3
#: Times a broken local pool is replaced before the batch gives up on the rest.
MAX_RESTARTS = 5
#: Columns of summary.csv, in order (docs/batch.md describes each).
SUMMARY_COLUMNS = ("spec", "output", "spec_sha256", "analyzer", "status", "verdict", "key_figure",
                   "key_figure_path", "key_figure_units", "wall_time_s", "resumed", "error")
#: Statuses of a spec; the first is success.
STATUSES = ("ok", "invalid", "numerical", "error", "not run")

# Where workers build a result file before sending its bytes: tmpfs when there is one, since
# the file is read back at once and the fsync of write_result is wasted there.
_SCRATCH_BASE = "/dev/shm" if os.path.isdir("/dev/shm") and os.access("/dev/shm", os.W_OK) else None


class BatchSetupError(GraspcliError):
    """The batch cannot start: paths, output folder, scheduler (exit status 2)."""

    exit_status = ExitStatus.INVALID_INPUT


# --- discovery -------------------------------------------------------------------------


@dataclass(frozen=True)
class SpecFile:
    """A spec found by :func:`discover`: its path as shown, and its result path under OUTDIR."""

    source: str  # the path as found (the PATH argument joined with the relative path)
    output: str  # POSIX path relative to OUTDIR: the relative path with the suffix .h5 ("" with an error)
    error: str = ""  # why the entry cannot be read (an unreadable folder): it is reported invalid


def discover(paths: Sequence[str]) -> list[SpecFile]:
    """The specs under ``paths``, in order: each PATH's files sorted by relative path.

    A folder is searched recursively for ``*.yaml`` / ``*.yml`` (hidden files and folders
    skipped) and its specs keep their path relative to it; a file is taken as it is (relative
    path: its name); a glob (``*``, ``?``, ``[``, ``**``) is expanded and each match treated
    so, relative to the glob's leading folder. A folder that cannot be listed is an entry
    with an ``error`` (reported invalid, the others analyzed); so is a symbolic link loop
    (when read). Raises SpecError for a path that matches nothing and BatchSetupError when no
    spec is found or two specs would write one result.
    """
    found: list[SpecFile] = []
    seen: set[Path] = set()
    for given in paths:
        if glob.has_magic(given):
            matches = sorted(glob.glob(given, recursive=True))
            if not matches:
                raise SpecError("no file or folder matches this pattern", file=given)
            base = _static_prefix(given)
            entries = [(m, base) for m in matches]
        else:
            if not os.path.exists(given):
                raise SpecError("no such file or folder", file=given)
            entries = [(given, given if os.path.isdir(given) else os.path.dirname(given))]
        for path, base in entries:
            if os.path.isdir(path):
                files = _spec_files_under(path)
            elif not glob.has_magic(given) or path.endswith(SPEC_SUFFIXES):
                files = [path]  # a file named on the command line is taken whatever its suffix
            else:
                files = []
            for f in files:
                if isinstance(f, SpecFile):  # a folder that could not be listed
                    found.append(f)
                    continue
                try:
                    resolved = Path(f).resolve()
                except (OSError, RuntimeError):  # a symbolic link loop: reading it will say so
                    resolved = Path(os.path.abspath(f))
                if resolved in seen:
                    continue
                seen.add(resolved)
                rel = Path(os.path.relpath(f, base or "."))
                found.append(SpecFile(f, rel.with_suffix(".h5").as_posix()))
    if not any(not s.error for s in found):
        unreadable = "".join(f"; {s.source}: {s.error}" for s in found)
        raise BatchSetupError(f"no *.yaml or *.yml spec under {', '.join(paths)}{unreadable}")
    by_output: dict[str, str] = {}
    for s in found:
        if s.error:
            continue
        other = by_output.setdefault(s.output, s.source)
        if other != s.source:
            raise BatchSetupError(f"{other} and {s.source} would both write {s.output}; rename one")
    if {SUMMARY_CSV, SUMMARY_H5} & set(by_output):
        raise BatchSetupError(f"a spec named summary.yaml at the top would overwrite {SUMMARY_H5}; rename it")
    return found


def _spec_files_under(folder: str) -> list:
    """Spec paths under ``folder``, and a SpecFile with an error for each folder that cannot
    be listed (os.walk would skip it silently)."""
    out: list = []
    errors: list[SpecFile] = []

    def unreadable(exc: OSError) -> None:
        where = exc.filename if isinstance(exc.filename, str) else folder
        errors.append(SpecFile(where, "", f"cannot read the folder: {exc.strerror or exc}"))

    for dirpath, dirnames, filenames in os.walk(folder, onerror=unreadable):
        dirnames[:] = sorted(d for d in dirnames if not d.startswith("."))
        out += [os.path.join(dirpath, n) for n in sorted(filenames)
                if n.endswith(SPEC_SUFFIXES) and not n.startswith(".")]
    return sorted(out + errors, key=lambda p: Path(os.path.relpath(getattr(p, "source", p), folder)).parts)


def _static_prefix(pattern: str) -> str:
    parts = Path(pattern).parts
    lead = []
    for p in parts[:-1]:
        if glob.has_magic(p):
            break
        lead.append(p)
    return str(Path(*lead)) if lead else ""


# --- the worker side -------------------------------------------------------------------


@dataclass(frozen=True)
class SpecTask:
    """What a worker gets: the spec's text (read by the coordinator) and where it came from."""

    index: int
    source: str
    text: str
    command: str  # the batch command line, for the result's provenance
    result: str = ""  # the result's name in results.h5 (relative path without suffix)
    per_spec: bool = False  # return the result file's bytes instead of the stacked tree


@dataclass
class Row:
    """One analyzer of one spec in the summary: its verdict and key figure."""

    analyzer: str = ""
    verdict: str = ""
    key_figure: float = math.nan
    key_figure_path: str = ""
    key_figure_units: str = ""


@dataclass
class Outcome:
    """What became of one spec."""

    index: int
    status: str  # one of STATUSES
    rows: list[Row] = field(default_factory=list)
    error: str = ""
    wall_time_s: float = math.nan  # loading and analyzing the spec (not writing the file)
    sha256: str = ""
    version: str = ""  # graspcli version that computed it
    data: bytes | None = None  # the result file (status ok, per-spec results, until written)
    resumed: bool = False

    @property
    def failed(self) -> bool:
        return self.status in ("invalid", "numerical", "error")


@dataclass
class ChunkResult:
    """What a worker returns for a chunk of specs: an outcome each, the results stacked."""

    outcomes: list[Outcome]
    stacks: list[batchfile.Stack]


def analyze_chunk(tasks: Sequence[SpecTask]) -> ChunkResult:
    """Analyze a few specs; never raises for a spec's failure (it is that spec's outcome).

    Runs in a worker process. The chunk's specs are loaded one by one and analyzed together
    (:func:`graspcli.pipeline.analyze_many`: specs of the same structure as one stack). The
    results of the successful specs come back stacked by structure (array operations, and far
    less to pickle than a tree per spec); with ``per_spec`` each outcome carries its HDF5 file's
    bytes instead.
    """
    outcomes, named = [], []
    for outcome, root, task in _analyze_all(tasks):
        if root is not None:
            if task.per_spec:
                outcome.data = _result_bytes(root)
            else:
                named.append((task.result, root))
        outcomes.append(outcome)
    return ChunkResult(outcomes, batchfile.stacks_of(named))


def analyze_task(task: SpecTask) -> Outcome:
    """Analyze one spec into its HDF5 result file's bytes (the outcome's ``data``)."""
    ((outcome, root, _),) = _analyze_all([task])
    if root is not None:
        outcome.data = _result_bytes(root)
    return outcome


def _analyze_all(tasks: Sequence[SpecTask]) -> list[tuple[Outcome, Group | None, SpecTask]]:
    """The outcome of each spec and its result tree (None when it failed); never raises.

    A spec's ``wall_time_s`` is its own loading time plus an equal share of the stacked analysis.
    """
    loaded, out = [], {}
    for task in tasks:
        start = time.perf_counter()
        try:
            loaded.append((task, load_spec(task.source, text=task.text), time.perf_counter() - start))
        except Exception as exc:
            out[task.index] = (_failed(task, _status(exc), _message(exc), start), None, task)
    start = time.perf_counter()
    try:
        roots = pipeline.analyze_many([spec for _, spec, _ in loaded])
    except Exception as exc:  # a bug outside the analyzers: every spec of the chunk says so
        roots = [exc] * len(loaded)
    share = (time.perf_counter() - start) / max(len(loaded), 1)
    for (task, spec, load_s), root in zip(loaded, roots):
        t0 = time.perf_counter()
        try:
            if isinstance(root, Exception):
                raise root
            prov = pipeline.provenance(spec, [task.command])
            elapsed = load_s + share + (time.perf_counter() - t0)
            prov.attrs["wall_time_s"] = elapsed
            prov.attrs["pid"] = os.getpid()
            root.children["provenance"] = prov
            rows = summary_rows(root)
        except Exception as exc:
            outcome = _failed(task, _status(exc), _message(exc), t0)
            outcome.wall_time_s += load_s + share
            out[task.index] = (outcome, None, task)
            continue
        out[task.index] = (Outcome(task.index, "ok", rows, wall_time_s=elapsed, sha256=spec.sha256,
                                   version=str(root.attrs.get("graspcli_version", ""))), root, task)
    return [out[task.index] for task in tasks]


def _status(exc: Exception) -> str:
    return "invalid" if isinstance(exc, SpecError) else "numerical" if isinstance(exc, NumericalError) else "error"


def _message(exc: Exception) -> str:
    """What the summary says of a failure; a bug is named as one (the batch goes on)."""
    if isinstance(exc, (SpecError, NumericalError)):
        return str(exc)
    return f"internal error: {type(exc).__name__}: {exc}"


def _failed(task: SpecTask, status: str, message: str, start: float) -> Outcome:
    return Outcome(task.index, status, error=message, wall_time_s=time.perf_counter() - start,
                   sha256=_sha256(task.text))


_scratch: list[str] = []  # the scratch folder a worker is writing in, for exit_with_parent


def _result_bytes(root: Group) -> bytes:
    with tempfile.TemporaryDirectory(prefix="graspcli-batch-", dir=_SCRATCH_BASE) as folder:
        _scratch.append(folder)
        try:
            path = os.path.join(folder, "result.h5")
            write_result(root, path)
            with open(path, "rb") as fh:
                return fh.read()
        finally:
            _scratch.remove(folder)


#: How often a local worker checks that its coordinator is alive (seconds).
PARENT_POLL_S = 0.25


def _init_local_worker() -> None:
    # Ctrl-C in a terminal signals the whole process group: the coordinator alone decides
    # what stops, so a worker finishes the spec it holds.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    exit_with_parent()


def exit_with_parent() -> None:
    """End this worker as soon as the process that started it is gone (``kill -9`` of the
    coordinator): otherwise it would block for ever writing a result nobody reads, holding
    the batch's stdout and stderr open (a CI job waiting for them would hang).

    A daemon thread compares os.getppid() with the parent at start (an orphan is adopted by
    another process), as the main thread may be blocked in a pipe write; portable, unlike
    Linux's PR_SET_PDEATHSIG, which also fires when the parent *thread* ends.
    """
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        import shutil

        for folder in list(_scratch):  # the only files a worker writes
            shutil.rmtree(folder, ignore_errors=True)
        os._exit(1)

    threading.Thread(target=watch, name="graspcli-parent-watch", daemon=True).start()


def _ready() -> int:
    return os.getpid()


# --- summary rows and key figures ------------------------------------------------------


def summary_rows(root: Group) -> list[Row]:
    """A row per analyzer group of a result tree (root children except spec and provenance)."""
    rows = []
    for name, node in root.children.items():
        if name in ("spec", "provenance") or not isinstance(node, Group):
            continue
        path, value, units = key_figure(_GroupView(node))
        rows.append(Row(name, str(node.attrs.get("verdict", "")), value,
                        f"{name}/{path}" if path and not path.startswith("@") else path, units))
    return rows


def file_rows(f: h5py.File) -> list[Row]:
    """:func:`summary_rows` of an open result file, reading only what the rows need."""
    rows = []
    for name, node in f.items():
        if name in ("spec", "provenance") or not isinstance(node, h5py.Group):
            continue
        path, value, units = key_figure(_H5View(node))
        verdict = node.attrs.get("verdict", "")
        rows.append(Row(name, verdict.decode() if isinstance(verdict, bytes) else str(verdict), value,
                        f"{name}/{path}" if path and not path.startswith("@") else path, units))
    return rows


def key_figure(group: "_GroupView | _H5View") -> tuple[str, float, str]:
    """An analyzer's key figure: (path in the group, value, units).

    The group's attr ``margin`` (> 0 where stable, units in ``margin_units``) when it has one;
    else its attr ``key_figure`` names it: a dataset path (its smallest real part is the
    figure) or a number (path ``@key_figure``). Without that attr: the smallest real part of
    the first dataset named ``eigenvalues`` depth-first, in the group's order (for the planar
    analyzers ``grasp/eigenvalues``). No such dataset: ("", nan, "").
    """
    margin = group.attr("margin")
    if isinstance(margin, (int, float, np.number)) and not isinstance(margin, (bool, np.bool_)):
        units = group.attr("margin_units")
        return "@margin", float(margin), units if isinstance(units, str) else ""
    named = group.attr("key_figure")
    if isinstance(named, str) and named:
        found = group.dataset(named)
        if found is None:
            return named, math.nan, ""
        return named.strip("/"), _smallest_real(found[0]), found[1]
    if isinstance(named, (int, float, np.number)) and not isinstance(named, (bool, np.bool_)):
        return "@key_figure", float(named), ""
    for path in group.dataset_paths():
        if path.rsplit("/", 1)[-1] == "eigenvalues":
            data, units = group.dataset(path)
            return path, _smallest_real(data), units
    return "", math.nan, ""


class _GroupView:
    def __init__(self, g: Group):
        self.g = g

    def attr(self, key: str):
        return self.g.attrs.get(key)

    def dataset(self, path: str):
        try:
            node = self.g[path]
        except KeyError:
            return None
        return (node.data, units_text(node.units)) if isinstance(node, Array) else None

    def dataset_paths(self) -> Iterator[str]:
        for path, node in self.g.walk():
            if isinstance(node, Array):
                yield path.lstrip("/")


class _H5View:
    def __init__(self, g: h5py.Group):
        self.g = g

    def attr(self, key: str):
        v = self.g.attrs.get(key)
        if isinstance(v, bytes):
            return v.decode()
        return v.item() if isinstance(v, np.generic) else v

    def dataset(self, path: str):
        node = self.g.get(path.strip("/"))
        if not isinstance(node, h5py.Dataset) or node.dtype.kind not in "biufc":
            return None
        units = node.attrs.get("units", "")
        if isinstance(units, np.ndarray):
            units = np.array([u.decode() if isinstance(u, bytes) else str(u) for u in units.ravel()])
        elif isinstance(units, bytes):
            units = units.decode()
        return node[()], units_text(units)

    def dataset_paths(self) -> Iterator[str]:
        def walk(g: h5py.Group, prefix: str):
            for name, node in g.items():  # creation order: result files are track_order
                if isinstance(node, h5py.Group):
                    yield from walk(node, f"{prefix}{name}/")
                else:
                    yield f"{prefix}{name}"
        yield from walk(self.g, "")


def _smallest_real(data) -> float:
    a = np.asarray(data)
    if a.dtype.kind not in "biufc" or a.size == 0:
        return math.nan
    real = np.real(a).astype(float)
    return math.nan if np.all(np.isnan(real)) else float(np.nanmin(real))


# --- backends --------------------------------------------------------------------------


class LocalBackend:
    """``jobs`` worker processes on this machine (a ProcessPoolExecutor)."""

    def __init__(self, jobs: int | None = None, specs: int | None = None):
        # no more processes than specs: a worker without work is start-up time for nothing
        self.jobs = max(1, min(jobs or _cpu_count(), specs or 1 << 30))
        self.executor: ProcessPoolExecutor | None = None

    def describe(self) -> str:
        return f"{self.jobs} local worker process{'es' if self.jobs != 1 else ''}"

    def start(self) -> Executor:
        self.executor = ProcessPoolExecutor(self.jobs, mp_context=_mp_context(),
                                            initializer=_init_local_worker)
        # Start every worker now, before the caller starts threads (a progress display):
        # forking a process that has threads is unsafe.
        for f in [self.executor.submit(_ready) for _ in range(self.jobs)]:
            f.result()
        return self.executor

    def restart(self) -> Executor:
        if self.executor is not None:
            self.executor.shutdown(wait=False, cancel_futures=True)
        self.executor = ProcessPoolExecutor(self.jobs, mp_context=_mp_context(),
                                            initializer=_init_local_worker)
        return self.executor

    def capacity(self) -> int:
        return self.jobs

    def close(self, wait: bool = True) -> None:
        if self.executor is not None:
            self.executor.shutdown(wait=wait, cancel_futures=True)
            self.executor = None


class DaskBackend:
    """The workers of a Dask cluster, through ``Client(address).get_executor()``.

    The workers need the same graspcli version installed (the coordinator checks the version
    each result reports) but no access to the spec files or OUTDIR.
    """

    def __init__(self, address: str, timeout: float = 20.0):
        self.address = address
        self.timeout = timeout
        self.client = None
        self.executor: Executor | None = None
        self._capacity = (0.0, 1)

    def describe(self) -> str:
        return f"the Dask cluster at {self.address}"

    def start(self) -> Executor:
        try:
            from distributed import Client
        except ImportError:
            raise BatchSetupError("--scheduler needs dask.distributed: pip install 'graspcli[distributed]'") from None
        try:
            self.client = Client(self.address, timeout=self.timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise BatchSetupError(f"cannot reach the Dask scheduler at {self.address}: "
                                  f"{' '.join(str(exc).split()) or type(exc).__name__}") from None
        # pure=False: a spec submitted again after a worker failure must be a new task
        self.executor = self.client.get_executor(pure=False)
        return self.executor

    def restart(self) -> Executor:
        return self.executor  # a Dask executor does not break when a worker dies

    def capacity(self) -> int:
        # the scheduler is asked at most once a second: workers may join or leave
        when, value = self._capacity
        now = time.monotonic()
        if now - when > 1.0 and self.client is not None:
            try:
                value = sum(self.client.nthreads().values())
            except Exception:  # the scheduler is unreachable: the futures will say so
                pass
            self._capacity = (now, value)
        return value

    def close(self, wait: bool = True) -> None:
        if self.executor is not None:
            self.executor.shutdown(wait=False)
            self.executor = None
        if self.client is not None:
            try:
                self.client.close(timeout=5 if wait else 1)
            except Exception:
                pass
            self.client = None


def _cpu_count() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def _mp_context():
    import multiprocessing as mp

    methods = mp.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1:
        # cheapest: the workers inherit this process's imports and HDF5 start-up
        return mp.get_context("fork")
    if "forkserver" in methods:
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(["graspcli.batch"])  # imported once, in the server
        return ctx
    return mp.get_context("spawn")


# --- the coordinator -------------------------------------------------------------------


@dataclass
class BatchReport:
    """The outcome of every spec (in discovery order) and how the batch ended."""

    specs: list[SpecFile]
    outcomes: list[Outcome]
    outdir: Path
    backend: str
    elapsed_s: float
    signal: int | None = None  # the signal that stopped it
    stopped: str = ""  # "fail-fast", "interrupted", or "" when it ran to the end

    def count(self, status: str) -> int:
        return sum(o.status == status for o in self.outcomes)

    @property
    def resumed(self) -> int:
        return sum(o.resumed for o in self.outcomes)

    @property
    def failures(self) -> list[tuple[SpecFile, Outcome]]:
        return [(s, o) for s, o in zip(self.specs, self.outcomes) if o.failed]

    @property
    def exit_status(self) -> int:
        """128 + signal when interrupted; else 2 if any spec was invalid, 1 if any failed
        unexpectedly, 3 if some failed numerically (and none otherwise), 1 if some did not run
        (the workers gave up), 0 otherwise."""
        if self.signal is not None:
            return 128 + self.signal
        statuses = {o.status for o in self.outcomes}
        if "invalid" in statuses:
            return int(ExitStatus.INVALID_INPUT)
        if "error" in statuses:
            return int(ExitStatus.ERROR)
        if "numerical" in statuses:
            return int(ExitStatus.NUMERICAL)
        if "not run" in statuses:
            return int(ExitStatus.ERROR)
        return int(ExitStatus.OK)


class _Stop:
    """Signal handler: the first SIGINT/SIGTERM asks for a clean stop, the next one forces it."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def __call__(self, signum, frame) -> None:
        if self.signum is not None:
            raise KeyboardInterrupt
        self.signum = signum


def run_batch(specs: Sequence[SpecFile], outdir: Path, backend, *, resume: bool = False,
              fail_fast: bool = False, command: str = "graspcli batch", per_spec: bool = False,
              on_start: Callable[[int], None] | None = None,
              on_outcome: Callable[[SpecFile, Outcome, int], None] | None = None,
              on_notice: Callable[[str], None] | None = None) -> BatchReport:
    """Analyze ``specs`` on ``backend`` (LocalBackend / DaskBackend) and write under ``outdir``.

    ``on_start(total)`` is called once the workers are up, ``on_outcome(spec, outcome, done)``
    for every spec as it completes (in completion order), ``on_notice(text)`` for retries and
    waits. Returns the report after writing results.h5 (unless ``per_spec``: a result file per
    spec as each completes), summary.csv and summary.h5 — also when stopped.
    """
    outdir = Path(outdir)
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BatchSetupError(f"cannot create the output folder {str(outdir)!r}: {exc.strerror}") from None
    if not outdir.is_dir():
        raise BatchSetupError(f"the output folder {str(outdir)!r} is not a folder")
    _check_writable_folder(outdir)
    coordinator = _Coordinator(list(specs), outdir, backend, resume, fail_fast, command,
                               on_outcome or (lambda *a: None), on_notice or (lambda *a: None), per_spec)
    stop = _Stop()
    start = time.perf_counter()
    fatal: GraspcliError | None = None
    with _signals_to(stop):
        try:
            coordinator.executor = backend.start()
        except BaseException:
            backend.close(wait=False)
            raise
        try:
            if on_start is not None:
                on_start(len(specs))
            coordinator.run(stop)
        except KeyboardInterrupt:  # a second signal: stop waiting for the specs in progress
            if stop.signum is None:
                stop.signum = signal.SIGINT
        except GraspcliError as exc:  # the workers cannot go on: keep what is done, then say why
            fatal = exc
        finally:
            backend.close(wait=stop.signum is None)
        outcomes = [coordinator.outcomes.get(i) or Outcome(i, "not run") for i in range(len(specs))]
        stopped = "interrupted" if stop.signum is not None else "failed" if fatal else coordinator.stopped
        report = BatchReport(list(specs), outcomes, outdir, backend.describe(), time.perf_counter() - start,
                             stop.signum, stopped)
        # inside the handlers: a signal now cannot leave a temporary file behind
        write_summary(report, command, None if per_spec else coordinator.result_stacks())
        if not per_spec:
            coordinator.remove_parts()
    if fatal is not None:
        raise fatal
    return report


def _check_writable_folder(outdir: Path) -> None:
    """Refuse an output folder no file can be created in, before any spec is analyzed."""
    try:
        fd, probe = tempfile.mkstemp(dir=outdir, prefix=temporary_prefix("graspcli-probe"))
    except OSError as exc:
        raise BatchSetupError(f"cannot write into the output folder {str(outdir)!r}: "
                              f"{describe_os_error(exc)}") from None
    os.close(fd)
    os.unlink(probe)


#: Most specs handed to a worker in one task: enough to pay for the round trip and let the
#: worker stack them, few enough that a lost worker costs little and progress stays smooth.
MAX_CHUNK = 32
#: Seconds between checkpoints: the results that arrived since the last one are written to a
#: part file in OUTDIR/.results.parts, so a coordinator killed outright (kill -9, the OOM
#: killer) loses at most this much work; --resume reads the parts, a complete results.h5
#: replaces them.
CHECKPOINT_S = 10.0
PARTS_FOLDER = ".results.parts"


class _Coordinator:
    def __init__(self, specs, outdir, backend, resume, fail_fast, command, on_outcome, on_notice,
                 per_spec=False):
        self.specs, self.outdir, self.backend = specs, outdir, backend
        self.resume, self.fail_fast, self.command = resume, fail_fast, command
        self.on_outcome, self.on_notice = on_outcome, on_notice
        self.per_spec = per_spec
        self.executor: Executor | None = None
        self.generation = 0
        self.restarts = 0
        self.outcomes: dict[int, Outcome] = {}
        self.attempts: dict[int, int] = {}
        self.tasks: dict[int, SpecTask] = {}
        self.stacks: list[batchfile.Stack] = []  # results of this run (and the resumed ones)
        self.stopped = ""
        self.stop = _Stop()
        self.previous = _previous_batches(outdir) if resume and not per_spec else []
        # rows kept from the previous results.h5 or its parts: (file, structure) → rows
        self.carried: dict[tuple[int, int], list[int]] = {}
        self.checkpointed = 0  # self.stacks[:checkpointed] are in part files
        self.last_checkpoint = time.monotonic()

    def run(self, stop: _Stop) -> None:
        self.stop = stop
        queue = deque(range(len(self.specs)))
        inflight: dict[Future, tuple[list[int], int]] = {}
        idle_since = time.monotonic()
        try:
            while (queue or inflight) and stop.signum is None and not self.stopped:
                self._top_up(queue, inflight)
                if not inflight:
                    continue
                done, _ = wait(list(inflight), timeout=0.2, return_when=FIRST_COMPLETED)
                for fut in done:
                    self._collect(fut, inflight.pop(fut), queue, stopping=False)
                if done:
                    idle_since = time.monotonic()
                    if not self.per_spec and idle_since - self.last_checkpoint >= CHECKPOINT_S:
                        self.checkpoint()
                elif time.monotonic() - idle_since > 30 and self.backend.capacity() == 0:
                    self.on_notice(f"no worker connected to {self.backend.describe()}; waiting")
                    idle_since = time.monotonic()
        finally:
            # Stop: what has not started is cancelled, what runs is awaited and kept.
            for fut in list(inflight):
                if fut.cancel():
                    del inflight[fut]
            while inflight:
                done, _ = wait(list(inflight), timeout=0.2, return_when=FIRST_COMPLETED)
                for fut in done:
                    self._collect(fut, inflight.pop(fut), queue, stopping=True)

    def _top_up(self, queue: deque, inflight: dict) -> None:
        capacity = max(self.backend.capacity(), 1)
        window = max(4 * capacity, 8)
        while queue and len(inflight) < window and not self.stopped and self.stop.signum is None:
            # chunks shrink towards the end so every worker stays busy until the last spec
            size = max(1, min(MAX_CHUNK, len(queue) // (8 * capacity)))
            chunk = []
            while queue and len(chunk) < size:
                i = queue.popleft()
                task = self.tasks.get(i) or self._prepare(i)
                if task is not None:
                    chunk.append(task)
            if not chunk:
                continue
            try:
                fut = self.executor.submit(analyze_chunk, chunk)
            except (BrokenProcessPool, RuntimeError) as exc:
                queue.extendleft(reversed([t.index for t in chunk]))
                self._restart(exc)
                return
            inflight[fut] = ([t.index for t in chunk], self.generation)

    def _prepare(self, i: int) -> SpecTask | None:
        """Read the spec and decide: submit (the task), or done already (resume) / unreadable."""
        spec = self.specs[i]
        if spec.error:
            self._record(Outcome(i, "invalid", error=f"{spec.source}: {spec.error}"))
            return None
        try:
            text, _ = read_source(spec.source)
        except SpecError as exc:
            self._record(Outcome(i, "invalid", error=str(exc)))
            return None
        if self.resume:
            done = (_up_to_date(self.outdir / spec.output, _sha256(text), i, spec.source) if self.per_spec
                    else self._carry(spec, _sha256(text), i))
            if done is not None:
                self._record(done)
                return None
        task = SpecTask(i, spec.source, text, self.command, result_name(spec), self.per_spec)
        self.tasks[i] = task
        return task

    def _carry(self, spec: SpecFile, sha256: str, index: int) -> Outcome | None:
        """The outcome of a spec whose result the previous results.h5 (or a part file of a run
        killed since) holds, if up to date; the newest file that has it decides."""
        name = result_name(spec)
        found = next(((k, bf.by_name[name]) for k, bf in reversed(list(enumerate(self.previous)))
                      if name in bf.by_name and bf.by_name[name].status == "ok"), None)
        if found is None:
            return None
        k, entry = found
        if entry.spec_sha256 != sha256 or entry.structure < 0:
            return None
        root = self.previous[k].tree(entry)
        spec_group = root.children.get("spec")
        if not _read_files_unchanged(spec_group.attrs if isinstance(spec_group, Group) else {}, spec.source):
            return None  # a file the spec reads (its URDF) changed or is gone
        wall = root.children["provenance"].attrs.get("wall_time_s", math.nan) \
            if isinstance(root.children.get("provenance"), Group) else math.nan
        self.carried.setdefault((k, entry.structure), []).append(entry.row)
        return Outcome(index, "ok", summary_rows(root), wall_time_s=float(wall), sha256=sha256,
                       version=__version__, resumed=True)

    def _collect(self, fut: Future, info: tuple[list[int], int], queue: deque, stopping: bool) -> None:
        indices, generation = info
        try:
            result = fut.result()
        except (Exception, CancelledError) as exc:  # the worker, not the specs, failed
            if stopping:
                return  # cancelled by the stop, or lost with it: "not run"
            if isinstance(exc, BrokenProcessPool) and generation == self.generation:
                self._restart(exc)
            reason = f"{type(exc).__name__}: {' '.join(str(exc).split())}".rstrip(": ")
            for i in reversed(indices):
                self.attempts[i] = self.attempts.get(i, 0) + 1
                if self.attempts[i] < MAX_ATTEMPTS and not self.stopped:
                    self.on_notice(f"{self.specs[i].source}: worker failed ({reason}); submitting it again")
                    queue.appendleft(i)
                else:
                    self._record(Outcome(i, "error", error=f"worker failed {self.attempts[i]} times: {reason}"))
            return
        wrong = {o.version for o in result.outcomes if o.status == "ok" and o.version != __version__}
        if not wrong:
            self.stacks += result.stacks
        for outcome in result.outcomes:
            if outcome.status == "ok" and outcome.version != __version__:
                outcome = Outcome(outcome.index, "error",
                                  error=f"computed by graspcli {outcome.version} on the worker; "
                                        f"this is {__version__}: install the same version there")
            elif outcome.status == "ok" and wrong:
                outcome = Outcome(outcome.index, "error", error="computed in a task with results of another "
                                                                "graspcli version: run the batch again")
            elif outcome.status == "ok" and self.per_spec:
                target = self.outdir / self.specs[outcome.index].output
                try:
                    target.parent.mkdir(parents=True, exist_ok=True)
                    write_bytes(target, outcome.data)
                except OSError as exc:
                    outcome = Outcome(outcome.index, "error", error=f"cannot write {target}: {describe_os_error(exc)}")
                outcome.data = None
            self._record(outcome)

    def _record(self, outcome: Outcome) -> None:
        self.outcomes[outcome.index] = outcome
        self.tasks.pop(outcome.index, None)
        self.on_outcome(self.specs[outcome.index], outcome, len(self.outcomes))
        if outcome.failed and self.fail_fast:
            self.stopped = "fail-fast"

    def _restart(self, exc: BaseException) -> None:
        self.restarts += 1
        if self.restarts > MAX_RESTARTS:
            raise GraspcliError(f"the worker pool broke {self.restarts} times (last: {type(exc).__name__}: {exc})")
        self.on_notice(f"worker pool broke ({type(exc).__name__}); starting a new one")
        self.executor = self.backend.restart()
        self.generation += 1

    def checkpoint(self) -> None:
        """Write the results that arrived since the last checkpoint to a part file (atomically;
        a part that cannot be written is skipped: the final results.h5 does not need it)."""
        self.last_checkpoint = time.monotonic()
        new = self.stacks[self.checkpointed:]
        if not new:
            return
        names = {str(n) for st in new for n in st.names}
        entries = [batchfile.Entry(result_name(spec), spec.output, o.sha256, "ok")
                   for spec, o in ((self.specs[i], o) for i, o in self.outcomes.items())
                   if o.status == "ok" and not o.resumed and result_name(spec) in names]
        folder = self.outdir / PARTS_FOLDER
        try:
            folder.mkdir(exist_ok=True)
            part = folder / f"part-{os.getpid()}-{time.time_ns()}.h5"
            batchfile.write_batch(part, entries, batchfile.merge_stacks(new), {"graspcli_version": __version__})
        except OSError as exc:
            self.on_notice(f"checkpoint skipped: {describe_os_error(exc)}")
            return
        self.checkpointed = len(self.stacks)

    def remove_parts(self) -> None:
        """The part files, once a complete results.h5 holds everything they did."""
        import shutil

        shutil.rmtree(self.outdir / PARTS_FOLDER, ignore_errors=True)

    def result_stacks(self) -> list[batchfile.Stack]:
        """Every result of the batch stacked by structure, rows in discovery order."""
        kept = [self.previous[f].stacks[k].take(rows) for (f, k), rows in self.carried.items()]
        order = {result_name(s): i for i, s in enumerate(self.specs)}
        merged = batchfile.merge_stacks(kept + self.stacks)
        return [m.take(np.argsort([order[str(n)] for n in m.names], kind="stable")) for m in merged]


def result_name(spec: SpecFile) -> str:
    """A spec's result name in results.h5: its output path without the ``.h5`` suffix."""
    return spec.output.removesuffix(".h5")


def _previous_batches(outdir: Path) -> "list[batchfile.BatchFile]":
    """What previous runs left in ``outdir``, oldest first: results.h5, then the part files of a
    run killed before it wrote its own; the unreadable ones and those of another version left out."""
    paths = [outdir / batchfile.BATCH_FILE]
    parts = outdir / PARTS_FOLDER
    if parts.is_dir():
        paths += sorted(parts.glob("part-*.h5"), key=lambda p: p.stat().st_mtime_ns)
    found = []
    for path in paths:
        if not path.is_file():
            continue
        try:
            previous = batchfile.BatchFile(path)
        except ResultFileError:
            continue  # unreadable or of another format: its specs are analyzed again
        if previous.attrs.get("graspcli_version") == __version__:
            found.append(previous)
    return found


def _up_to_date(path: Path, sha256: str, index: int, source: str = "") -> Outcome | None:
    """The outcome recorded in an existing result file, if it is of this spec text and version."""
    if not path.is_file():
        return None
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: f.attrs.get(k) for k in ("spec_sha256", "graspcli_version", "format_version")}
            attrs = {k: v.decode() if isinstance(v, bytes) else v for k, v in attrs.items()}
            if (attrs["spec_sha256"] != sha256 or attrs["graspcli_version"] != __version__
                    or attrs["format_version"] != FORMAT_VERSION):
                return None
            if not _files_unchanged(f, source):
                return None
            wall = math.nan
            if isinstance(f.get("provenance"), h5py.Group):
                wall = float(f["provenance"].attrs.get("wall_time_s", math.nan))
            return Outcome(index, "ok", file_rows(f), wall_time_s=wall, sha256=sha256, version=__version__,
                           resumed=True)
    except (OSError, KeyError, ValueError, TypeError):
        return None  # unreadable: analyze again


def _files_unchanged(f, source: str) -> bool:
    """Whether the other files a result's spec read (its hand.urdf) still have the recorded
    sha256; ``urdf_file`` is recorded relative to the spec file ``source``."""
    spec = f.get("spec")
    return _read_files_unchanged(dict(spec.attrs) if isinstance(spec, h5py.Group) else {}, source)


def _read_files_unchanged(spec_attrs: dict, source: str) -> bool:
    """:func:`_files_unchanged` from the attrs of a result's ``spec`` group."""
    import hashlib

    recorded = spec_attrs.get("urdf_sha256")
    if recorded is None:
        return True
    name = spec_attrs.get("urdf_file", "")
    name = name.decode() if isinstance(name, bytes) else str(name)
    recorded = recorded.decode() if isinstance(recorded, bytes) else str(recorded)
    path = Path(source).parent / name if source and source != "-" else Path(name)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest() == recorded
    except OSError:
        return False  # moved or unreadable: analyze again


def _sha256(text: str) -> str:
    import hashlib

    return hashlib.sha256(text.encode("utf-8")).hexdigest()


class _signals_to:
    """Route SIGINT and SIGTERM to ``handler`` (main thread only; restored on exit)."""

    def __init__(self, handler: _Stop):
        self.handler = handler
        self.saved: dict[int, object] = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.saved[sig] = signal.signal(sig, self.handler)
        return self

    def __exit__(self, *exc):
        for sig, previous in self.saved.items():
            signal.signal(sig, previous)
        return False


# --- writing ---------------------------------------------------------------------------


def summary_table(report: BatchReport, per_spec: bool = True) -> list[dict]:
    """The summary rows (dicts keyed by :data:`SUMMARY_COLUMNS`), one per analyzer of each spec.

    ``output`` is where the spec's result is: its own file, or ``results.h5#NAME`` (the entry
    NAME of the batch file, ``graspcli report OUTDIR/results.h5 --spec NAME``).
    """
    table = []
    for spec, o in zip(report.specs, report.outcomes):
        where = spec.output if per_spec else f"{batchfile.BATCH_FILE}#{result_name(spec)}"
        base = {"spec": spec.source, "output": where if o.status == "ok" else "",
                "spec_sha256": o.sha256 or _known_sha(spec), "status": o.status,
                "wall_time_s": o.wall_time_s, "resumed": o.resumed, "error": o.error}
        for row in (o.rows or [Row()]):
            table.append({**base, "analyzer": row.analyzer, "verdict": row.verdict,
                          "key_figure": row.key_figure, "key_figure_path": row.key_figure_path,
                          "key_figure_units": row.key_figure_units})
    return table


def _known_sha(spec: SpecFile) -> str:
    try:
        return _sha256(read_source(spec.source)[0])
    except SpecError:
        return ""


def write_summary(report: BatchReport, command: str, stacks: list | None = None) -> None:
    """summary.csv and summary.h5 in OUTDIR — and results.h5 when ``stacks`` are given — together:
    all are written under temporary names and only then renamed, so they always describe the
    same run. When one cannot be written (a full disk), none changes and a WriteError names the
    file and why; with per-spec results (no ``stacks``) the old summaries are removed too, as
    they would describe result files that are no longer the ones on disk.

    summary.h5 is a graspcli result: the columns are datasets of /summary, except the ones
    that change from run to run (wall_time_s, resumed, and the spec path as written on the
    command line), which are in /provenance with the time, host and command — so ``graspcli diff`` of two batch folders ignores them.
    """
    table = summary_table(report, per_spec=stacks is None)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(SUMMARY_COLUMNS)
    for row in table:
        writer.writerow([_csv_value(row[c]) for c in SUMMARY_COLUMNS])
    root = _summary_tree(report, table, command)
    targets = [report.outdir / SUMMARY_CSV, report.outdir / SUMMARY_H5]
    if stacks is not None:
        targets.append(report.outdir / batchfile.BATCH_FILE)
        image = batchfile.batch_image(batch_entries(report), stacks, {
            "graspcli_version": __version__, "specs": len(report.specs),
            **{s.replace(" ", "_"): report.count(s) for s in STATUSES}})
    writing = targets[0]
    try:
        with replacing_all(targets) as tmps:
            tmps[0].write_bytes(buf.getvalue().encode("utf-8"))
            writing = targets[1]
            write_result(root, tmps[1])
            if stacks is not None:
                writing = targets[2]
                tmps[2].write_bytes(image)
            writing = targets[0]  # the renames: the folder's fault, named by the first file
    except (OSError, RuntimeError) as exc:
        failed = os_error(exc, writing)
        if failed is None:
            raise
        from graspcli.errors import WriteError

        removed = []
        for old in targets[:2] if stacks is None else ():  # results.h5 and its summaries still agree
            try:
                old.unlink()
                removed.append(old.name)
            except OSError:
                pass
        note = (f"removed the old {' and '.join(removed)} (they described other results); "
                "run the batch again with --resume to write the summary") if removed else ""
        if stacks is not None:
            note = ("results.h5 and the summaries in OUTDIR are those of the previous run, unchanged; "
                    "run the batch again once there is room (--resume keeps what is up to date there)")
        raise WriteError(str(writing), failed, note) from None


def batch_entries(report: BatchReport) -> list[batchfile.Entry]:
    """The index of results.h5: every spec in discovery order with its status."""
    return [batchfile.Entry(result_name(spec), spec.output, o.sha256 or _known_sha(spec), o.status, o.error)
            for spec, o in zip(report.specs, report.outcomes)]


def _summary_tree(report: BatchReport, table: list[dict], command: str) -> Group:
    """summary.h5's tree: the columns that are results under /summary, the rest under /provenance."""

    root = Group(attrs={"graspcli_version": __version__, "format_version": FORMAT_VERSION,
                        "kind": "batch-summary", "specs": len(report.specs),
                        **{s.replace(" ", "_"): report.count(s) for s in STATUSES}},
                 description="graspcli batch summary: a row per analyzer of each spec, one row for a spec "
                             "that failed or did not run (docs/batch.md)")
    summary = root.group("summary", "the summary table, a dataset per column")

    def column(name: str, description: str) -> np.ndarray:
        return np.array([str(r[name]) for r in table], dtype=str).reshape(len(table))

    summary.add("output", column("output", ""), "", "result file relative to the batch folder")
    summary.add("spec_sha256", column("spec_sha256", ""), "", "sha256 of the spec text")
    summary.add("analyzer", column("analyzer", ""), "", "analyzer (result group)")
    summary.add("status", column("status", ""), "", "ok, invalid, numerical, error or not run")
    summary.add("verdict", column("verdict", ""), "", "the analyzer's verdict")
    figures = np.array([float(r["key_figure"]) for r in table], dtype=float).reshape(len(table))
    units = np.array([r["key_figure_units"] for r in table], dtype=str).reshape(len(table))
    summary.add("key_figure", figures, units, "the analyzer's stability margin (> 0 where stable), else its smallest eigenvalue (NaN: none)")
    summary.add("key_figure_path", column("key_figure_path", ""), "", "dataset the key figure comes from")
    summary.add("error", column("error", ""), "", "error message of a failed spec")
    prov = root.group("provenance", "run metadata (ignored by diff)",
                      created=time.strftime("%Y-%m-%dT%H:%M:%S%z"), host=platform.node(), command=command,
                      backend=report.backend, elapsed_s=report.elapsed_s, stopped=report.stopped or "no")
    # the path as found depends on how PATH was written (specs, ./specs, /abs/specs): not a result
    prov.add("spec", column("spec", ""), "", "per row: spec path as found (the result is /summary/output)")
    prov.add("wall_time_s", np.array([float(r["wall_time_s"]) for r in table], dtype=float).reshape(len(table)),
             "s", "per row: loading and analyzing the spec (NaN: not run)")
    prov.add("resumed", np.array([bool(r["resumed"]) for r in table], dtype=bool).reshape(len(table)), "",
             "per row: taken from an up-to-date result file (--resume)")
    return root


def _csv_value(v) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(v)
    return str(v)


# --- reading a batch file back ---------------------------------------------------------


def overview(bf: "batchfile.BatchFile") -> Group:
    """The index of a batch file as a result tree: a row per analyzer of each spec (one row for
    a spec without results) with its status, verdict and margin — what ``graspcli report
    results.h5`` shows without ``--spec``."""
    rows: list[tuple] = []
    for entry in bf.entries:
        analyzers = []
        if entry.structure >= 0:
            stack = bf.stacks[entry.structure]
            for name, child in stack.template["children"]:
                if name in ("spec", "provenance") or "dtype" in child:
                    continue
                value = {key: stack.attrs[(f"/{name}", key)][entry.row] for key, _ in child["attrs"]
                         if key in ("verdict", "margin", "margin_units")}
                analyzers.append((name, str(value.get("verdict", "")), float(value.get("margin", math.nan)),
                                  str(value.get("margin_units", ""))))
        for name, verdict, margin, units in analyzers or [("", "", math.nan, "")]:
            rows.append((entry.result, entry.status, name, verdict, margin, units, entry.message))
    root = Group(attrs={k: v for k, v in bf.attrs.items() if k != "format_version"},
                 description=f"graspcli batch of {len(bf.entries)} specs: "
                             f"graspcli report {bf.path.name} --spec NAME reports one")
    index = root.group("index", "a row per analyzer of each spec: status, verdict, margin (> 0 where stable)")
    n = len(rows)
    columns = list(zip(*rows)) if rows else [()] * 7
    for k, (name, description) in enumerate([
            ("result", "result name (--spec NAME)"), ("status", "ok, invalid, numerical, error or not run"),
            ("analyzer", "analyzer"), ("verdict", "the analyzer's verdict"),
            ("margin", "the analyzer's margin, > 0 where stable"), ("margin_units", "its units"),
            ("message", "why the spec failed")]):
        if name == "message" and not any(columns[k]):
            continue
        dtype = float if name == "margin" else str
        index.add(name, np.array(columns[k], dtype=dtype).reshape(n), "", description)
    return root
