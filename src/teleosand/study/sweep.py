"""Parameter sweeps of a scenario on a Dask cluster, one Parquet row per run.

A sweep is a scenario and a grid: each axis is a scenario override key (the ``KEY=VALUE``
of ``teleosand simulate --set``: ``strategy.force``, ``trajectory.period``, ``preset``,
``grid``, a whole table as an inline TOML table) with the values it takes, and the runs are
the cartesian product of the axes. :func:`run_sweep` submits every run as a task to a
``distributed`` cluster - a :class:`distributed.LocalCluster` of worker processes (one thread
each) by default, or the scheduler at an address - and writes each result as it arrives:

- ``parts/RUN_ID.parquet``: one row, the run's metrics or its error, written when the run
  finishes (to a temporary name, then renamed, so that a killed sweep leaves no half file);
- ``results.parquet``: the rows of every run of the grid, written at the end;
- ``depth.zarr`` (optional): the depth map of each run, one array named by its run id.

**Resuming.** Run ids already in ``parts/`` are skipped: a sweep killed midway (even by
SIGKILL) and started again runs only what is missing. A run that raised is recorded with its
error and the sweep goes on; it is run again only with ``retry_failed=True``. A worker
that dies costs only the run it was busy with, which Dask gives to another worker.

**A run's identity** is the first 16 hex digits of the SHA-256 of the scenario's text, the
overrides every run shares, the run's own grid values (by key, so the order of the axes does
not matter), its seed and whether only the centreline is simulated. The teleosand version
is a column, not part of the id, so that a fix release resumes a sweep; use a new output
folder to redo one. Files that the scenario names (a scan, a recorded trajectory) are read
by the workers and are not part of the id.

**Seeds.** No part of a scenario is random: the actuation is a deterministic delay, lag and
floor, and the trajectories are sampled curves. A ``seed`` axis (non-negative integers)
repeats each run; the repeats have their own ids and identical metrics.

**Workers** receive the scenario's text, the folder its relative paths start from and the
overrides, never objects, and load the scenario themselves. On several machines, every
worker needs teleosand installed (the same version) and the scenario's files on the same
path (a shared file system); the results are written by the process that runs the sweep.

Examples
--------
>>> axes = parse_grid(["strategy.force=20N,30N", "trajectory.period=2s,4s"])
>>> sweep = Sweep.builtin("table41-flat-force", axes, ["grid=2mm"])
>>> len(sweep.runs()), sweep.runs()[1].overrides
(4, ('grid=2mm', 'strategy.force=20N', 'trajectory.period=4s'))
>>> len({run.run_id for run in sweep.runs()}), len(sweep.runs()[0].run_id)
(4, 16)
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import __version__, validation
from ..errors import FieldError, InvalidParameterError
from ..extras import optional_imports
from ..files.reader import read_text
from ..files.scenario import builtin_text, load_scenario_text

if TYPE_CHECKING:
    with optional_imports("sweep"):
        from distributed import Client

__all__ = [
    "PARTS",
    "RESULTS",
    "ZARR",
    "Axis",
    "Run",
    "Sweep",
    "SweepSummary",
    "finished_runs",
    "parse_grid",
    "read_results",
    "run_sweep",
]

#: Folder of the one-row Parquet files, one per finished run, inside the output folder.
PARTS = "parts"
#: The combined table of the sweep's runs, inside the output folder.
RESULTS = "results.parquet"
#: The Zarr store of the depth maps, inside the output folder.
ZARR = "depth.zarr"

_FIRST_COLUMNS = ("run_id", "status", "error_type", "error_message")
_LAST_COLUMNS = (
    "started_at",
    "wall_s",
    "worker",
    "host",
    "pid",
    "teleosand_version",
)


@dataclass(frozen=True, slots=True)
class Axis:
    """One axis of a sweep's grid: an override key and the values it takes.

    Parameters
    ----------
    key : str
        A scenario override key (``strategy.force``), or ``seed``.
    values : tuple of str
        The values as written (``"20N"``); for ``seed``, non-negative integers in words.
    """

    key: str
    values: tuple[str, ...]

    def __post_init__(self) -> None:
        if not self.key or self.key != self.key.strip() or "=" in self.key:
            raise FieldError("--grid", self.key, "a scenario key such as strategy.force")
        if not self.values:
            raise FieldError(f"--grid {self.key}", "", "at least one value: KEY=V1,V2,...")
        if len(set(self.values)) != len(self.values):
            raise FieldError(f"--grid {self.key}", ",".join(self.values), "distinct values")
        for value in self.values:
            if not value.strip():
                allowed = "values that are not empty (--set KEY= removes a key from every run)"
                raise FieldError(f"--grid {self.key}", ",".join(self.values), allowed)
            if self.key == "seed" and not (value.isascii() and value.isdigit()):
                raise FieldError("--grid seed", value, "a non-negative integer, e.g. seed=0,1,2")


def parse_grid(items: Iterable[str]) -> tuple[Axis, ...]:
    """The axes of ``--grid KEY=V1,V2,...`` options, in the order given.

    Values are split at commas outside brackets, braces and quotes, so that a TOML array or
    inline table is one value (``trajectory.start=[0,0],[10,0]`` has two). Each key may
    appear once.

    Raises
    ------
    FieldError
        An item without ``=``, an empty key or value, a repeated key or value, or a seed
        that is not a non-negative integer.

    Examples
    --------
    >>> parse_grid(["strategy.force=20N,30N", 'strategy={kind="depth", depth="10um"}'])[1]
    Axis(key='strategy', values=('{kind="depth", depth="10um"}',))
    >>> parse_grid(["strategy.force"])
    Traceback (most recent call last):
    ...
    teleosand.errors.FieldError: --grid = 'strategy.force' is not allowed: --grid must be \
