"""``teleosand teleop`` and ``teleosand fit-stationary``: units and paths parsed here only."""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..control import (
    PROFILES,
    TRIGGER_SCALES,
    CommandReason,
    ControllerConfig,
    Mode,
    StickMapping,
    TriggerScale,
    fit_stationary_detector,
)
from ..errors import InvalidParameterError, MissingExtraError
from ..files.presets import Preset
from ..files.reader import read_text
from ..files.units import parse_quantity
from ..parts import Part
from ..teleop.plants import PLANTS
from ._options import command, quantity, sheet

__all__ = ["add_parsers"]

#: Table 4.1's parts (sec. 4.1-4.4) and ch. 6's variable-curvature part, as built-in scenarios.
_PARTS = ("flat", "unconstrained", "partial", "full", "variable")


def add_parsers(sub: Any) -> None:
    """Add ``teleop`` and ``fit-stationary`` to an ``argparse`` subparsers object."""
    p = command(sub, "teleop", _cmd_teleop)
    p.add_argument(
        "--sim",
        action="store_true",
        required=True,
        help="simulated force unit and robot (the only hardware so far)",
    )
    p.add_argument(
        "--part",
        default="unconstrained",
        metavar="PART",
        help=f"Table 4.1 part or ch. 6's variable curvature ({', '.join(_PARTS)}; default "
        "unconstrained), or a TOML file: a scenario, or a [part] table of any kind, a scan "
        "included",
    )
    p.add_argument(
        "--mode",
        choices=("depth", "force", "surface"),
        default="depth",
        help="what the trigger sets (default depth); surface: depth control to what remains "
        "of an excess map (a --config with a [surface] table, or --excess and --tolerance)",
    )
    p.add_argument(
        "--excess",
        metavar="MAP.npz",
        help="with --mode surface: the excess map to sand to (of `teleosand excess`)",
    )
    quantity(
        p,
        "--tolerance",
        "m",
        example_unit="um",
        default=None,
        help="with --excess: how far below the nominal surface the part may go, e.g. 4um",
    )
    p.add_argument(
        "--operator",
        choices=("sinusoid", "strokes"),
        default="sinusoid",
        help="scripted operator: the thesis's sinusoidal pass (A = 85 mm, 4 s) or "
        "end-to-end strokes with one pause (default sinusoid)",
    )
    p.add_argument(
        "--recording",
        metavar="CSV",
        help="recorded operator: columns t (s), stick (-1..1), optional trigger",
    )
    p.add_argument("--gamepad", action="store_true", help="drive it with a gamepad, in real time")
    p.add_argument("--gamepad-index", type=int, default=0, help="SDL joystick index (default 0)")
    p.add_argument(
        "--profile",
        choices=sorted(PROFILES),
        default="ch5",
        help="stick profile for strokes, recordings and the gamepad (default ch5)",
    )
    p.add_argument("--trigger", type=float, default=1.0, help="scripted trigger 0..1 (default 1)")
    p.add_argument(
        "--targets",
        choices=sorted(TRIGGER_SCALES),
        default=None,
        help="full-trigger depth and force (default: the part's Table 4.1 values)",
    )
    p.add_argument(
        "--plant",
        choices=tuple(PLANTS),
        default="full",
        help="simulated hardware non-idealities (default full)",
    )
    quantity(
        p,
        "--duration",
        "s",
        default=None,
        help="run time, e.g. 8s (default: delay + 2 periods, 20 s with a gamepad)",
    )
    quantity(p, "--rate", "Hz", default=1000.0, help="tick rate, e.g. 1kHz (default)")
    quantity(
        p,
        "--grid",
        "m",
        example_unit="mm",
        default=0.5e-3,
        help="grid spacing of the removal map, e.g. 0.5mm (default)",
    )
    p.add_argument("--config", metavar="TOML", help="controller configuration file")
    p.add_argument("--out", default="out/teleop", metavar="DIR", help="output folder")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument(
        "--bag",
        metavar="PATH",
        help="record the session as the ROS controller node's topics instead: a ROS 1 bag "
        "(*.bag) or a ROS 2 bag folder (needs the bags and ros2 extras); the stick drives it "
        "(--operator strokes or --recording); `teleosand replay PATH` replays it",
    )
    p.add_argument(
        "--bag-storage",
        choices=("mcap", "sqlite3"),
        default="mcap",
        help="storage of a ROS 2 bag (default mcap)",
    )

    p = command(sub, "fit-stationary", _cmd_fit_stationary)
    p.add_argument("speeds", metavar="SPEEDS.csv")
    p.add_argument("--out", required=True, metavar="FILE.json", help="where to write it")
    p.add_argument("--unit", default="m/s", help="unit of the speeds in the file (default m/s)")
    p.add_argument("--seed", type=int, default=0)


