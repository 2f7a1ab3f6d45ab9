"""Experiment protocols: what a participant sees and does, read from TOML with units written out.

A protocol (thesis ch. 5-7) is a list of consent and instruction slides, a practice part,
the trials - each a control method on a part, in a random order per participant - and a
7-point Likert questionnaire comparing, for each part, the two tests on it ("test A" is the
one the participant did first). Dimensional values are strings with their unit (``"250mm"``,
``"18.5N"``, ``"10um"``, ``"90s"``, ``"60Hz"``; a bare number is refused), unitless ones
(``seed``, ``time_scale``) plain numbers, read at this edge by the one reader of
:mod:`teleosand.files.reader`; everything the protocol hands on is SI. Each ``[parts.NAME]``
table is a part table of :mod:`teleosand.files.part` (``kind = "flat"``, ``"constant"``,
``"variable"`` or ``"scan"``, as in a scenario, a scan's file relative to the protocol's)
plus the trigger's scale and the colours' depths (``max_force``, ``max_depth``,
``goal_depth``, ``oversanded_depth``) and, optionally, the ``title`` the participant reads
(``"Flat part"``; by default the kind's name, :data:`PART_TITLES`). A part may carry filler
above its nominal surface (``[[parts.NAME.filler]]`` patches, :mod:`teleosand.files.filler`)
and then needs a ``tolerance`` (``"3um"``: how far below the nominal surface the sanding may
go); its trials may use a third method, ``"surface"`` (the controller's to-surface mode:
the depth under the pad from what remains of the filler), beside ``"force"`` and
``"depth"``. What the trial page
shows is set by ``view`` (:data:`VIEWS`: ``"window"``, the removal shown only in the
framed centre section as in ch. 7, Fig. 7.2; ``"whole-part"``, over the whole part as in
ch. 5, Fig. 5.1), ``noise`` (a simulated sander's sound) and ``swarf`` (dust that obscures the
part near the pad), the two qualitative variations that sec. 8.2.3 proposes; both are off
by default. ``preset`` names a round orbital sander's preset: a built-in name or a preset
file (``"fitted.toml"``, as ``teleosand calibrate`` writes), relative to the protocol's file;
a file's coefficient and tool are part of the protocol's record. Unknown keys and bad
values raise :class:`FieldError` naming the field (``parts.flat.length``,
``conditions[2].method``) and the file.

Three protocols ship in ``teleosand/experiments/protocols/``: ``ch7-virtual`` (the default:
flat and variable-curvature parts, ch. 7's limits), ``ch5-virtual`` (one flat part,
over-sanding shown or hidden, the whole part shown, ch. 5's limits) and ``surface-virtual``
(filler on a flat and a curved part, sanded to the surface by each of the three methods).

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
from ..files.filler import filler_table, read_filler
from ..files.part import part_kind, part_table, read_part
from ..files.presets import Preset, is_preset_file, load_preset, read_preset, tool_table
from ..files.reader import Fields, read_toml
from ..parts import ExcessMap, Part
from ..parts.filler import Patch, filled_excess
from ..removal import Preston, Sander

__all__ = [
    "METHOD_LABELS",
    "PART_TITLES",
    "VIEWS",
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
    "fingerprint_of",
    "load_builtin_protocol",
    "load_protocol",
    "parse_protocol",
    "williams_square",
]

Method = Literal["force", "depth", "surface"]
#: How the methods are named in labels, tables and figures.
METHOD_LABELS: dict[str, str] = {
    "force": "constant force",
    "depth": "depth control",
    "surface": "to surface",
}
#: What a participant reads for a part of each kind, unless its table sets ``title``.
PART_TITLES: dict[str, str] = {
    "flat": "Flat part",
    "constant": "Curved part",
    "variable": "Part of varying curvature",
    "scan": "Scanned part",
}
#: The trial page's views: where the removal is shown (``window``: the framed centre section
#: only, thesis ch. 7; ``whole-part``: everywhere, ch. 5).
VIEWS = ("window", "whole-part")
View = Literal["window", "whole-part"]
_MODES: dict[str, Mode] = {"force": Mode.FORCE, "depth": Mode.DEPTH, "surface": Mode.SURFACE}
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
    part : Part
        The part, read from the table's part keys (:mod:`teleosand.files.part`: ``kind``
        ``flat``, ``constant``, ``variable`` or ``scan``, ``length``, ``width``, the curvatures).
    max_force : float
        Force at full trigger in constant-force mode and while stationary, N.
    max_depth : float
        Average depth per pass at full trigger in depth mode, m.
    goal_depth : float
        Depth at which the goal colour shows, m.
    oversanded_depth : float
        Depth beyond which the over-sanded colour shows, m.
    max_overhang : float
        Share of the pad's diameter, 0 to 1, that may hang over the part's ends (the table's
        ``max_overhang``, a plain number; 0 by default: the pad stays on the part). The
        thesis's ch. 5 lets 30 % of the sander hang over the ends.
    title : str
        What the participant reads for the part (the table's ``title``); empty: the kind's
        name in :data:`PART_TITLES` (:attr:`display_name`).
    filler : tuple of Dome, Strip or Cluster
        Filler above the nominal surface (the table's ``[[filler]]`` patches); empty: none.
    tolerance : float
        How far below the nominal surface the sanding may go, m (the table's ``tolerance``;
        given with filler, 0 without).
    """

    name: str
    part: Part
    max_force: float
    max_depth: float
    goal_depth: float
    oversanded_depth: float
    max_overhang: float = 0.0
    title: str = ""
    filler: tuple[Patch, ...] = ()
    tolerance: float = 0.0

    @property
    def has_filler(self) -> bool:
        """Whether the part carries filler."""
        return bool(self.filler)

    def excess(self, grid: float) -> ExcessMap | None:
        """The filler's excess map on a station's grid of spacing ``grid`` (m), None if the
        part has no filler.

        The grid is the station's own (:func:`~teleosand.sim.grid_axis` along x and y), so
        the map lines up with the depth map cell for cell.

        Examples
        --------
        >>> spec = load_builtin_protocol("surface-virtual").parts["flat"]
        >>> e = spec.excess(1e-3)
        >>> e.shape, round(float(e.thickness.max()) * 1e6)  # um
        ((61, 251), 30)
        """
        if not self.filler:
            return None
        return filled_excess(
            self.length, self.width, self.filler, grid, source=f"filler of part {self.name!r}"
        )

    @property
    def display_name(self) -> str:
        """The part's name for the participant: its ``title``, else its kind's name."""
        return self.title or PART_TITLES.get(self.kind, self.kind)

    @property
    def kind(self) -> str:
        """The part's kind: ``flat``, ``constant`` or ``variable``."""
        return part_kind(self.part)

    @property
    def length(self) -> float:
        """The part's length, m."""
        return self.part.length

    @property
    def width(self) -> float:
        """The part's width, m."""
        return self.part.width

    def build(self) -> Part:
        """The simulator's part."""
        return self.part

    @property
    def targets(self) -> TriggerScale:
        """What a fully pulled trigger asks for on this part."""
        return TriggerScale(self.max_depth, self.max_force)

    def to_dict(self) -> dict[str, Any]:
        """The part table as written, with SI values (JSON-able), and the trigger's scale."""
        return {
            "name": self.name,
            **part_table(self.part),
            "max_force": self.max_force,
            "max_depth": self.max_depth,
            "goal_depth": self.goal_depth,
            "oversanded_depth": self.oversanded_depth,
            # only where set, so that the records of parts without it keep their fingerprint
            **({"max_overhang": self.max_overhang} if self.max_overhang else {}),
            **({"title": self.title} if self.title else {}),
            **({"filler": [filler_table(p) for p in self.filler]} if self.filler else {}),
            **({"tolerance": self.tolerance} if self.filler else {}),
        }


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
        The sander and Preston-coefficient preset: a built-in name, or the resolved path of
        a preset file (written relative to the protocol's file).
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
    view : {"window", "whole-part"}
        Where the page shows the removal: in the window only (ch. 7) or over the whole part
        (ch. 5). The centre section's RMS variation is taken over the window either way.
    noise : bool
        Whether the page plays a simulated orbital sander's sound that follows its speed
        and contact (thesis sec. 8.2.3).
    swarf : bool
        Whether dust gathers near the pad as material is removed, obscuring the part until
        it settles and clears (sec. 8.2.3).
    colours : Colours
    slides : tuple of Slide
    parts : mapping of str to PartSpec
    practice : Condition or None
    conditions : tuple of Condition
    questionnaire : Questionnaire
    source : str
        Where it was read from.
    loaded_preset : Preset or None
        The preset as read with the protocol (a file read later may have changed); the
        built-in preset ``preset`` names if None.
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
    view: View = "window"
    noise: bool = False
    swarf: bool = False
    source: str = field(default="", compare=False)
    loaded_preset: Preset | None = field(default=None, compare=False, repr=False)

    def __post_init__(self) -> None:
        loaded = self.loaded_preset
        name = Path(self.preset).stem if is_preset_file(self.preset) else self.preset
        if loaded is not None and loaded.name != name:  # a replaced preset, the old one kept
            raise InvalidParameterError(
                "loaded_preset", loaded.name, f"the preset {self.preset!r} names, or None"
            )

    @property
    def sander(self) -> Sander:
        """The preset's sander."""
        return self._preset().sander

    @property
    def preston(self) -> Preston:
        """The preset's Preston coefficient."""
        return self._preset().preston

    def _preset(self) -> Preset:
        return self.loaded_preset if self.loaded_preset is not None else load_preset(self.preset)

    def order_for(self, participant_number: int) -> tuple[int, ...]:
        """The order of the condition indices for a participant (1, 2, ...): balanced.

        Participants come in blocks of :func:`williams_square`'s rows (4 for 4 conditions,
        2n for an odd n): in each block every condition is at every position equally often
        and follows every other condition equally often (first-order carry-over), so the
        design is balanced after every complete block. Each block maps the square's symbols
        to the conditions by its own permutation, drawn from the protocol's seed and the
        block's number, so that blocks differ. The same seed and number always give the same
        order; the order actually used is stored with the participant as well.

        Examples
        --------
        >>> p = load_builtin_protocol()
        >>> block = [p.order_for(n) for n in range(1, 5)]
        >>> [sorted(o[k] for o in block) for k in range(4)]  # each position: every condition
        [[0, 1, 2, 3], [0, 1, 2, 3], [0, 1, 2, 3], [0, 1, 2, 3]]
        """
        n = len(self.conditions)
        square = williams_square(n)
        block, row = divmod(int(participant_number) - 1, len(square))
        symbols = list(range(n))
        random.Random(f"{self.seed}:block:{block}").shuffle(symbols)
        return tuple(symbols[k] for k in square[row])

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
        d.pop("loaded_preset")
        # only where set, so that the records of protocols without them keep their fingerprint
        for key, default in (("view", "window"), ("noise", False), ("swarf", False)):
            if d[key] == default:
                d.pop(key)
        d["operator"]["end_deceleration"] = _json_float(self.operator.end_deceleration)
        d["parts"] = {k: v.to_dict() for k, v in self.parts.items()}
        if is_preset_file(self.preset):  # the file's values, as a scan part records its hash
            p = self._preset()
            d["preset_values"] = {"preston": p.preston.coefficient, "tool": tool_table(p.tool)}
        return d

    @property
    def fingerprint(self) -> str:
        """SHA-256 of :meth:`to_dict` as canonical JSON: equal protocols, equal prints."""
        return fingerprint_of(self.to_dict())


def williams_square(n: int) -> list[tuple[int, ...]]:
    """A Williams design for ``n`` conditions: ``n`` orders (``2n`` for odd ``n``) in which
    each condition takes each position equally often and immediately follows each other
    condition equally often (Williams 1949, a balanced Latin square).

    Examples
    --------
    >>> williams_square(4)
    [(0, 1, 3, 2), (1, 2, 0, 3), (2, 3, 1, 0), (3, 0, 2, 1)]
    >>> len(williams_square(3))
    6
    """
    if n < 1:
        raise InvalidParameterError("conditions", n, "at least one")
    first = [0]
    lo, hi = 1, n - 1
    while len(first) < n:  # 0, 1, n-1, 2, n-2, ...
        first.append(lo)
        lo += 1
        if len(first) < n:
            first.append(hi)
            hi -= 1
    rows = [tuple((c + r) % n for c in first) for r in range(n)]
    if n % 2:
        rows += [tuple(reversed(r)) for r in rows]
    return rows


def fingerprint_of(record: Mapping[str, Any]) -> str:
    """SHA-256 of a protocol record (:meth:`Protocol.to_dict`) as canonical JSON."""
    text = json.dumps(record, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _json_float(x: float) -> float | str:
    return x if math.isfinite(x) else "inf"


def _positive(r: Fields, key: str, unit: str, default: str | None = None) -> float:
    return r.quantity(key, unit, default, low=0.0, strict=True)


def _part(name: str, r: Fields, pad_radius: float, base: Path | None) -> PartSpec:
    part = read_part(r, base)
    spec = PartSpec(
        name=name,
        part=part,
        max_force=_positive(r, "max_force", "N"),
        max_depth=_positive(r, "max_depth", "m"),
        goal_depth=_positive(r, "goal_depth", "m"),
        oversanded_depth=_positive(r, "oversanded_depth", "m"),
        max_overhang=r.number("max_overhang", 0.0, low=0.0),
        title=r.text("title", "").strip(),
        filler=read_filler(r),
        tolerance=r.quantity("tolerance", "m", low=0.0) if r.has("tolerance") else 0.0,
    )
    r.finish()
    if spec.filler and not r.has("tolerance"):
        raise r.error(
            "tolerance",
            None,
            "given with filler (the field is missing): how far below the "
            "surface the sanding may go, '3um'",
        )
    if r.has("tolerance") and not spec.filler:
        raise r.error(
            "tolerance", r.raw("tolerance"), "given only with filler ([[parts.NAME.filler]])"
        )
    if r.has("title") and not 0 < len(spec.title) <= 60:
        raise r.error("title", r.raw("title"), "a name of 1 to 60 characters")
    if spec.max_overhang >= 1.0:
        raise r.error(
            "max_overhang", spec.max_overhang, ">= 0 and < 1 (a share of the pad's diameter)"
        )
    if spec.oversanded_depth <= spec.goal_depth:
        raise r.error("oversanded_depth", r.raw("oversanded_depth"), "> goal_depth")
    if part.width < 2.0 * pad_radius:
        raise r.error("width", r.raw("width"), f">= the pad's {2e3 * pad_radius:g} mm")
    if part.length <= 4.0 * pad_radius:
        raise r.error(
            "length",
            r.raw("length"),
            f"> two pad diameters ({4e3 * pad_radius:g} mm): the visible window excludes one "
            "at each end",
        )
    return spec


def _condition(r: Fields, parts: Mapping[str, PartSpec]) -> Condition:
    part = r.text("part")
    if part not in parts:
        raise r.error("part", part, f"one of the parts: {', '.join(parts)}")
    method = r.text("method", choices=tuple(_MODES))
    if method == "surface" and not parts[part].filler:
        raise r.error(
            "method",
            method,
            f"'force' or 'depth' on part {part!r}: 'surface' sands filler to the surface, "
            "and the part has none ([[parts.NAME.filler]])",
        )
    c = Condition(part, method, r.flag("show_oversanded", True))  # type: ignore[arg-type]
    r.finish()
    return c


def _operator(r: Fields) -> OperatorProfile:
    v = r.raw("operator", "ch7")
    if isinstance(v, str):
        if v not in PROFILES:
            raise r.error("operator", v, f"one of {', '.join(PROFILES)} or a table")
        return PROFILES[v]
    o = r.sub("operator")
    end = o.raw("end_deceleration", "inf")
    profile = OperatorProfile(
        max_speed=_positive(o, "max_speed", "m/s"),
        max_acceleration=_positive(o, "max_acceleration", "m/s^2"),
        end_deceleration=math.inf if end == "inf" else _positive(o, "end_deceleration", "m/s^2"),
        binary=o.flag("binary", False),
        name="custom",
    )
    o.finish()
    return profile


def parse_protocol(
    data: Mapping[str, Any], source: str | None = None, base: Path | None = None
) -> Protocol:
    """Build a :class:`Protocol` from a parsed TOML table (``source`` names it in errors;
    ``base`` is the folder a ``kind = "scan"`` part's relative paths start from)."""
    r = Fields(data, source=source)
    named = read_preset(r, base=base, round_orbital=True)  # the virtual pad is round
    preset = r.text("preset", "thesis-curved")
    if is_preset_file(preset):
        preset = str(((base or Path()) / preset).resolve())
    seed = r.integer("seed", 0)

    c = r.sub("colours", {})
    keys = ("start", "goal", "oversanded", "outside")
    colours = Colours(**{k: c.text(k, getattr(Colours(), k)) for k in keys})
    c.finish()
    for k in keys:
        if not _HEX.match(getattr(colours, k)):
            raise c.error(k, getattr(colours, k), "a colour '#rrggbb'")

    slides = []
    slide_tables = r.tables("slides")
    for s in slide_tables:
        kind = s.text("kind", choices=("consent", "instructions"))
        slides.append(Slide(kind, s.text("title"), s.text("text").strip()))  # type: ignore[arg-type]
        s.finish()
    if slides and slides[0].kind != "consent":
        raise slide_tables[0].error("kind", slides[0].kind, "'consent': consent comes first")

    pad_radius = named.sander.pad_radius
    p = r.sub("parts")
    parts = {name: _part(name, p.sub(name), pad_radius, base) for name in p.all_keys()}
    if not parts:
        raise r.error("parts", {}, "at least one part")

    practice = _condition(r.sub("practice"), parts) if r.has("practice") else None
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
        s.finish()
    if not statements or len({s.id for s in statements}) != len(statements):
        raise q.error("statements", [s.id for s in statements], "one or more, ids unique")
    questionnaire = Questionnaire(tuple(statements), tuple(scale), q.flag("comments", True))
    q.finish()

    protocol = Protocol(
        name=r.text("name"),
        description=r.text("description", ""),
        seed=seed,
        preset=preset,
        operator=_operator(r),
        frame_rate=_positive(r, "frame_rate", "Hz", "60Hz"),
        grid=_positive(r, "grid", "m", "0.5mm"),
        trial_duration=_positive(r, "trial_duration", "s"),
        practice_duration=_positive(r, "practice_duration", "s", "60s"),
        time_scale=r.number("time_scale", 1.0, low=0.0, strict=True),
        allow_early_finish=r.flag("allow_early_finish", True),
        reveal_method=r.flag("reveal_method", False),
        input_timeout=_positive(r, "input_timeout", "s", "0.25s"),
        window_band=_positive(r, "window_band", "m") if r.has("window_band") else None,
        view=r.text("view", "window", choices=VIEWS),  # type: ignore[arg-type]
        noise=r.flag("noise", False),
        swarf=r.flag("swarf", False),
        loaded_preset=named,
        colours=colours,
        slides=tuple(slides),
        parts=parts,
        practice=practice,
        conditions=conditions,
        questionnaire=questionnaire,
        source=source or "",
    )
    r.finish()
    _check_comparisons(protocol, r)
    return protocol


def _check_comparisons(protocol: Protocol, r: Fields) -> None:
    seen: dict[str, list[str]] = {}
    for c in protocol.conditions:
        seen.setdefault(c.comparison, []).append(c.method)
    for name, methods in seen.items():
        if sorted(m for m in methods if m != "surface") != ["depth", "force"]:
            raise r.error(
                "conditions",
                f"{name}: {', '.join(methods)}",
                "pairs: each part (and display) once with 'force' and once with 'depth', "
                "so that test A and test B compare the methods",
            )
        if methods.count("surface") > 1:
            raise r.error(
                "conditions", f"{name}: {', '.join(methods)}", "'surface' at most once a part"
            )


def load_protocol(path: str | Path) -> Protocol:
    """Read a protocol file (TOML)."""
    return parse_protocol(read_toml(path, "protocol"), str(path), Path(path).parent)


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
