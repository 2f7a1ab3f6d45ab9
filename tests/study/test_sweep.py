"""Sweeps on a real Dask cluster of worker processes, checked against runs made here.

Every metric of the table is compared with the same run made directly in this process
(``load_builtin`` + ``Scenario.run`` + ``validation.record``); a sweep killed with SIGKILL is
started again and must run only what it had not finished.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq
import pytest
import zarr
from distributed import Client, LocalCluster

import teleosand
from teleosand import validation
from teleosand.cli import main
from teleosand.errors import (
    FieldError,
    InvalidParameterError,
    MissingExtraError,
    ModelValidityError,
)
from teleosand.files.scenario import load_builtin
from teleosand.study.sweep import PARTS, RESULTS, Axis, Sweep, parse_grid, run_sweep

NAME = "table41-partial-force"  # curved part: 2000 N is beyond the pad model there
FIXED = ("grid=2mm",)
METRICS = (
    "rms",
    "rms_eq41",
    "minmax",
    "force_mean_N",
    "force_max_N",
    "depth_max_m",
    "samples",
    "regions.span.mean_depth.rms",
    "regions.span-less-radius.area.minmax",
)


@pytest.fixture(scope="module")
def client() -> Iterator[Client]:
    """Two worker processes of one thread each, shared by the module's tests."""
    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def _direct(overrides: list[str]) -> dict[str, Any]:
    scenario = load_builtin(NAME, overrides)
    return validation.record(scenario, scenario.run())


def _value(record: dict[str, Any], column: str) -> Any:
    """The record's entry that a flattened column names (region names hold no dots)."""
    node: Any = record
    for part in column.split("."):
        node = node[part]
    return node


def test_workers_are_processes(client: Client) -> None:
    pids = client.run(os.getpid)
    assert len(pids) == 2
    assert os.getpid() not in pids.values()
    assert len(set(pids.values())) == 2


def test_rows_match_direct_runs_and_a_failure_is_recorded(client: Client, tmp_path: Path) -> None:
    axes = parse_grid(["strategy.force=20N,35N,2000N", "trajectory.period=2s,4s"])
    sweep = Sweep.builtin(NAME, axes, FIXED)
    summary = run_sweep(sweep, tmp_path, client=client, zarr=True)
    assert (summary.total, summary.ran, summary.skipped, summary.failed) == (6, 6, 0, 2)
    table = pq.read_table(tmp_path / RESULTS)
    assert table.num_rows == 6
    assert {"run_id", "strategy.force", "trajectory.period", "status", "wall_s"} <= set(
        table.column_names
    )
    rows = {(r["strategy.force"], r["trajectory.period"]): r for r in table.to_pylist()}
    worker_pids = set(client.run(os.getpid).values())
    store = zarr.open_group(str(tmp_path / "depth.zarr"), mode="r")
    for force in ("20N", "35N"):
        for period in ("2s", "4s"):
            row = rows[(force, period)]
            overrides = [*FIXED, f"strategy.force={force}", f"trajectory.period={period}"]
            expected = _direct(overrides)
            assert row["status"] == "ok"
            assert row["error_type"] is None
            for column in METRICS:
                assert row[column] == pytest.approx(_value(expected, column), rel=1e-12), column
            assert row["pid"] in worker_pids
            assert row["wall_s"] > 0.0
            direct = load_builtin(NAME, overrides).run()
            stored = store[row["run_id"]]
            np.testing.assert_allclose(stored[...], direct.depth, rtol=1e-12, atol=0.0)
            assert stored.attrs["grid"] == {"strategy.force": force, "trajectory.period": period}
            assert stored.attrs["spacing_m"] == pytest.approx(direct.spacing)
    # the failure is the one the direct run raises, and the other runs finished regardless
    with pytest.raises(ModelValidityError) as direct_error:
        _direct([*FIXED, "strategy.force=2000N", "trajectory.period=4s"])
    for period in ("2s", "4s"):
        row = rows[("2000N", period)]
        assert row["status"] == "failed"
        assert row["error_type"] == "ModelValidityError"
        assert row["error_message"] == str(direct_error.value)
        assert row["rms"] is None
        assert row["run_id"] not in store