KEY=V1,V2,..., e.g. strategy.force=20N,30N
    """
    axes: list[Axis] = []
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise FieldError("--grid", item, "KEY=V1,V2,..., e.g. strategy.force=20N,30N")
        key = key.strip()
        if any(a.key == key for a in axes):
            raise FieldError("--grid", item, f"a key given once ({key} is repeated)")
        axes.append(Axis(key, tuple(v.strip() for v in _split_values(text))))
    return tuple(axes)


def _split_values(text: str) -> list[str]:
    """``text`` split at the commas outside brackets, braces and quoted strings."""
    values, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        elif ch == "," and depth == 0:
            values.append(text[start:i])
            start = i + 1
    values.append(text[start:])
    return values


@dataclass(frozen=True, slots=True)
class Run:
    """One point of a sweep's grid.

    Attributes
    ----------
    run_id : str
        The run's identity: 16 hex digits of a SHA-256 of its inputs.
    values : dict
        The grid value of each axis, by key, as written (``{"strategy.force": "20N"}``).
    overrides : tuple of str
        What is applied to the scenario, in order: the sweep's fixed overrides, then one
        ``KEY=VALUE`` per axis (``seed`` is no override).
    seed : int or None
        The run's seed, if the grid has a ``seed`` axis.
    """

    run_id: str
    values: Mapping[str, str]
    overrides: tuple[str, ...]
    seed: int | None = None


@dataclass(frozen=True, slots=True)
class Sweep:
    """A scenario, given by its text, and the grid of overrides to run it with.

    Parameters
    ----------
    text : str
        The scenario file's TOML text.
    source : str
        Where it comes from, in error messages and the table (a path, or ``NAME.toml``).
    base : str or None
        Absolute folder that the scenario's relative paths start from (None for a built-in).
    axes : tuple of Axis
        The grid; no axes is one run.
    fixed : tuple of str
        ``KEY=VALUE`` overrides applied to every run before the grid's.
    centreline_only : bool
        Simulate the centreline only (see :func:`teleosand.sim.simulate`).
    """

    text: str = field(repr=False)
    source: str
    base: str | None = None
    axes: tuple[Axis, ...] = ()
    fixed: tuple[str, ...] = ()
    centreline_only: bool = False

    def __post_init__(self) -> None:
        keys = [a.key for a in self.axes]
        if len(set(keys)) != len(keys):
            raise FieldError("--grid", ",".join(keys), "each key given once")
        for item in self.fixed:
            if "=" not in item:
                raise FieldError("--set", item, "KEY=VALUE, e.g. strategy.width=thesis")
        if self.base is not None and not Path(self.base).is_absolute():
            raise InvalidParameterError("base", self.base, "an absolute folder")

    @classmethod
    def from_file(
        cls,
        path: str | Path,
        axes: Sequence[Axis] = (),
        fixed: Sequence[str] = (),
        *,
        centreline_only: bool = False,
    ) -> Sweep:
        """A sweep of the scenario file ``path`` (its relative paths from its folder)."""
        p = Path(path).resolve()
        text = read_text(p, "scenario")
        return cls(text, str(p), str(p.parent), tuple(axes), tuple(fixed), centreline_only)

    @classmethod
    def builtin(
        cls,
        name: str,
        axes: Sequence[Axis] = (),
        fixed: Sequence[str] = (),
        *,
        centreline_only: bool = False,
    ) -> Sweep:
        """A sweep of a scenario shipped with teleosand (see
        :func:`~teleosand.files.scenario.builtin_names`)."""
        text = builtin_text(name)
        return cls(text, f"{name}.toml", None, tuple(axes), tuple(fixed), centreline_only)

    def runs(self) -> list[Run]:
        """Every run of the grid, in the order of the cartesian product of the axes."""
        keys = [a.key for a in self.axes]
        out = []
        for combo in itertools.product(*(a.values for a in self.axes)):
            values = dict(zip(keys, combo, strict=True))
            seed = int(values["seed"]) if "seed" in values else None
            grid = tuple(f"{k}={v}" for k, v in values.items() if k != "seed")
            identity = {
                "scenario": self.text,
                "set": list(self.fixed),
                "grid": {k: v for k, v in sorted(values.items()) if k != "seed"},
                "seed": seed,
                "centreline_only": self.centreline_only,
            }
            digest = hashlib.sha256(json.dumps(identity, sort_keys=True).encode("utf-8"))
            out.append(Run(digest.hexdigest()[:16], values, self.fixed + grid, seed))
        return out

    def check(self) -> None:
        """Load the first run's scenario here, so that a typo fails before any cluster starts.

        Raises
        ------
        InvalidInputError
            The scenario, or the first run's overrides, cannot be loaded.
        """
        load_scenario_text(
            self.text, self.source, base=self.base, overrides=self.runs()[0].overrides
        )


@dataclass(frozen=True, slots=True)
class SweepSummary:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    total : int
        Runs in the grid.
    ran : int
        Runs done now (those that failed included).
    skipped : int
        Runs found finished in the output folder and not run again.
    failed : int
        Runs of the grid whose row says ``failed`` (now or before).
    results : Path
        The combined table, ``OUT/results.parquet``.
    zarr : Path or None
        The store of the depth maps, if asked for.
    workers : int
        Worker processes of the cluster when the sweep started.
    wall_s : float
        Time from the start of the cluster (or the first submission) to the table, s.
    """

    total: int
    ran: int
    skipped: int
    failed: int
    results: Path
    zarr: Path | None
    workers: int
    wall_s: float