# ---------------------------------------------------------------- fit-stationary


def _read_speeds(path: Path, scale: float) -> np.ndarray[Any, np.dtype[np.float64]]:
    rows = list(csv.reader(read_text(path, "SPEEDS.csv").splitlines()))
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise InvalidParameterError("SPEEDS.csv", str(path), "a CSV file with speeds")
    header = [h.strip().lower() for h in rows[0]]
    try:
        float(header[0])
        cols, body = [0], rows  # no header: the first column
    except ValueError:
        body = rows[1:]
        if "speed" in header:
            cols = [header.index("speed")]
        elif "v" in header:
            cols = [header.index("v")]
        elif "vx" in header:
            cols = [header.index("vx")] + ([header.index("vy")] if "vy" in header else [])
        else:
            raise InvalidParameterError(
                "SPEEDS.csv", f"{path}: header {header}", "a column speed, v or vx"
            ) from None
    values = np.empty((len(body), len(cols)))
    for i, row in enumerate(body):
        for j, c in enumerate(cols):
            try:
                values[i, j] = float(row[c])
            except (ValueError, IndexError):
                values[i, j] = math.nan
            if not math.isfinite(values[i, j]):
                line = i + 1 + (len(rows) - len(body))
                raise InvalidParameterError(
                    "SPEEDS.csv", f"{path}:{line}", "a finite number in every row"
                )
    return np.asarray(np.hypot.reduce(values, axis=1) * scale)


def _cmd_fit_stationary(args: argparse.Namespace) -> int:
    """Fit the stationary-sander detector to recorded speeds.

    Fit the two-component Gaussian mixture of thesis sec. 5.2 to the speeds in SPEEDS.csv (a
    column 'speed', 'v' or 'vx' [+ 'vy'], or a single column without a header) and write it as
    JSON.
    """
    scale = parse_quantity(f"1{args.unit}", "m/s", name="--unit")
    path = Path(args.speeds)
    speeds = _read_speeds(path, scale)
    detector = fit_stationary_detector(speeds, seed=args.seed, source=f"fitted to {path.name}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(detector.to_json() + "\n", encoding="utf-8")
    s = detector.stationary_component
    print(f"{speeds.size} speeds from {path}")
    print(
        f"stationary component: weight {detector.weights[s]:.3f}, "
        f"std {detector.stds[s] * 1e3:.4g} mm/s; moving: weight {detector.weights[1 - s]:.3f}, "
        f"std {detector.stds[1 - s] * 1e3:.4g} mm/s"
    )
    print(f"posterior 0.5 at {detector.crossover_speed() * 1e3:.4g} mm/s; written to {out}")
    return 0


# ---------------------------------------------------------------- teleop


def _recorded_script(
    path: Path, trigger: float, mode: Mode
) -> Callable[[float], tuple[float, float, Mode]]:
    rows = list(csv.DictReader(read_text(path, "--recording").splitlines()))
    if not rows or "t" not in rows[0] or "stick" not in rows[0]:
        raise InvalidParameterError("--recording", str(path), "a CSV with columns t, stick")
    try:
        t = np.array([float(r["t"]) for r in rows])
        stick = np.array([float(r["stick"]) for r in rows])
        pull = np.array([float(r.get("trigger") or trigger) for r in rows])
    except (ValueError, TypeError):  # TypeError: a short row leaves a cell None
        raise InvalidParameterError(
            "--recording", str(path), "numbers in t, stick in every row"
        ) from None
    if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0.0)):
        raise InvalidParameterError("--recording", str(path), "finite, increasing times t")

    def script(now: float) -> tuple[float, float, Mode]:
        k = int(np.searchsorted(t, now, side="right")) - 1
        if k < 0:
            return (0.0, 0.0, mode)
        return (float(stick[k]), float(pull[k]), mode)

    return script


