"""Experiment protocols: what a participant sees and does, read from TOML with units written out.

A protocol (thesis ch. 5-7) is a list of consent and instruction slides, a practice part,
the trials - each a control method on a part, in a random order per participant - and a
7-point Likert questionnaire comparing, for each part, the two tests on it ("test A" is the
one the participant did first). Dimensional values are strings with their unit (``"250mm"``,
``"18.5N"``, ``"10um"``, ``"90s"``, ``"60Hz"``), parsed here, at the edge; everything the
protocol hands on is SI. Unknown keys and bad values raise :class:`FieldError` naming the
field and the file.

Two protocols ship in ``teleosand/experiments/protocols/``: ``ch7-virtual`` (the default:
flat and variable-curvature parts, ch. 7's limits) and ``ch5-virtual`` (one flat part,
over-sanding shown or hidden, ch. 5's limits).

Examples
--------
>>> p = load_builtin_protocol("ch7-virtual")
>>> [c.label for c in p.conditions]
['flat / constant force', 'flat / depth control', 'variable / constant force', \
'variable / depth control']
>>> p.order_for(1) == p.order_for(1), sorted(p.order_for(1))
(True, [0, 1, 2, 3])
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import random
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from ..control import PROFILES, Mode, OperatorProfile, TriggerScale
from ..errors import FieldError, InvalidParameterError
from ..files.presets import load_preset, preset_names
from ..files.units import parse_quantity
from ..parts import ConstantCurvaturePart, FlatPart, Part, VariableCurvaturePart
from ..removal import Preston, Sander

__all__ = [
    "METHOD_LABELS",
    "Colours",
    "Condition",
    "FieldError",
    "Method",
    "PartSpec",
    "Protocol",
    "Questionnaire",
    "Slide",
    "Statement",
    "builtin_protocol_names",
    "load_builtin_protocol",
    "load_protocol",
    "parse_protocol",
]

Method = Literal["force", "depth"]
#: How the methods are named in labels, tables and figures.
METHOD_LABELS: dict[str, str] = {"force": "constant force", "depth": "depth control"}
_MODES: dict[str, Mode] = {"force": Mode.FORCE, "depth": Mode.DEPTH}
_HEX = re.compile(r"^#[0-9a-fA-F]{6}$")
_ID = re.compile(r"^[a-z0-9][a-z0-9_-]{0,39}$")


@dataclass(frozen=True, slots=True)
class Slide:
    """A page of text the participant reads; ``consent`` pages need "I agree".

    The text is shown as plain text (paragraphs split at blank lines), never as HTML.
    """

    kind: Literal["consent", "instructions"]
    title: str
    text: str


@dataclass(frozen=True, slots=True)
class PartSpec:
    """A part of the experiment and the trigger's scale on it, SI units.

    Attributes
    ----------
    name : str
        The key in the protocol (``"flat"``), used in labels.
    kind : {"flat", "variable-curvature", "constant-curvature"}
    length, width : float
        m.
    curvature : tuple of float
        ``()`` (flat), ``(kx, ky)`` (constant) or ``(kx_left, ky_left, kx_right, ky_right)``
        (variable), 1/m; empty for a variable part means the simulator's defaults.
    max_force : float
        Force at full trigger in constant-force mode and while stationary, N.
    max_depth : float
        Average depth per pass at full trigger in depth mode, m.
    goal_depth : float
        Depth at which the goal colour shows, m.
    oversanded_depth : float
        Depth beyond which the over-sanded colour shows, m.
    """

    name: str
    kind: Literal["flat", "variable-curvature", "constant-curvature"]
    length: float
    width: float
    curvature: tuple[float, ...]
    max_force: float
    max_depth: float
    goal_depth: float
    oversanded_depth: float

    def build(self) -> Part:
        """The simulator's part."""
        if self.kind == "flat":
            return FlatPart(self.length, self.width)
        if self.kind == "constant-curvature":
            kx, ky = self.curvature
            return ConstantCurvaturePart(self.length, self.width, kx, ky)
        return VariableCurvaturePart(self.length, self.width, *self.curvature)

    @property
    def targets(self) -> TriggerScale:
        """What a fully pulled trigger asks for on this part."""
        return TriggerScale(self.max_depth, self.max_force)