def test_resume_skips_finished_runs_and_retries_failed_on_request(
    client: Client, tmp_path: Path
) -> None:
    first = Sweep.builtin(NAME, parse_grid(["strategy.force=20N,2000N"]), FIXED)
    assert run_sweep(first, tmp_path, client=client).ran == 2
    before = {p.name: p.read_bytes() for p in (tmp_path / PARTS).iterdir()}
    grown = Sweep.builtin(NAME, parse_grid(["strategy.force=20N,2000N,30N,40N"]), FIXED)
    summary = run_sweep(grown, tmp_path, client=client)
    assert (summary.total, summary.ran, summary.skipped, summary.failed) == (4, 2, 2, 1)
    after = {p.name: p.read_bytes() for p in (tmp_path / PARTS).iterdir()}
    assert all(after[name] == data for name, data in before.items())  # not rewritten
    again = run_sweep(grown, tmp_path, client=client, retry_failed=True)
    assert (again.ran, again.skipped, again.failed) == (1, 3, 1)
    failed = [p for p in (tmp_path / PARTS).iterdir() if after[p.name] != p.read_bytes()]
    assert len(failed) == 1
    assert pq.read_table(failed[0]).column("status").to_pylist() == ["failed"]


def test_a_worker_killed_midway_loses_no_run(client: Client, tmp_path: Path) -> None:
    victim = sorted(client.run(os.getpid).values())[0]
    written: list[int] = []

    def kill_at_the_second_row(done: int, total: int) -> None:
        if done == 2 and not written:
            written.append(len(list((tmp_path / PARTS).glob("*.parquet"))))
            os.kill(victim, signal.SIGKILL)

    forces = [f"{f}N" for f in range(20, 30)]
    axes = parse_grid([f"strategy.force={','.join(forces)}"])
    sweep = Sweep.builtin(NAME, axes, ["grid=0.5mm"], centreline_only=True)
    try:
        summary = run_sweep(sweep, tmp_path, client=client, progress=kill_at_the_second_row)
    finally:
        client.wait_for_workers(2, timeout=120)  # the nanny starts a new one
    assert written == [2]
    assert (summary.ran, summary.failed) == (10, 0)
    rows = pq.read_table(tmp_path / RESULTS).to_pylist()
    assert sorted(r["strategy.force"] for r in rows) == sorted(forces)
    assert all(r["status"] == "ok" for r in rows)
    assert victim not in client.run(os.getpid).values()


def test_runs_on_a_scheduler_by_address(client: Client, tmp_path: Path) -> None:
    address = client.scheduler.address
    sweep = Sweep.builtin(NAME, parse_grid(["strategy.force=25N"]), FIXED, centreline_only=True)
    summary = run_sweep(sweep, tmp_path, scheduler=address)
    assert (summary.ran, summary.failed, summary.workers) == (1, 0, 2)
    row = pq.read_table(tmp_path / RESULTS).to_pylist()[0]
    scenario = load_builtin(NAME, [*FIXED, "strategy.force=25N"])
    expected = validation.record(scenario, scenario.run(centreline_only=True))
    assert row["rms"] == pytest.approx(expected["rms"], rel=1e-12)
    assert row["worker"] in client.scheduler_info()["workers"]


def test_seeds_repeat_a_run_with_its_own_id(client: Client, tmp_path: Path) -> None:
    sweep = Sweep.builtin(NAME, parse_grid(["seed=0,1,2"]), FIXED, centreline_only=True)
    run_sweep(sweep, tmp_path, client=client)
    rows = pq.read_table(tmp_path / RESULTS).to_pylist()
    assert sorted(r["seed"] for r in rows) == [0, 1, 2]
    assert len({r["run_id"] for r in rows}) == 3
    assert len({r["rms"] for r in rows}) == 1  # nothing in a scenario is random