def _run_one(
    text: str,
    source: str,
    base: str | None,
    overrides: Sequence[str],
    centreline_only: bool,
    want_depth: bool,
) -> dict[str, Any]:
    """One run, on a worker: load, simulate, record; an error is the run's result."""
    started = time.time()
    t0 = time.perf_counter()
    row: dict[str, Any] = {"status": "ok", "error_type": None, "error_message": None}
    depth = None
    try:
        scenario = load_scenario_text(text, source, base=base, overrides=overrides)
        result = scenario.run(centreline_only=centreline_only)
        row.update(_flatten(validation.record(scenario, result)))
        if want_depth:
            depth = {
                "depth": result.depth,
                "x": (float(result.x[0]), float(result.x[-1])),
                "y": (float(result.y[0]), float(result.y[-1])),
                "spacing": result.spacing,
            }
    except Exception as err:  # any error is this run's result, not the sweep's
        row.update(status="failed", error_type=type(err).__name__, error_message=str(err))
    row.update(
        started_at=started,
        wall_s=time.perf_counter() - t0,
        worker=_worker_address(),
        host=socket.gethostname(),
        pid=os.getpid(),
        teleosand_version=__version__,
    )
    return {"row": row, "depth": depth}


def _worker_address() -> str:
    with optional_imports("sweep"):
        from distributed import get_worker
    try:
        return str(get_worker().address)
    except ValueError:  # not on a worker: the serial loop of a benchmark, say
        return ""


def _flatten(record: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """The record of :func:`teleosand.validation.record` as flat columns (``regions.span.
    centreline.rms``); a list becomes its items joined by commas."""
    out: dict[str, Any] = {}
    for key, value in record.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_flatten(value, f"{name}."))
        elif isinstance(value, list | tuple):
            out[name] = ", ".join(str(v) for v in value)
        else:
            out[name] = value
    return out


def _with_run(run: Run, row: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"run_id": run.run_id, "status": row["status"]}
    for key, value in run.values.items():
        out[key] = int(value) if key == "seed" else value
    out.update({k: v for k, v in row.items() if k not in out})
    return out


def _write_part(folder: Path, row: Mapping[str, Any]) -> None:
    with optional_imports("sweep"):
        import pyarrow as pa
        import pyarrow.parquet as pq
    final = folder / f"{row['run_id']}.parquet"
    tmp = folder / f".{row['run_id']}.parquet.tmp"
    pq.write_table(pa.Table.from_pylist([dict(row)]), tmp)
    os.replace(tmp, final)