def _table41_part(name: str) -> tuple[Part, TriggerScale, Preset, tuple[float, float]]:
    """The part, full-trigger targets, preset and sinusoid (amplitude m, period s) of ``name``.

    They come from the built-in scenarios: a Table 4.1 part's depth-control and constant-force
    cells give the depth and the force; the variable-curvature part takes ch. 6's targets. A
    TOML file (a scenario, or a ``[part]`` table) gives its part; a scenario also its preset,
    its sinusoid and its depth-control depth; the rest are ch. 6's constant-curvature targets,
    the thesis's curved-part preset and the 4 s sinusoid, its amplitude at most 85 mm.
    """
    from ..files.presets import load_preset
    from ..files.scenario import load_builtin, load_part_file
    from ..sim import ConstantForce, DepthControl, Sinusoid

    if name not in _PARTS:
        if not Path(name).is_file():
            raise InvalidParameterError(
                "--part", name, f"one of {', '.join(_PARTS)}, or a TOML file that exists"
            )
        part, scenario = load_part_file(name, "--part")
        preset = scenario.preset if scenario is not None else load_preset("thesis-curved")
        targets = TRIGGER_SCALES["ch6-constant"]
        if scenario is not None and isinstance(scenario.strategy, DepthControl):
            targets = TriggerScale(scenario.strategy.depth, targets.max_force)
        R = preset.sander.pad_radius
        amplitude, period = min(0.085, 0.5 * part.length - R - 10e-3), 4.0
        if scenario is not None and isinstance(scenario.trajectory, Sinusoid):
            amplitude, period = scenario.trajectory.amplitude, scenario.trajectory.period
        if amplitude <= 0.0:
            raise InvalidParameterError(
                "--part", name, f"a part longer than the pad and 10 mm each side ({part.label})"
            )
        return part, targets, preset, (amplitude, period)
    if name == "variable":
        depth = load_builtin("variable-curvature-depth")
        targets = TRIGGER_SCALES["ch6-variable"]
    else:
        depth, force = (load_builtin(f"table41-{name}-{kind}") for kind in ("depth", "force"))
        assert isinstance(depth.strategy, DepthControl)
        assert isinstance(force.strategy, ConstantForce)
        targets = TriggerScale(depth.strategy.depth, force.strategy.force)
    path = depth.trajectory
    assert isinstance(path, Sinusoid)
    return depth.part, targets, depth.preset, (path.amplitude, path.period)