def test_a_file_scenario_loads_its_relative_paths_on_the_workers(
    client: Client, tmp_path: Path
) -> None:
    t = np.linspace(0.0, 2.0, 401)
    csv = "t,x,y\n" + "".join(f"{ti:.6f},{0.08 * np.sin(np.pi * ti):.6f},0\n" for ti in t)
    (tmp_path / "path.csv").write_text(csv, encoding="utf-8")
    (tmp_path / "s.toml").write_text(
        'name = "rec"\npreset = "thesis-flat"\ngrid = "2mm"\n'
        '[part]\nkind = "flat"\nlength = "300mm"\nwidth = "90mm"\n'
        '[trajectory]\nkind = "recorded"\nfile = "path.csv"\n'
        '[strategy]\nkind = "constant-force"\nforce = "30N"\n',
        encoding="utf-8",
    )
    sweep = Sweep.from_file(tmp_path / "s.toml", parse_grid(["strategy.force=30N,40N"]))
    out = tmp_path / "out"
    summary = run_sweep(sweep, out, client=client)
    assert summary.failed == 0, pq.read_table(out / RESULTS).column("error_message")
    from teleosand.files.scenario import load_scenario

    for row in pq.read_table(out / RESULTS).to_pylist():
        s = load_scenario(tmp_path / "s.toml", [f"strategy.force={row['strategy.force']}"])
        assert row["depth_max_m"] == pytest.approx(s.run().depth.max(), rel=1e-12)


def test_run_ids_are_stable_and_say_what_ran() -> None:
    a = Sweep.builtin(NAME, parse_grid(["strategy.force=20N,30N", "grid=1mm,2mm"]))
    b = Sweep.builtin(NAME, parse_grid(["grid=1mm,2mm", "strategy.force=20N,30N"]))
    ids_a = {tuple(sorted(r.values.items())): r.run_id for r in a.runs()}
    ids_b = {tuple(sorted(r.values.items())): r.run_id for r in b.runs()}
    assert ids_a == ids_b  # the order of the axes is no part of a run's identity
    assert len(set(ids_a.values())) == 4
    other_text = Sweep(a.text + "\n# a comment\n", a.source, None, a.axes)
    assert not {r.run_id for r in other_text.runs()} & set(ids_a.values())
    fixed = Sweep.builtin(NAME, a.axes, ["trajectory.periods=2"])
    assert not {r.run_id for r in fixed.runs()} & set(ids_a.values())
    assert a.runs()[0].overrides == ("strategy.force=20N", "grid=1mm")


@pytest.mark.parametrize(
    ("items", "needle"),
    [
        (["strategy.force"], "KEY=V1,V2"),
        (["=20N"], "KEY=V1,V2"),
        (["strategy.force="], "not empty"),
        (["strategy.force=20N,,30N"], "not empty"),
        (["strategy.force=20N,20N"], "distinct"),
        (["grid=1mm", "grid=2mm"], "given once"),
        (["seed=-1"], "non-negative integer"),
        (["seed=1.5"], "non-negative integer"),
    ],
)
def test_grid_errors_say_what_is_allowed(items: list[str], needle: str) -> None:
    with pytest.raises(FieldError, match="--grid") as err:
        parse_grid(items)
    assert needle in str(err.value)


def test_grid_values_keep_toml_arrays_and_tables_whole() -> None:
    axes = parse_grid(['trajectory.start=[0, "10mm"],[1,2]', "strategy={kind='a', b=\"c,d\"}"])
    assert axes[0] == Axis("trajectory.start", ('[0, "10mm"]', "[1,2]"))
    assert axes[1].values == ("{kind='a', b=\"c,d\"}",)


