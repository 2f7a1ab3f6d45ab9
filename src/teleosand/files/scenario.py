"""Scenario files: a simulation described in TOML, with units written out.

A scenario names a preset (a tool and a Preston coefficient), a part, a trajectory, a
strategy and, optionally, the actuation's non-idealities, the metric region and a reference
result. Every dimensional value is a string with its unit (``"104mm"``, ``"4s"``,
``"18.5N"``, ``"10um"``, ``"2/m"``), parsed here, at the edge, by the one reader of
:mod:`teleosand.files.reader`; the simulator sees SI floats only. The ``[part]`` table is a
part table of :mod:`teleosand.files.part` (``kind = "flat"``, ``"constant"`` or
``"variable"``, or ``"scan"`` for a scan file, its path relative to the scenario's), read as
protocols and the ROS ``~part`` file read theirs, plus ``max_overhang``: the share of the pad's
diameter (a plain number, 0 by default) that may hang over the part's ends (see
:func:`teleosand.sim.simulate`). Unknown keys, bare
numbers and wrong units, non-finite values and a trajectory that takes the pad off the part
raise :class:`~teleosand.errors.FieldError` naming the field (``part.length``) and the file.

**The tool.** ``preset = "..."`` names a built-in preset (the thesis's round orbital sanders,
``palm-quarter-sheet``, ``rotary-polisher-125``, ``belt-75``); a ``[tool]`` table
(:func:`teleosand.files.tool.read_tool`) describes a tool instead, and with a preset it
replaces the preset's tool while the preset still gives the Preston coefficient. A top-level
``preston`` (a plain number, m s^2/kg) gives or replaces the coefficient; without a preset it
is required. A rectangular pad's orientation on the part is the table's ``angle``, read as
the angle from the part's x axis to the pad's length axis (the pad holds it while it moves;
see :func:`teleosand.sim.simulate`); with a preset's tool, ``pad_orientation = "30deg"`` at
the top level sets it (the key the controller configuration uses for the same thing).
``speed_model`` (``"orbit"``, ``"elliptic"``, ``"pad-rotation"``) and ``part.max_overhang``
are for round orbital sanders only; another tool's kind says its speed, as a ``[tool]``
table's orbital kind does (``pad_speed``, ``travel``).

**The sheet's wear.** A ``[wear]`` table (:mod:`teleosand.files.wear`: ``floor = 0.4``,
``volume_scale = "10cm^3"``, ``used = "2cm^3"``) makes the sheet dull as it sands (see
:func:`teleosand.sim.simulate`'s ``wear``); without one the sheet stays fresh.

The scenarios of thesis Table 4.1 ship in ``teleosand/files/scenarios/``, with scenarios like
them for the other tools (``tools-*``); see :func:`builtin_names`.

Examples
--------
>>> s = load_builtin("table41-partial-depth")
>>> s.part.label, s.strategy.label
('curved 250 x 60 mm, k = (1.328, 0.855) 1/m', 'depth control 12 um')
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import FieldError, InvalidParameterError
from ..parts import Part
from ..removal import (
    EllipticSpeed,
    OrbitalMotion,
    OrbitSpeed,
    PadRotationSpeed,
    Preston,
    RectangularPad,
    RotaryMotion,
    SpeedModel,
    Tool,
    WearModel,
)
from ..sim import (
    Actuation,
    ConstantForce,
    ConstantRemovalRate,
    DepthControl,
    Recorded,
    SimulationResult,
    Sinusoid,
    Strategy,
    Trajectory,
    TrapezoidalMotion,
    simulate,
)
from ..sim.engine import Engine, check_on_part, check_tool_on_part, tool_label
from ..sim.metrics import REGION_NAMES
from .part import parse_part, read_part
from .presets import Preset, preset_names, read_preset
from .reader import Fields, parse_toml, read_text, read_toml
from .tool import read_tool
from .units import parse_quantity
from .wear import read_wear

__all__ = [
    "TABLE_4_1",
    "TOOL_VALIDATION",
    "Reference",
    "Scenario",
    "builtin_names",
    "builtin_text",
    "load_builtin",
    "load_part_file",
    "load_scenario",
    "load_scenario_text",
    "parse_part",
    "parse_scenario",
]

# (part, strategy, built-in scenario) of the eight simulation cells of thesis Table 4.1.
TABLE_4_1: tuple[tuple[str, str, str], ...] = tuple(
    (part, strategy, f"table41-{part}-{strategy}")
    for part in ("flat", "unconstrained", "partial", "full")
    for strategy in ("force", "depth")
)


# (tool, part, strategy, built-in scenario) of the scenarios like Table 4.1 for the other tools.
TOOL_VALIDATION: tuple[tuple[str, str, str, str], ...] = tuple(
    (tool, part, strategy, f"tools-{tool}-{part}-{strategy}")
    for tool in ("palm", "rotary", "belt")
    for part in ("flat", "convex", "gentle", "cylinder")
    for strategy in ("force", "depth")
)


@dataclass(frozen=True, slots=True)
class Reference:
    """A published result the scenario should reproduce: the RMS variation of the
    centreline over the span (no units) and where it was published."""

    rms: float
    source: str


@dataclass(frozen=True, slots=True)
class Scenario:
    """A simulation, fully described (SI units inside).

    ``preset`` holds the tool that runs (a ``[tool]`` table's, or the named preset's) and the
    Preston coefficient; ``speed_model`` is that of a round orbital sander (another tool's
    kind gives its own speed).
    """

    name: str
    description: str
    preset: Preset
    part: Part
    trajectory: Trajectory
    strategy: Strategy
    speed_model: SpeedModel
    grid: float
    actuation: Actuation | None
    region: str
    band: float | None
    reference: Reference | None
    source: str | None
    max_overhang: float = 0.0
    wear: WearModel | None = None
    paper_used: float = 0.0

    def run(
        self,
        *,
        engine: Engine = "fast",
        centreline_only: bool = False,
        progress: Callable[[int, int], None] | None = None,
    ) -> SimulationResult:
        """Simulate the scenario (see :func:`teleosand.sim.simulate`)."""
        tool = self.preset.tool
        if not tool.is_round_orbital:
            return simulate(
                self.part,
                self.trajectory,
                self.strategy,
                tool=tool,
                preston=self.preset.preston,
                grid=self.grid,
                actuation=self.actuation,
                engine=engine,
                centreline_only=centreline_only,
                progress=progress,
                info={"scenario": self.name, "preset": self.preset.name},
                wear=self.wear,
                paper_used=self.paper_used,
            )
        return simulate(
            self.part,
            self.trajectory,
            self.strategy,
            sander=self.preset.sander,
            preston=self.preset.preston,
            speed_model=self.speed_model,
            grid=self.grid,
            actuation=self.actuation,
            engine=engine,
            centreline_only=centreline_only,
            progress=progress,
            info={"scenario": self.name, "preset": self.preset.name},
            max_overhang=self.max_overhang,
            wear=self.wear,
            paper_used=self.paper_used,
        )

    @property
    def tool_label(self) -> str:
        """What runs: the preset's name (or "[tool] table") and the tool's description."""
        return f"{self.preset.name}: {tool_label(self.preset.tool)}"


def _trajectory(t: Fields, base: Path | None) -> Trajectory:
    kind = t.text("kind", choices=("sinusoid", "trapezoidal", "recorded"))
    traj: Trajectory
    if kind == "sinusoid":
        traj = Sinusoid(
            amplitude=t.quantity("amplitude", "m"),
            period=t.quantity("period", "s"),
            periods=t.integer("periods", 1, low=1),
            sample_rate=t.quantity("sample_rate", "Hz"),
            centre_x=t.quantity("centre_x", "m", "0mm"),
            centre_y=t.quantity("centre_y", "m", "0mm"),
            direction=t.quantity("direction", "rad", "0deg"),
        )
    elif kind == "trapezoidal":
        decel: float | None
        raw = t.raw("max_deceleration", "same")
        if raw == "unlimited":
            decel = math.inf
        elif raw == "same":
            decel = None
        else:
            decel = t.quantity("max_deceleration", "m/s^2")
        traj = TrapezoidalMotion(
            start=t.point("start", "m"),
            end=t.point("end", "m"),
            max_speed=t.quantity("max_speed", "m/s"),
            max_acceleration=t.quantity("max_acceleration", "m/s^2"),
            max_deceleration=decel,
            strokes=t.integer("strokes", 1, low=1),
            dwell=t.quantity("dwell", "s", "0s"),
            sample_rate=t.quantity("sample_rate", "Hz"),
        )
    else:
        name = t.text("file")
        path = Path(name) if base is None or Path(name).is_absolute() else base / name
        time_scale = parse_quantity("1" + t.text("time_unit", "s", choices=("s", "ms")), "s")
        length_scale = parse_quantity(
            "1" + t.text("length_unit", "m", choices=("m", "mm", "um", "in")), "m"
        )
        traj = Recorded.from_csv_text(
            read_text(path, t.name("file"), source=t.source),
            str(path),
            time_scale=time_scale,
            length_scale=length_scale,
        )
    t.finish()
    return traj


def _strategy(t: Fields) -> Strategy:
    kind = t.text("kind", choices=("constant-force", "depth", "removal-rate"))
    strategy: Strategy
    if kind == "constant-force":
        strategy = ConstantForce(t.quantity("force", "N"))
    elif kind == "depth":
        width = t.text("width", "exact", choices=("exact", "thesis"))
        strategy = DepthControl(
            t.quantity("depth", "m"), "thesis" if width == "thesis" else "exact"
        )
    else:
        strategy = ConstantRemovalRate(t.quantity("rate", "m/s"))
    t.finish()
    return strategy


def _actuation(t: Fields) -> Actuation:
    bandwidth = t.quantity("force_bandwidth", "Hz") if t.has("force_bandwidth") else None
    act = Actuation(
        force_bandwidth=bandwidth,
        command_delay=t.quantity("command_delay", "s", "0s"),
        min_force=t.quantity("min_force", "N", "0N"),
    )
    t.finish()
    return act


def _speed_model(t: Fields) -> SpeedModel:
    kind = t.text("speed_model", "orbit", choices=("orbit", "elliptic", "pad-rotation"))
    if kind == "pad-rotation":
        return PadRotationSpeed(t.quantity("pad_speed", "rad/s"))
    if t.has("pad_speed"):
        raise t.error("pad_speed", t.raw("pad_speed"), "absent unless speed_model = 'pad-rotation'")
    return EllipticSpeed() if kind == "elliptic" else OrbitSpeed()


def _preset(top: Fields, base: Path | None) -> Preset:
    """The tool and Preston coefficient: the preset (a built-in name, or a preset file's path
    relative to ``base``, the scenario's folder), its tool replaced by a ``[tool]`` table,
    its coefficient by ``preston``; the pad's ``pad_orientation`` on the part."""
    named = None
    if top.has("preset"):
        named = read_preset(top, base=base)
    has_table = top.has("tool")
    if named is None and not has_table:
        allowed = f"a preset ({', '.join(preset_names())}, or a preset file) or a [tool] table"
        raise top.error("preset", None, allowed)
    if has_table:
        tool = read_tool(top.sub("tool"))
    else:
        assert named is not None
        tool = named.tool
    if top.has("preston"):
        preston = Preston(top.number("preston", low=0.0, strict=True))
    elif named is not None:
        preston = named.preston
    else:
        raise top.error("preston", None, "given (the field is missing): a Preston coefficient "
                        "in m s^2/kg (e.g. 1.362e-9) is needed with a [tool] table and no "
                        "preset")  # fmt: skip
    if top.has("pad_orientation"):
        if has_table:
            raise top.error(
                "pad_orientation", top.raw("pad_orientation"),
                "absent with a [tool] table (its angle is the pad's orientation on the part)",
            )  # fmt: skip
        if not isinstance(tool.shape, RectangularPad):
            raise top.error(
                "pad_orientation", top.raw("pad_orientation"),
                f"absent for the round pad of {named.name if named else 'the [tool] table'} "
                "(a round pad is the same at every orientation; pad_orientation turns a "
                "rectangular or square one)",
            )  # fmt: skip
        angle = top.quantity("pad_orientation", "rad")
        tool = Tool(
            RectangularPad(tool.shape.length, tool.shape.width, angle),
            tool.kind,
            tool.pad_modulus,
            tool.pad_thickness,
            tool.max_compression_fraction,
        )
    if named is not None and not has_table:
        return Preset(named.name, named.description, tool, preston)
    label = f"{named.name} with a [tool] table" if named is not None else "[tool] table"
    return Preset(label, "", tool, preston)


def parse_scenario(
    data: Mapping[str, Any], *, source: str | None = None, base: Path | None = None
) -> Scenario:
    """A :class:`Scenario` from the parsed TOML ``data``.

    ``source`` names the file in error messages; ``base`` is the folder that relative
    paths (recorded trajectories) start from.
    """
    top = Fields(data, source=source)
    try:
        name = top.text("name")
        description = top.text("description", "")
        preset = _preset(top, base)
        grid = top.quantity("grid", "m", "0.25mm")
        round_orbital = preset.tool.is_round_orbital
        from_table = top.has("tool")
        if (from_table or not round_orbital) and top.has("speed_model"):
            allowed = "absent for this tool (its kind gives the abrasive speed)"
            raise top.error("speed_model", top.raw("speed_model"), allowed)
        kind = preset.tool.kind
        if from_table and isinstance(kind, OrbitalMotion):
            speed_model = kind.speed_model  # pad_speed and travel of the table's tool
        else:
            speed_model = _speed_model(top)
        part_table = top.sub("part")
        part = read_part(part_table, base)
        overhang = part_table.number("max_overhang", 0.0, low=0.0)
        if overhang >= 1.0:
            raise part_table.error(
                "max_overhang", overhang, ">= 0 and < 1 (a share of the pad's diameter)"
            )
        if overhang > 0.0 and not round_orbital:
            allowed = "0 for this tool (the cut contact over an end: round orbital pads only)"
            raise part_table.error("max_overhang", overhang, allowed)
        part_table.finish()
        trajectory = _trajectory(top.sub("trajectory"), base)
        strategy = _strategy(top.sub("strategy"))
        actuation = _actuation(top.sub("actuation")) if top.has("actuation") else None
        region, band = "span", None
        if top.has("metrics"):
            metrics = top.sub("metrics")
            region = metrics.text("region", "span", choices=REGION_NAMES)
            band = metrics.quantity("band", "m") if metrics.has("band") else None
            metrics.finish()
        reference = None
        if top.has("reference"):
            ref = top.sub("reference")
            reference = Reference(ref.number("rms"), ref.text("source", ""))
            ref.finish()
        wear, paper_used = read_wear(top.sub("wear")) if top.has("wear") else (None, 0.0)
        if wear is not None and (
            isinstance(kind, RotaryMotion) or isinstance(speed_model, PadRotationSpeed)
        ):
            allowed = (
                "absent for this tool: the sheet's volume rate needs an abrasive speed "
                "constant over the pad (an orbital pad that does not turn, or a belt)"
            )
            raise top.error("wear", wear.label, allowed)
        top.finish()
        if round_orbital:
            check_on_part(part, trajectory.samples(), preset.sander.pad_radius, overhang)
        else:
            check_tool_on_part(part, trajectory.samples(), preset.tool)
    except FieldError as err:
        if err.source is None and source is not None:
            raise FieldError(err.name, err.value, err.allowed, source=source) from None
        raise
    except InvalidParameterError as err:  # from the parameter objects: name the field
        raise FieldError(err.name, err.value, err.allowed, source=source) from None
    return Scenario(
        name=name,
        description=description,
        preset=preset,
        part=part,
        trajectory=trajectory,
        strategy=strategy,
        speed_model=speed_model,
        grid=grid,
        actuation=actuation,
        region=region,
        band=band,
        reference=reference,
        source=source,
        max_overhang=overhang,
        wear=wear,
        paper_used=paper_used,
    )


def _apply_overrides(data: dict[str, Any], overrides: Sequence[str], source: str) -> None:
    """Set ``KEY=VALUE`` overrides (dotted keys) in ``data``; values are TOML or text.

    An empty value (``KEY=``) removes the key, so that a table can change kind.
    """
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise FieldError("--set", item, "KEY=VALUE, e.g. strategy.width=thesis")
        *parents, leaf = key.strip().split(".")
        node = data
        for i, parent in enumerate(parents):
            child = node.setdefault(parent, {})
            if not isinstance(child, dict):
                raise FieldError(".".join(parents[: i + 1]), child, "a table", source=source)
            node = child
        if not text.strip():
            node.pop(leaf, None)
            continue
        try:
            node[leaf] = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            node[leaf] = text  # a bare word or quantity: take it as a string


def load_scenario(path: str | Path, overrides: Sequence[str] = ()) -> Scenario:
    """Read a scenario file; ``overrides`` are ``KEY=VALUE`` strings applied first."""
    p = Path(path)
    return _load_text(read_text(p, "scenario"), str(p), p.parent, overrides)


def load_scenario_text(
    text: str, source: str, *, base: str | Path | None = None, overrides: Sequence[str] = ()
) -> Scenario:
    """A scenario from its TOML ``text``, as :func:`load_scenario` reads a file's.

    ``source`` names it in errors; relative paths in it start from the folder ``base``;
    ``overrides`` are ``KEY=VALUE`` strings applied first. A process that has the text but
    not the file (a worker of a sweep) loads the scenario with this.

    Examples
    --------
    >>> text = resources.files("teleosand.files").joinpath(
    ...     "scenarios/table41-flat-force.toml").read_text("utf-8")
    >>> load_scenario_text(text, "mine.toml", overrides=["strategy.force=30N"]).strategy.label
    'constant force 30 N'
    """
    return _load_text(text, source, None if base is None else Path(base), overrides)


def _load_text(text: str, source: str, base: Path | None, overrides: Sequence[str]) -> Scenario:
    data = parse_toml(text, "scenario", source=source)
    _apply_overrides(data, overrides, source)
    return parse_scenario(data, source=source, base=base)


def builtin_names() -> list[str]:
    """Names of the scenarios shipped in ``teleosand/files/scenarios/``."""
    folder = resources.files(__package__).joinpath("scenarios")
    return sorted(p.name[: -len(".toml")] for p in folder.iterdir() if p.name.endswith(".toml"))


def builtin_text(name: str) -> str:
    """The TOML text of a scenario shipped with teleosand, by name (see
    :func:`builtin_names`)."""
    if name not in builtin_names():
        raise FieldError("scenario", name, f"one of {', '.join(builtin_names())}")
    return resources.files(__package__).joinpath(f"scenarios/{name}.toml").read_text("utf-8")


def load_builtin(name: str, overrides: Sequence[str] = ()) -> Scenario:
    """A scenario shipped with teleosand, by name (see :func:`builtin_names`)."""
    return _load_text(builtin_text(name), f"{name}.toml", None, overrides)


def load_part_file(
    path: str | Path, name: str, *, source: str | None = None
) -> tuple[Part, Scenario | None]:
    r"""The part of the TOML file ``path``, named by the field or option ``name``.

    The file is a scenario (its part is returned with it), or holds just a scenario-style
    ``[part]`` table (then the scenario is None). Relative paths in the part table (a scan's
    ``file``) start from the file's folder. ``source`` is where ``name`` was written, for
    errors about the file itself.

    Examples
    --------
    >>> import tempfile
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = (Path(d) / "p.toml").write_text(
    ...         '[part]\nkind = "flat"\nlength = "300mm"\nwidth = "90mm"\n', encoding="utf-8")
    ...     part, scenario = load_part_file(Path(d) / "p.toml", "--part")
    >>> part.label, scenario
    ('flat 300 x 90 mm', None)
    """
    p = Path(path)
    data = read_toml(p, name, source=source)
    if "trajectory" in data:
        scenario = load_scenario(p)
        return scenario.part, scenario
    if "part" not in data:
        allowed = "a scenario file or a TOML file with a [part] table"
        raise FieldError(name, str(p), allowed, source=source)
    top = Fields(data, source=str(p))
    table = top.sub("part")
    part = read_part(table, p.parent)
    table.finish()
    top.finish()
    return part, None