def _cmd_teleop(args: argparse.Namespace) -> int:
    """Run the teleoperation loop (in simulation).

    Run the robot PC's loop - controller, force unit, robot - in simulated time with a scripted
    operator, or in real time driven by a gamepad (--gamepad), and write the removal map
    (removal.npz), the time series (series.npz, series.csv) and a figure (teleop.png) into
    --out.
    """
    from ..files.controller import load_controller_config
    from ..sim.metrics import centreline_variation, region
    from ..teleop.operators import (
        GamepadOperator,
        OperatorSource,
        ScriptedOperator,
        StickMotion,
        sinusoid_motion,
        stroke_script,
    )
    from ..teleop.plots import plot_teleop
    from ..teleop.run import run_teleop_sim

    mode = Mode(args.mode)
    part, targets, preset, (amplitude, period) = _table41_part(args.part)
    if args.targets is not None:
        targets = TRIGGER_SCALES[args.targets]
    if args.config:
        base = load_controller_config(args.config)
        config = ControllerConfig(**{**_fields(base), "targets": targets}) if args.targets else base
    else:
        config = ControllerConfig(preset.sander, preset.preston, targets=targets, max_force=80.0)

    config = _surface(args, mode, config)
    plant = PLANTS[args.plant]
    if not args.config:  # the stationary detector's lead is the simulated robot's delay
        config = replace(config, cues=replace(config.cues, command_lead=plant.delay))
    if config.surface is not None:
        # Sanding to a tolerance, the controller is told the simulated unit it drives (unless
        # its configuration says): its lag, which it tracks and looks ahead over, and the
        # least force it presses.
        bandwidth = plant.force_bandwidth
        lag = 0.0 if bandwidth is None else 1.0 / (2.0 * math.pi * bandwidth)
        config = replace(
            config,
            force_response=config.force_response or lag,
            min_force=max(config.min_force, plant.min_force),
        )
    R = config.sander.pad_radius
    # Keep the whole pad on the part, with room for the robot to brake from an instant stop
    # of the commanded path (0.18 m/s at 2 m/s^2 overshoots by 8 mm).
    travel = 0.5 * part.length - R - 10e-3
    mapping = StickMapping(PROFILES[args.profile], (-travel, travel), 0.0)
    press_at = plant.delay  # the operator pulls the trigger once the robot moves
    operator: OperatorSource
    motion: Callable[[float, Any], tuple[float, float]]
    gamepad = None
    start = (0.0, 0.0)
    script: Callable[[float], tuple[float, float, Mode]] | None = None
    if args.bag and (args.gamepad or not (args.recording or args.operator == "strokes")):
        raise InvalidParameterError(
            "--bag",
            args.bag,
            "used with a scripted stick (--operator strokes or --recording): the controller "
            "node's loop takes its motion from the stick",
        )
    if args.gamepad:
        from ..devices.gamepad import PygameGamepad

        t_start = time.monotonic()
        gamepad = PygameGamepad(args.gamepad_index, clock=lambda: time.monotonic() - t_start)
        operator, motion = GamepadOperator(gamepad, mode), StickMotion(mapping)
        duration = 20.0 if args.duration is None else args.duration
    elif args.recording:
        script = _recorded_script(Path(args.recording), args.trigger, mode)
        operator = ScriptedOperator(script)
        motion = StickMotion(mapping)
        duration = 20.0 if args.duration is None else args.duration
    elif args.operator == "strokes":
        script = stroke_script(mapping, trigger=args.trigger, mode=mode, press_at=press_at)
        operator, motion = ScriptedOperator(script), StickMotion(mapping)
        duration = 20.0 if args.duration is None else args.duration
    else:
        operator = ScriptedOperator(lambda t: (0.0, args.trigger if t >= press_at else 0.0, mode))
        # From rest at an end: the robot cannot start at full speed (see sinusoid_motion).
        motion = sinusoid_motion(amplitude, period, from_end=True)
        start = (-amplitude, 0.0)
        duration = plant.delay + 2 * period if args.duration is None else args.duration

    if args.bag:
        assert script is not None
        params = _node_params(args, preset, targets, plant, config)
        return _record_bag(args, params, script, plant, duration, start)

    pace = None
    if gamepad is not None:
        t0 = time.monotonic()

        def pace(_: object, t: float) -> None:
            lag = t - (time.monotonic() - t0)
            if lag > 0.0:
                time.sleep(lag)

    try:
        run = run_teleop_sim(
            part,
            config,
            operator,
            motion,
            plant=plant,
            duration=duration,
            rate=args.rate,
            grid=args.grid,
            start=start,
            tick=pace,
        )
    finally:
        if gamepad is not None:
            gamepad.close()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    assert run.removal is not None
    run.removal.save(out / "removal.npz")
    run.save_series(out / "series.npz", out / "series.csv")
    title = f"{part.label}; {mode.value} mode; {plant.name}"
    written = ["removal.npz", "series.npz", "series.csv"]
    figure_note = ""
    try:
        plot_teleop(run, out / "teleop.png", title)
        written.append("teleop.png")
    except MissingExtraError as err:  # the data are the result; the figure is optional
        figure_note = f"figure skipped: {err}"

    reasons = run.reasons()
    counts = {r.value: reasons.count(r) for r in CommandReason if reasons.count(r)}
    summary: dict[str, Any] = {
        "part": part.label,
        "mode": mode.value,
        "plant": plant.name,
        "ticks": len(reasons),
        "duration_s": duration,
        "reasons": counts,
        "force_mean_N": float(np.mean(run.series["force_on_part"])),
        "force_max_N": float(np.max(run.series["force_on_part"])),
        "depth_max_m": float(run.removal.depth.max()),
        "faults": run.faults,
        "files": [str(out / n) for n in written],
    }
    if config.surface is not None:
        summary["surface"] = _surface_summary(config, run)
    eta = run.removal.efficiency
    if config.wear is not None and eta is not None:  # the simulated sheet's
        summary["wear"] = {
            "model": config.wear.label,
            "unit": config.wear.unit,
            "used_start": config.paper_used,
            "used_end": run.removal.paper_used,
            "efficiency_first": float(eta[0]),
            "efficiency_last": float(eta[-1]),
        }
    try:
        v = centreline_variation(run.removal, region(run.removal, "span"))
        summary["centreline_rms"] = v.rms
    except InvalidParameterError:
        summary["centreline_rms"] = None
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{title}: {len(reasons)} ticks over {duration:g} s")
        print("reasons      " + ", ".join(f"{k} {v}" for k, v in counts.items()))
        print(
            f"force        mean {summary['force_mean_N']:.3f} N, max {summary['force_max_N']:.3f} N"
        )
        print(f"max depth    {summary['depth_max_m'] * 1e6:.4g} um")
        if "wear" in summary:
            print(f"sheet        {sheet(summary['wear'])}")
        if "surface" in summary:
            sf = summary["surface"]
            print(
                f"surface      residual {sf['residual_rms_m'] * 1e6:.3g} um RMS over the "
                f"{sf['filled_area_m2'] * 1e6:.4g} mm^2 of filler the pad swept; "
                f"{sf['over_sanded_area_m2'] * 1e6:.4g} mm^2 over-sanded beyond "
                f"{sf['tolerance_m'] * 1e6:g} um, deepest {sf['max_over_sanding_m'] * 1e6:.3g} "
                "um below"
            )
        if summary["centreline_rms"] is not None:
            print(f"centreline   RMS of h/h_max - 1 over the span: {summary['centreline_rms']:.4f}")
        print(f"written to   {out}/")
        if figure_note:
            print(figure_note)
    return 0


