"""Benchmark of ``teleosand sweep``: one and two Dask worker processes against a serial loop.

The same sweep (64 runs of the flat Table 4.1 scenario at its 0.25 mm grid, a few tenths of a
second each) runs three ways in this one process: a serial loop here (load, simulate,
record: the baseline), then a local cluster of one worker process and one of two. Each
cluster's start and its workers' first run (imports, compiled kernels from the cache) are
timed apart from the sweep. The three alternate for ``--repeat`` rounds and the best of each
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="16 runs instead of 64")
    parser.add_argument("--repeat", type=int, default=2, help="rounds (default 2)")
    add_json_option(parser)
    args = parser.parse_args()
    forces = ",".join(f"{f}N" for f in range(20, 28 if args.quick else 52))
    sweep = Sweep.builtin(NAME, parse_grid([f"strategy.force={forces}", "trajectory.period=3s,4s"]))
    n = len(sweep.runs())
    load_before = os.getloadavg()
    serials, ones, twos = [], [], []
    for _ in range(max(1, args.repeat)):
        serials.append(serial(sweep))
        ones.append(on_cluster(sweep, 1))
        twos.append(on_cluster(sweep, 2))
    t_serial, one, two = min(serials), _best(ones), _best(twos)
    load_after = os.getloadavg()
    figures = {
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
        "python": sys.version.split()[0],
        "scenario": NAME,
        "runs": n,
        "load_average_before": load_before,
        "load_average_after": load_after,
        "rounds": len(serials),
        "serial_s": t_serial,
        "serial_rounds_s": serials,
        "one_worker_rounds_s": [r["sweep_s"] for r in ones],
        "two_workers_rounds_s": [r["sweep_s"] for r in twos],
        "serial_per_run_s": t_serial / n,
        "one_worker": one,
        "two_workers": two,
        "speedup_one_worker_vs_serial": t_serial / one["sweep_s"],
        "speedup_two_workers_vs_serial": t_serial / two["sweep_s"],
        "speedup_two_vs_one_worker": one["sweep_s"] / two["sweep_s"],
        "speedup_two_vs_one_end_to_end": one["end_to_end_s"] / two["end_to_end_s"],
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
        f"{'':<22}{'start s':>9}{'warm-up s':>11}{'sweep s':>9}{'per run s':>11}"
        f"{'speed-up':>10}{'in runs s':>11}"
    )
    print(
        f"{'serial loop (here)':<22}{'':>9}{'':>11}{t_serial:>9.2f}{t_serial / n:>11.3f}"
        f"{1:>10.2f}{t_serial:>11.2f}"
    )
    for label, row in (("1 worker process", one), ("2 worker processes", two)):
        print(
            f"{label:<22}{row['start_s']:>9.2f}{row['warm_up_s']:>11.2f}{row['sweep_s']:>9.2f}"
            f"{row['sweep_s'] / n:>11.3f}{t_serial / row['sweep_s']:>10.2f}"
            f"{row['runs_on_workers_s']:>11.2f}"
        )
    print()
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