def test_a_typo_fails_before_any_cluster_starts(tmp_path: Path) -> None:
    sweep = Sweep.builtin(NAME, parse_grid(["strategy.forse=20N"]))
    with pytest.raises(FieldError, match="did you mean 'force'"):
        run_sweep(sweep, tmp_path, workers=1)
    assert not (tmp_path / RESULTS).exists()
    with pytest.raises(InvalidParameterError, match="workers"):
        run_sweep(Sweep.builtin(NAME), tmp_path, workers=0)


def test_cli_refuses_workers_with_a_scheduler(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["sweep", NAME, "--grid", "seed=0", "--workers", "2", "--scheduler", "tcp://x:1"])
    assert exit_.value.code == 2
    assert "not allowed with argument" in capsys.readouterr().err


def _cli(out: Path) -> tuple[list[str], dict[str, str]]:
    """The command line of a sweep of 12 runs of about 0.1 s each, and its environment."""
    forces = ",".join(f"{f}N" for f in range(20, 32))
    args = [sys.executable, "-m", "teleosand", "sweep", "table41-flat-force", "--grid",
            f"strategy.force={forces}", "--set", "grid=0.5mm", "--workers", "1", "--out",
            str(out), "--no-progress"]  # fmt: skip
    return args, dict(os.environ, PYTHONPATH=str(Path(teleosand.__file__).parents[1]))


def _parts(out: Path) -> dict[str, tuple[float, int]]:
    rows = {}
    for path in (out / PARTS).glob("*.parquet"):
        row = pq.read_table(path).to_pylist()[0]
        rows[row["run_id"]] = (row["started_at"], row["pid"])
    return rows


def test_a_sweep_killed_midway_resumes_without_redoing_runs(tmp_path: Path) -> None:
    args, env = _cli(tmp_path)
    # its own process group, so that the kill takes the cluster's processes with it
    proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 120.0
    try:
        while len(_parts(tmp_path)) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
    before = _parts(tmp_path)
    assert 3 <= len(before) < 12, "the sweep had finished before the kill"
    assert not (tmp_path / RESULTS).exists()
    done = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{12 - len(before)} run now" in done.stdout
    assert f"{len(before)} finished before (skipped)" in done.stdout
    after = _parts(tmp_path)
    assert len(after) == 12
    assert all(after[run_id] == seen for run_id, seen in before.items())
    new = [after[r] for r in after if r not in before]
    assert min(t for t, _ in new) > max(t for t, _ in before.values())
    assert not {pid for _, pid in new} & {pid for _, pid in before.values()}
    table = pq.read_table(tmp_path / RESULTS).to_pylist()
    assert len(table) == 12
    assert all(r["status"] == "ok" and math.isfinite(r["rms"]) for r in table)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_ctrl_c_stops_the_sweep_says_how_to_resume_and_leaves_no_process(tmp_path: Path) -> None:
    """Ctrl-C in a terminal sends SIGINT to the sweep's whole process group, its workers
    included: the sweep says what it kept and how to go on, the workers stop quietly (no
    tracebacks), no process of the group is left, and the parts read back."""
    args, env = _cli(tmp_path)
    proc = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 120.0
    try:
        while len(_parts(tmp_path)) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
        while _group_alive(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = _group_alive(proc.pid)
    finally:
        if _group_alive(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
    before = _parts(tmp_path)
    assert 2 <= len(before) < 12, "the sweep had finished before the interrupt"
    assert proc.returncode == 130
    assert not left, "a worker process outlived the interrupted sweep"
    assert "Traceback" not in err, err
    assert f"interrupted: {len(before)} of 12 runs" in err
    assert "the same command resumes" in err
    done = subprocess.run(args, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{len(before)} finished before (skipped)" in done.stdout
    assert len(pq.read_table(tmp_path / RESULTS)) == 12


def test_a_missing_extra_is_named(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    with pytest.raises(MissingExtraError, match=r"'distributed'.*teleosand\[sweep\]"):
        run_sweep(Sweep.builtin(NAME, parse_grid(["seed=0"]), FIXED), tmp_path, workers=1)