def _surface(args: argparse.Namespace, mode: Mode, config: ControllerConfig) -> ControllerConfig:
    """The configuration with --excess and --tolerance's target; a map for surface mode."""
    if args.excess is not None or args.tolerance is not None:
        if mode is not Mode.SURFACE:
            raise InvalidParameterError(
                "--excess/--tolerance",
                "given",
                f"given with --mode surface only (not {mode.value})",
            )
        if args.excess is None or args.tolerance is None:
            missing = "--excess" if args.excess is None else "--tolerance"
            raise InvalidParameterError(
                missing, "missing", "given: --excess and --tolerance go together"
            )
        if args.bag:
            raise InvalidParameterError(
                "--excess",
                args.excess,
                "absent with --bag (give the map in the --config "
                "file's [surface] table, which the controller node reads)",
            )
        from ..control.surface import SurfaceTarget
        from ..files.excess import read_excess

        target = SurfaceTarget(read_excess(args.excess), args.tolerance)
        config = replace(config, surface=target)
    if mode is Mode.SURFACE and config.surface is None:
        raise InvalidParameterError(
            "--mode",
            "surface",
            "given with an excess map to sand to: a --config file with a [surface] table, or "
            "--excess MAP.npz --tolerance 4um (`teleosand excess` makes the map)",
        )
    return config