@dataclass(frozen=True, slots=True)
class Condition:
    """One test: a control method on a part, with the over-sanded colour shown or not.

    Examples
    --------
    >>> c = Condition("flat", "depth", show_oversanded=False)
    >>> c.label, c.comparison
    ('flat / depth control / over-sanding hidden', 'flat / over-sanding hidden')
    """

    part: str
    method: Method
    show_oversanded: bool = True

    @property
    def mode(self) -> Mode:
        """The controller's mode."""
        return _MODES[self.method]

    @property
    def comparison(self) -> str:
        """The pair of tests this one is compared within: same part and display."""
        return self.part + ("" if self.show_oversanded else " / over-sanding hidden")

    @property
    def label(self) -> str:
        """``part / method`` (and the display, when over-sanding is hidden)."""
        hidden = "" if self.show_oversanded else " / over-sanding hidden"
        return f"{self.part} / {METHOD_LABELS[self.method]}{hidden}"


@dataclass(frozen=True, slots=True)
class Statement:
    """A questionnaire statement about test A against test B."""

    id: str
    text: str


@dataclass(frozen=True, slots=True)
class Questionnaire:
    """Likert statements, the scale's labels (1 = first), and whether comments are asked."""

    statements: tuple[Statement, ...]
    scale: tuple[str, ...]
    comments: bool = True

    @property
    def points(self) -> int:
        """Number of points on the scale (7 in the thesis)."""
        return len(self.scale)


@dataclass(frozen=True, slots=True)
class Colours:
    """Colours of the layered test article as ``#rrggbb`` (thesis ch. 5-7)."""

    start: str = "#3465a4"
    goal: str = "#f0c419"
    oversanded: str = "#cc2222"
    outside: str = "#5c6b7a"