def _finished(folder: Path, statuses: bool) -> dict[str, str]:
    """The run ids with a part file in ``folder``, with their status if ``statuses`` (else
    ``""``: the file names are enough, and reading thousands of files is not free)."""
    if not statuses:
        return {path.stem: "" for path in folder.glob("*.parquet")}
    with optional_imports("sweep"):
        import pyarrow.parquet as pq
    done = {}
    for path in folder.glob("*.parquet"):
        table = pq.read_table(path, columns=["run_id", "status"])
        for run_id, status in zip(
            table.column("run_id").to_pylist(), table.column("status").to_pylist(), strict=True
        ):
            done[str(run_id)] = str(status)
    return done


def finished_runs(sweep: Sweep, out: str | Path) -> int:
    """How many runs of ``sweep`` have a row in ``out`` (``parts/``), failed ones included:
    what a sweep stopped midway keeps, and skips when it is started again."""
    finished = _finished(Path(out) / PARTS, statuses=False)
    return sum(run.run_id in finished for run in sweep.runs())


@contextmanager
def _workers_ignore_ctrl_c() -> Iterator[None]:
    """Start worker processes with SIGINT ignored (a disposition that survives their exec).

    Ctrl-C in a terminal signals the whole process group: the workers would each print a
    KeyboardInterrupt traceback while this process, interrupted too, closes the cluster and
    stops them anyway. Only the main thread may set a handler; elsewhere nothing changes.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _cores() -> int:
    """The cores this process may run on (fewer than the machine's in a container, say)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _combine(folder: Path, runs: Sequence[Run], target: Path) -> int:
    """Write the rows of ``runs`` found in ``folder`` as one table; the count of failed."""
    with optional_imports("sweep"):
        import pyarrow as pa
        import pyarrow.parquet as pq
    tables = [
        pq.read_table(folder / f"{run.run_id}.parquet")
        for run in runs
        if (folder / f"{run.run_id}.parquet").exists()
    ]
    table = pa.concat_tables(tables, promote_options="default")
    names = list(table.column_names)
    front = [c for c in _FIRST_COLUMNS if c in names]
    back = [c for c in _LAST_COLUMNS if c in names]
    middle = [c for c in names if c not in front and c not in back]
    table = table.select(front + middle + back)
    tmp = target.with_name(f".{target.name}.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, target)
    return sum(1 for s in table.column("status").to_pylist() if s == "failed")


def _write_depth(store: Path, run: Run, depth: Mapping[str, Any], source: str) -> None:
    with optional_imports("sweep"):
        import zarr
    root = zarr.open_group(str(store), mode="a")
    values = np.asarray(depth["depth"], dtype=np.float64)
    array = root.create_array(run.run_id, shape=values.shape, dtype="f8", overwrite=True)
    array[...] = values
    array.attrs.update(
        {
            "scenario": source,
            "grid": dict(run.values),
            "x_range_m": list(depth["x"]),
            "y_range_m": list(depth["y"]),
            "spacing_m": depth["spacing"],
            "units": "m",
        }
    )


def run_sweep(
    sweep: Sweep,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client: Client | None = None,
    zarr: bool = False,
    retry_failed: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> SweepSummary:
    """Run every run of ``sweep`` not yet in ``out`` on a Dask cluster; write the table.

    Parameters
    ----------
    sweep : Sweep
        The scenario and its grid.
    out : str or Path
        The output folder (created): ``parts/``, ``results.parquet``, ``depth.zarr``.
    workers : int or None
        Worker processes of the local cluster (default: the cores this process may use); one thread
        each, as the simulator is compiled code that holds the GIL.
    scheduler : str or None
        The address of a running scheduler (``tcp://host:8786``) to use instead of a local
        cluster.
    client : distributed.Client or None
        A client to use as it is (neither ``workers`` nor ``scheduler``); it is not closed.
    zarr : bool
        Also store each run's depth map (m) in ``out/depth.zarr``.
    retry_failed : bool
        Run again the runs recorded as failed.
    progress : callable or None
        ``progress(done, total)`` after each run, finished runs found at the start counted.

    Returns
    -------
    SweepSummary

    Raises
    ------
    InvalidInputError
        The first run's scenario does not load (checked before any cluster starts), or
        ``workers`` is not a positive integer.
    MissingExtraError
        dask, distributed or pyarrow (or zarr, if asked) is not installed: the ``sweep``
        extra.

    Examples
    --------
    >>> import tempfile
    >>> sweep = Sweep.builtin("table41-flat-force", parse_grid(["strategy.force=20N,30N"]),
    ...                       ["grid=4mm"], centreline_only=True)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     summary = run_sweep(sweep, d, workers=1)
    ...     rows = read_results(d)
    >>> summary.ran, summary.failed, [row["strategy.force"] for row in rows]
    (2, 0, ['20N', '30N'])
    """
    if client is not None and (workers is not None or scheduler is not None):
        allowed = "given alone (a client brings its cluster: no workers, no scheduler)"
        raise InvalidParameterError("client", client, allowed)
    if scheduler is not None and workers is not None:
        allowed = "None with a scheduler (its cluster has the workers it has)"
        raise InvalidParameterError("workers", workers, allowed)
    if workers is not None and (isinstance(workers, bool) or workers < 1):
        raise InvalidParameterError("workers", workers, "a positive number of processes")
    with optional_imports("sweep"):
        import pyarrow.parquet  # noqa: F401 - fail before the cluster, not after the runs
        from distributed import Client, LocalCluster, as_completed

        if zarr:
            import zarr as _zarr  # noqa: F401
    sweep.check()
    folder = Path(out)
    parts = folder / PARTS
    parts.mkdir(parents=True, exist_ok=True)
    for stale in parts.glob(".*.tmp"):
        stale.unlink()  # a part being written when the sweep was killed
    store = folder / ZARR if zarr else None
    runs = sweep.runs()
    finished = _finished(parts, retry_failed)
    todo = [
        r
        for r in runs
        if r.run_id not in finished or (retry_failed and finished[r.run_id] == "failed")
    ]
    skipped = len(runs) - len(todo)
    if progress is not None:
        progress(skipped, len(runs))
    t0 = time.perf_counter()
    cluster = None
    own = client is None
    n_workers = 0
    try:
        if client is None and todo:
            if scheduler is not None:
                client = Client(scheduler)
            else:
                with _workers_ignore_ctrl_c():
                    cluster = LocalCluster(
                        n_workers=workers or _cores(),
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=":0",  # any free port: 8787 may be taken
                    )
                client = Client(cluster)
        n_workers = len(client.scheduler_info()["workers"]) if client is not None else 0
        by_key, futures = {}, []
        for run in todo:
            assert client is not None
            future = client.submit(
                _run_one,
                sweep.text,
                sweep.source,
                sweep.base,
                run.overrides,
                sweep.centreline_only,
                zarr,
                key=f"teleosand-run-{run.run_id}",
                pure=False,
            )
            by_key[future.key] = run
            futures.append(future)
        done = skipped
        pending, futures = as_completed(futures), []
        for future in pending:
            run = by_key[future.key]
            try:
                answer = future.result()
            except Exception as err:  # the task died (its worker was killed, say)
                answer = {"row": _lost(err), "depth": None}
            # a result kept on a worker that then dies would be computed again elsewhere
            future.release()
            if answer["depth"] is not None and store is not None:
                _write_depth(store, run, answer["depth"], sweep.source)
            _write_part(parts, _with_run(run, answer["row"]))
            done += 1
            if progress is not None:
                progress(done, len(runs))
    finally:
        if own and client is not None:
            client.close()
        if cluster is not None:
            cluster.close()
    failed = _combine(parts, runs, folder / RESULTS)
    return SweepSummary(
        total=len(runs),
        ran=len(todo),
        skipped=skipped,
        failed=failed,
        results=folder / RESULTS,
        zarr=store,
        workers=n_workers,
        wall_s=time.perf_counter() - t0,
    )


def _lost(err: BaseException) -> dict[str, Any]:
    """The row of a run whose task raised outside the run (its worker died, say)."""
    return {
        "status": "failed",
        "error_type": type(err).__name__,
        "error_message": str(err),
        "started_at": math.nan,
        "wall_s": math.nan,
        "worker": "",
        "host": "",
        "pid": -1,
        "teleosand_version": __version__,
    }


def read_results(out: str | Path) -> list[dict[str, Any]]:
    """The rows of ``out/results.parquet`` as dicts, one per run (for a quick look; use
    pyarrow or pandas for more).

    Raises
    ------
    MissingExtraError
        pyarrow is not installed (the ``sweep`` extra).
    """
    with optional_imports("sweep"):
        import pyarrow.parquet as pq
    rows: list[dict[str, Any]] = pq.read_table(Path(out) / RESULTS).to_pylist()
    return rows