def _surface_summary(config: ControllerConfig, run: Any) -> dict[str, float]:
    """How close the run came to the nominal surface of its map (SI units), over the band
    the pad swept."""
    from ..sim.residual import residual_metrics, swept_band
    from ..study.excess import removal_on_map

    target = config.surface
    assert target is not None
    e, r = target.excess, run.removal
    x, y = run.series["x_true"], run.series["y_true"]
    band = swept_band(e.x, e.y, (float(x.min()), float(x.max())), config.sander.pad_radius,
                      float(np.mean(y)))  # fmt: skip
    removal = removal_on_map(e, r.x, r.y, r.depth)
    m = residual_metrics(e, removal, tolerance=target.tolerance, band=band)
    return {
        "tolerance_m": target.tolerance,
        "residual_rms_m": m.residual_rms,
        "over_sanded_area_m2": m.over_sanded_area,
        "max_over_sanding_m": m.max_over_sanding,
        "filled_area_m2": m.filled_area,
    }


def _node_params(
    args: argparse.Namespace,
    preset: Preset,
    targets: TriggerScale,
    plant: Any,
    config: ControllerConfig,
) -> dict[str, Any]:
    """The controller node's parameters for the controller ``teleop`` would run."""
    if args.part in _PARTS:
        part = (
            "variable-curvature-depth" if args.part == "variable" else f"table41-{args.part}-depth"
        )
    else:
        part = str(Path(args.part).resolve())
    params: dict[str, Any] = {
        "part": part,
        "rate": f"{args.rate!r}Hz",
        "mode": args.mode,
        "operator": {"profile": args.profile},
    }
    scale = {"max_depth": f"{targets.max_depth!r}m", "max_force": f"{targets.max_force!r}N"}
    if args.config:
        params["config"] = str(Path(args.config).resolve())
        if args.targets:
            params["targets"] = scale
    else:  # teleop's own: the part's preset and targets, 80 N, the plant's delay as the lead
        params["preset"] = _preset_param(preset, Path(args.out))
        params["targets"] = scale
        params["limits"] = {"max_force": f"{config.max_force!r}N"}
        params["stationary"] = {"command_lead": f"{config.cues.command_lead!r}s"}
    return params


def _preset_param(preset: Preset, out: Path) -> str:
    """The node's ``~preset``: a built-in name, or a preset file written into ``out`` for a
    preset of a file or one a scenario changed (its ``preston``), which no name gives."""
    from ..files.presets import load_preset, preset_names, write_preset

    if preset.name in preset_names() and load_preset(preset.name) == preset:
        return preset.name
    path = (out / "preset.toml").resolve()
    write_preset(path, preset, "the preset of the recorded session's controller")
    return str(path)


def _record_bag(
    args: argparse.Namespace,
    params: dict[str, Any],
    script: Callable[[float], tuple[float, float, Mode]],
    plant: Any,
    duration: float,
    start: tuple[float, float],
) -> int:
    from ..ros2.session import record_sim_session

    session = record_sim_session(
        args.bag, params, script, plant=plant, duration=duration, start=start,
        storage=args.bag_storage,
    )  # fmt: skip
    summary = {
        "bag": str(session.path),
        "ticks": session.ticks,
        "duration_s": duration,
        "reasons": session.reasons,
        "messages": session.messages,
        "params": params,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{session.ticks} ticks over {duration:g} s written to {session.path}")
        print("reasons      " + ", ".join(f"{k} {v}" for k, v in session.reasons.items()))
        print("topics       " + ", ".join(f"{k} {v}" for k, v in session.messages.items()))
    return 0


def _fields(config: ControllerConfig) -> dict[str, Any]:
    return {name: getattr(config, name) for name in config.__dataclass_fields__}