@dataclass(frozen=True, slots=True)
class Protocol:
    """An experiment protocol, parsed and checked; SI units.

    Attributes
    ----------
    name, description : str
    seed : int
        With the participant number, fixes each participant's order of trials.
    preset : str
        Name of the sander and Preston-coefficient preset.
    operator : OperatorProfile
        The motion limits under the operator's input.
    frame_rate : float
        Simulation and controller ticks per second, Hz.
    grid : float
        Spacing of the removal grid, m.
    trial_duration, practice_duration : float
        Simulated seconds a trial (the practice) lasts at most, s.
    time_scale : float
        Simulated seconds per wall-clock second (1: real time; tests may speed up).
    allow_early_finish : bool
        Whether a participant may end a trial before its time.
    reveal_method : bool
        Whether the page names the control method of a trial.
    input_timeout : float
        Inputs older than this (simulated s) are stale: the pad lifts and the sander stops.
    window_band : float or None
        Half-height of the visible window across the part, m; half a pad radius if None.
    colours : Colours
    slides : tuple of Slide
    parts : mapping of str to PartSpec
    practice : Condition or None
    conditions : tuple of Condition
    questionnaire : Questionnaire
    source : str
        Where it was read from.
    """

    name: str
    description: str
    seed: int
    preset: str
    operator: OperatorProfile
    frame_rate: float
    grid: float
    trial_duration: float
    practice_duration: float
    time_scale: float
    allow_early_finish: bool
    reveal_method: bool
    input_timeout: float
    window_band: float | None
    colours: Colours
    slides: tuple[Slide, ...]
    parts: Mapping[str, PartSpec]
    practice: Condition | None
    conditions: tuple[Condition, ...]
    questionnaire: Questionnaire
    source: str = field(default="", compare=False)

    @property
    def sander(self) -> Sander:
        """The preset's sander."""
        return load_preset(self.preset).sander

    @property
    def preston(self) -> Preston:
        """The preset's Preston coefficient."""
        return load_preset(self.preset).preston

    def order_for(self, participant_number: int) -> tuple[int, ...]:
        """The random order of the condition indices for a participant (1, 2, ...).

        The same protocol seed and number always give the same order, so an order can be
        re-derived; the order actually used is stored with the participant as well.
        """
        rng = random.Random(f"{self.seed}:{int(participant_number)}")
        order = list(range(len(self.conditions)))
        rng.shuffle(order)
        return tuple(order)

    def comparisons(self) -> dict[str, tuple[int, int]]:
        """Each comparison's two condition indices, (constant force, depth control)."""
        pairs: dict[str, dict[str, int]] = {}
        for i, c in enumerate(self.conditions):
            pairs.setdefault(c.comparison, {})[c.method] = i
        return {k: (v["force"], v["depth"]) for k, v in pairs.items()}

    def to_dict(self) -> dict[str, Any]:
        """Every field as JSON-able values (SI), for the record kept with the data."""
        d = dataclasses.asdict(self)
        d.pop("source")
        d["operator"]["end_deceleration"] = _json_float(self.operator.end_deceleration)
        d["parts"] = {k: dataclasses.asdict(v) for k, v in self.parts.items()}
        return d

    @property
    def fingerprint(self) -> str:
        """SHA-256 of :meth:`to_dict` as canonical JSON: equal protocols, equal prints."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def _json_float(x: float) -> float | str:
    return x if math.isfinite(x) else "inf"


class _Reader:
    """Typed access to a TOML table, naming fields by dotted path in errors."""

    def __init__(self, table: Mapping[str, Any], path: str, source: str | None) -> None:
        self.table = table
        self.path = path
        self.source = source
        self.used: set[str] = set()

    def _name(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def error(self, key: str, value: object, allowed: str) -> FieldError:
        return FieldError(self._name(key), value, allowed, source=self.source)

    def raw(self, key: str, default: Any = ...) -> Any:
        self.used.add(key)
        if key not in self.table:
            if default is ...:
                raise self.error(key, None, "given (the field is missing)")
            return default
        return self.table[key]

    def text(self, key: str, default: Any = ...) -> str:
        v = self.raw(key, default)
        if not isinstance(v, str):
            raise self.error(key, v, "a string")
        return v

    def flag(self, key: str, default: bool) -> bool:
        v = self.raw(key, default)
        if not isinstance(v, bool):
            raise self.error(key, v, "true or false")
        return v

    def quantity(self, key: str, unit: str, default: Any = ..., *, low: float = 0.0) -> float:
        v = self.raw(key, default)
        if isinstance(v, bool) or not isinstance(v, str | int | float):
            raise self.error(key, v, f"a quantity in {unit}, e.g. '{_EXAMPLES[unit]}'")
        try:
            x = parse_quantity(v, unit, name=self._name(key))
        except InvalidParameterError as err:
            raise self.error(key, v, err.allowed) from None
        if not (math.isfinite(x) and x > low):
            raise self.error(key, v, f"finite and > {low:g} {unit}")
        return x

    def number(self, key: str, default: float) -> float:
        v = self.raw(key, default)
        ok = isinstance(v, int | float) and not isinstance(v, bool)
        if not (ok and math.isfinite(v) and v > 0.0):
            raise self.error(key, v, "a finite number > 0")
        return float(v)

    def sub(self, key: str, default: Any = ...) -> _Reader:
        v = self.raw(key, default)
        if not isinstance(v, Mapping):
            raise self.error(key, v, "a table")
        return _Reader(v, self._name(key), self.source)

    def tables(self, key: str) -> list[_Reader]:
        v = self.raw(key, [])
        if not isinstance(v, list) or not all(isinstance(e, Mapping) for e in v):
            raise self.error(key, v, "an array of tables ([[...]])")
        return [_Reader(e, f"{self._name(key)}[{i}]", self.source) for i, e in enumerate(v)]

    def done(self) -> None:
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            raise self.error(unknown[0], self.table[unknown[0]], "a known field (a typo?)")


_EXAMPLES = {
    "m": "250mm",
    "N": "18.5N",
    "s": "90s",
    "Hz": "60Hz",
    "1/m": "2/m",
    "m/s": "0.18m/s",
    "m/s^2": "0.12m/s^2",
}


def _part(name: str, r: _Reader) -> PartSpec:
    kind = r.text("kind")
    keys: tuple[str, ...]
    if kind == "flat":
        keys = ()
    elif kind == "constant-curvature":
        keys = ("kx", "ky")
    elif kind == "variable-curvature":
        keys = ("kx_left", "ky_left", "kx_right", "ky_right")
    else:
        raise r.error("kind", kind, "'flat', 'constant-curvature' or 'variable-curvature'")
    curvature: list[float] = []
    for k in keys:
        if kind == "variable-curvature" and k not in r.table:
            continue
        curvature.append(r.quantity(k, "1/m", low=-math.inf))
    if kind == "variable-curvature" and 0 < len(curvature) < 4:
        raise r.error(keys[len(curvature)], None, "given with the other three curvatures")
    spec = PartSpec(
        name=name,
        kind=kind,  # type: ignore[arg-type]
        length=r.quantity("length", "m"),
        width=r.quantity("width", "m"),
        curvature=tuple(curvature),
        max_force=r.quantity("max_force", "N"),
        max_depth=r.quantity("max_depth", "m"),
        goal_depth=r.quantity("goal_depth", "m"),
        oversanded_depth=r.quantity("oversanded_depth", "m"),
    )
    if spec.oversanded_depth <= spec.goal_depth:
        raise r.error("oversanded_depth", spec.oversanded_depth, "> goal_depth")
    r.done()
    try:
        spec.build()
    except InvalidParameterError as err:
        raise r.error(err.name, err.value, err.allowed) from None
    return spec


def _condition(r: _Reader, parts: Mapping[str, PartSpec]) -> Condition:
    part = r.text("part")
    if part not in parts:
        raise r.error("part", part, f"one of the parts: {', '.join(parts)}")
    method = r.text("method")
    if method not in _MODES:
        raise r.error("method", method, "'force' or 'depth'")
    c = Condition(part, method, r.flag("show_oversanded", True))  # type: ignore[arg-type]
    r.done()
    return c


def _operator(r: _Reader) -> OperatorProfile:
    v = r.raw("operator", "ch7")
    if isinstance(v, str):
        if v not in PROFILES:
            raise r.error("operator", v, f"one of {', '.join(PROFILES)} or a table")
        return PROFILES[v]
    o = r.sub("operator")
    end = o.raw("end_deceleration", "inf")
    profile = OperatorProfile(
        max_speed=o.quantity("max_speed", "m/s"),
        max_acceleration=o.quantity("max_acceleration", "m/s^2"),
        end_deceleration=math.inf if end == "inf" else o.quantity("end_deceleration", "m/s^2"),
        binary=o.flag("binary", False),
        name="custom",
    )
    o.done()
    return profile


def parse_protocol(data: Mapping[str, Any], source: str | None = None) -> Protocol:
    """Build a :class:`Protocol` from a parsed TOML table (``source`` names it in errors)."""
    r = _Reader(data, "", source)
    preset = r.text("preset", "thesis-curved")
    if preset not in preset_names():
        raise r.error("preset", preset, f"one of {', '.join(preset_names())}")
    seed = r.raw("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise r.error("seed", seed, "a whole number")

    c = r.sub("colours", {})
    keys = ("start", "goal", "oversanded", "outside")
    colours = Colours(**{k: c.text(k, getattr(Colours(), k)) for k in keys})
    c.done()
    for k in keys:
        if not _HEX.match(getattr(colours, k)):
            raise c.error(k, getattr(colours, k), "a colour '#rrggbb'")

    slides = []
    for s in r.tables("slides"):
        kind = s.text("kind")
        if kind not in ("consent", "instructions"):
            raise s.error("kind", kind, "'consent' or 'instructions'")
        slides.append(Slide(kind, s.text("title"), s.text("text").strip()))  # type: ignore[arg-type]
        s.done()
    if slides and slides[0].kind != "consent":
        raise r.error("slides[0].kind", slides[0].kind, "'consent': consent comes first")

    p = r.sub("parts")
    parts = {name: _part(name, p.sub(name)) for name in p.table}
    p.used.update(p.table)
    if not parts:
        raise r.error("parts", {}, "at least one part")

    practice = None
    if "practice" in data:
        practice = _condition(r.sub("practice"), parts)
    conditions = tuple(_condition(t, parts) for t in r.tables("conditions"))
    if not conditions:
        raise r.error("conditions", [], "at least one condition ([[conditions]])")

    q = r.sub("questionnaire")
    scale = q.raw("scale")
    if not (isinstance(scale, list) and len(scale) >= 3 and all(isinstance(s, str) for s in scale)):
        raise q.error("scale", scale, "a list of at least 3 labels, disagree first")
    statements = []
    for s in q.tables("statements"):
        sid = s.text("id")
        if not _ID.match(sid):
            raise s.error("id", sid, "lower-case letters, digits, '-' or '_', at most 40")
        statements.append(Statement(sid, s.text("text")))
        s.done()
    if not statements or len({s.id for s in statements}) != len(statements):
        raise q.error("statements", [s.id for s in statements], "one or more, ids unique")
    questionnaire = Questionnaire(tuple(statements), tuple(scale), q.flag("comments", True))
    q.done()

    band = r.raw("window_band", None)
    protocol = Protocol(
        name=r.text("name"),
        description=r.text("description", ""),
        seed=seed,
        preset=preset,
        operator=_operator(r),
        frame_rate=r.quantity("frame_rate", "Hz", "60Hz"),
        grid=r.quantity("grid", "m", "0.5mm"),
        trial_duration=r.quantity("trial_duration", "s"),
        practice_duration=r.quantity("practice_duration", "s", "60s"),
        time_scale=r.number("time_scale", 1.0),
        allow_early_finish=r.flag("allow_early_finish", True),
        reveal_method=r.flag("reveal_method", False),
        input_timeout=r.quantity("input_timeout", "s", "0.25s"),
        window_band=None if band is None else r.quantity("window_band", "m"),
        colours=colours,
        slides=tuple(slides),
        parts=parts,
        practice=practice,
        conditions=conditions,
        questionnaire=questionnaire,
        source=source or "",
    )
    r.done()
    _check_comparisons(protocol, r)
    _check_geometry(protocol, r)
    return protocol


def _check_comparisons(protocol: Protocol, r: _Reader) -> None:
    seen: dict[str, list[str]] = {}
    for c in protocol.conditions:
        seen.setdefault(c.comparison, []).append(c.method)
    for name, methods in seen.items():
        if sorted(methods) != ["depth", "force"]:
            raise r.error(
                "conditions",
                f"{name}: {', '.join(methods)}",
                "pairs: each part (and display) once with 'force' and once with 'depth', "
                "so that test A and test B compare the methods",
            )


def _check_geometry(protocol: Protocol, r: _Reader) -> None:
    R = protocol.sander.pad_radius
    for name, spec in protocol.parts.items():
        if spec.width < 2.0 * R:
            raise r.error(f"parts.{name}.width", spec.width, f">= the pad's {2e3 * R:g} mm")
        if spec.length <= 4.0 * R:
            raise r.error(
                f"parts.{name}.length",
                spec.length,
                f"> two pad diameters ({4e3 * R:g} mm): the visible window excludes one "
                "at each end",
            )


def load_protocol(path: str | Path) -> Protocol:
    """Read a protocol file (TOML)."""
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as err:
        raise FieldError("protocol", str(p), f"a readable file ({err.strerror})") from None
    except tomllib.TOMLDecodeError as err:
        raise FieldError("protocol", str(p), f"valid TOML ({err})") from None
    return parse_protocol(data, str(p))


def builtin_protocol_names() -> list[str]:
    """Names of the protocols shipped with teleosand."""
    folder = resources.files(__package__).joinpath("protocols")
    return sorted(
        f.name.removesuffix(".toml") for f in folder.iterdir() if f.name.endswith(".toml")
    )


def load_builtin_protocol(name: str = "ch7-virtual") -> Protocol:
    """The shipped protocol called ``name``."""
    if name not in builtin_protocol_names():
        raise FieldError("protocol", name, f"one of {', '.join(builtin_protocol_names())}")
    text = resources.files(__package__).joinpath("protocols", f"{name}.toml").read_text("utf-8")
    return parse_protocol(tomllib.loads(text), f"{name}.toml")
