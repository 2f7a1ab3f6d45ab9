"""Benchmark of ``teleosand sweep``: one and two Dask worker processes against a serial loop.

The same sweep (64 runs of the flat Table 4.1 scenario at its 0.25 mm grid, a few tenths of a
second each) runs four ways: a serial loop in this process (load, simulate, record), the
same loop in a fresh process with one OpenMP/BLAS thread as Dask gives its workers (the
baseline), then a local cluster of one worker process and one of two. Each
cluster's start and its workers' first run (imports, compiled kernels from the cache) are
timed apart from the sweep. The four alternate for ``--repeat`` rounds and the best of each
is kept, so that a burst of load from elsewhere does not land on one of them only.
Reported: wall times, the speed-ups over the serial loop and of two workers over one (at
most 2 on two cores), and the load average, since the machine may be shared.

Run::

    .venv/bin/python benchmarks/bench_sweep.py [--json FILE] [--quick] [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from typing import Any

from _report import add_json_option, write_json
from teleosand import validation
from teleosand.files.scenario import load_builtin
from teleosand.study.sweep import Sweep, parse_grid, read_results, run_sweep

NAME = "table41-flat-force"


def _warm() -> int:
    """A first run on a worker: imports and the compiled kernels loaded before timing."""
    scenario = load_builtin(NAME, ["grid=4mm"])
    validation.record(scenario, scenario.run())
    return os.getpid()


def serial(sweep: Sweep) -> float:
    """The runs one after another in this process, s."""
    _warm()
    t0 = time.perf_counter()
    for run in sweep.runs():
        scenario = load_builtin(NAME, list(run.overrides))
        validation.record(scenario, scenario.run())
    return time.perf_counter() - t0


def on_cluster(sweep: Sweep, workers: int) -> dict[str, Any]:
    """The sweep on a local cluster of ``workers`` processes: start, warm-up, sweep times."""
    from distributed import Client, LocalCluster

    t0 = time.perf_counter()
    cluster = LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    client = Client(cluster)
    try:
        started = time.perf_counter()
        pids = client.run(_warm)
        warmed = time.perf_counter()
        with tempfile.TemporaryDirectory() as out:
            summary = run_sweep(sweep, out, client=client)
            done = time.perf_counter()
            busy = sum(row["wall_s"] for row in read_results(out))
    finally:
        client.close()
        cluster.close()
    assert summary.failed == 0
    assert summary.ran == len(sweep.runs())
    assert os.getpid() not in pids.values()  # the runs were in other processes
    assert len(set(pids.values())) == workers
    return {
        "workers": workers,
        "start_s": started - t0,
        "warm_up_s": warmed - started,
        "sweep_s": done - warmed,
        "end_to_end_s": done - t0,
        "runs_on_workers_s": busy,
    }


def _best(rounds: list[dict[str, Any]]) -> dict[str, Any]:
    return min(rounds, key=lambda r: float(r["sweep_s"]))


def serial_one_thread(quick: bool) -> float:
    """The serial loop in a fresh process with the workers' environment, s.

    A Dask nanny starts its workers with one OpenMP/BLAS thread
    (``distributed.nanny.pre-spawn-environ``); numpy's BLAS threads otherwise compete for
    the cores, which slows the simulator on a busy machine.
    """
    import dask
    import distributed  # noqa: F401 - its defaults join dask's configuration on import

    environ = {k: str(v) for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()}
    command = [sys.executable, __file__, "--serial-only", *(["--quick"] if quick else [])]
    out = subprocess.run(
        command, env=dict(os.environ, **environ), capture_output=True, text=True, check=True
    )
    return float(out.stdout.split()[-1])


def _sweep(quick: bool) -> Sweep:
    forces = ",".join(f"{f}N" for f in range(20, 28 if quick else 52))
    return Sweep.builtin(NAME, parse_grid([f"strategy.force={forces}", "trajectory.period=3s,4s"]))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="16 runs instead of 64")
    parser.add_argument("--repeat", type=int, default=2, help="rounds (default 2)")
    parser.add_argument("--serial-only", action="store_true", help=argparse.SUPPRESS)
    add_json_option(parser)
    args = parser.parse_args()
    sweep = _sweep(args.quick)
    if args.serial_only:  # the child of serial_one_thread
        print(serial(sweep))
        return 0
    n = len(sweep.runs())
    load_before = os.getloadavg()
    serials, threads1, ones, twos = [], [], [], []
    for _ in range(max(1, args.repeat)):
        serials.append(serial(sweep))
        threads1.append(serial_one_thread(args.quick))
        ones.append(on_cluster(sweep, 1))
        twos.append(on_cluster(sweep, 2))
    t_here, t_serial, one, two = min(serials), min(threads1), _best(ones), _best(twos)
    load_after = os.getloadavg()
    figures = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "python": sys.version.split()[0],
        "scenario": NAME,
        "runs": n,
        "load_average_before": load_before,
        "load_average_after": load_after,
        "rounds": len(serials),
        "serial_here_s": t_here,
        "serial_one_thread_s": t_serial,
        "serial_here_rounds_s": serials,
        "serial_one_thread_rounds_s": threads1,
        "one_worker_rounds_s": [r["sweep_s"] for r in ones],
        "two_workers_rounds_s": [r["sweep_s"] for r in twos],
        "one_worker": one,
        "two_workers": two,
        "speedup_one_worker_vs_serial": t_serial / one["sweep_s"],
        "speedup_two_workers_vs_serial": t_serial / two["sweep_s"],
        "speedup_two_vs_one_worker": one["sweep_s"] / two["sweep_s"],
        "speedup_two_vs_one_end_to_end": one["end_to_end_s"] / two["end_to_end_s"],
        "speedup_serial_one_thread_vs_here": t_here / t_serial,
    }
    print(
        f"teleosand sweep: {n} runs of {NAME} (0.25 mm grid), {figures['machine']}, "
        f"best of {len(serials)} rounds"
    )
    print(
        "load average (1, 5, 15 min): before "
        + ", ".join(f"{x:.2f}" for x in load_before)
        + "; after "
        + ", ".join(f"{x:.2f}" for x in load_after)
    )
    print()
    print(
        f"{'':<30}{'start s':>9}{'warm-up s':>11}{'sweep s':>9}{'per run s':>11}"
        f"{'speed-up':>10}{'in runs s':>11}"
    )
    for label, t in (("serial loop, here", t_here), ("serial loop, 1 BLAS thread", t_serial)):
        print(f"{label:<30}{'':>9}{'':>11}{t:>9.2f}{t / n:>11.3f}{t_serial / t:>10.2f}{t:>11.2f}")
    for label, row in (("1 worker process", one), ("2 worker processes", two)):
        print(
            f"{label:<30}{row['start_s']:>9.2f}{row['warm_up_s']:>11.2f}{row['sweep_s']:>9.2f}"
            f"{row['sweep_s'] / n:>11.3f}{t_serial / row['sweep_s']:>10.2f}"
            f"{row['runs_on_workers_s']:>11.2f}"
        )
    print()
    print("speed-up: over the serial loop with one BLAS thread, as the workers have it")
    print("in runs s: the runs' own wall times on the workers, summed (load, simulate, record)")
    print(
        f"2 workers over 1: {figures['speedup_two_vs_one_worker']:.2f}x on the sweep, "
        f"{figures['speedup_two_vs_one_end_to_end']:.2f}x with the cluster's start and warm-up"
    )
    if args.json:
        write_json(figures, args.json)
    return 0


if __name__ == "__main__":  # the workers are spawned processes: they must not run this
    sys.exit(main())
