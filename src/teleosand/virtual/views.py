"""What the page is sent: the session's steps, trials and frames as JSON-able values.

The session (:mod:`teleosand.experiments.session`) knows the domain - the step, its trial and
part, the station with its depth map; this module shapes it for the page, and nothing else
does: :func:`step_view` is the step to show (``view`` messages), :class:`TrialDisplay` the
drawing of a running trial - the ``trial`` message once, then a ``frame`` message per tick
with the depth map of the region the page shows at its spacing (:data:`DISPLAY_SPACING`),
encoded by :func:`encode_depth`: the visible window of ch. 7 (the protocol's ``view =
"window"``) or the whole part (``"whole-part"``, ch. 5). Parts and tests are named for the
participant (:func:`test_title`, :attr:`PartSpec.display_name`), never by their keys.

A part filled with fairing compound (its station has an excess map, thesis ch. 1's "sweep and
sand") is drawn by what remains of the filler instead of by the depth: the ``trial`` message's
``surface`` says so, with the tolerance and the page's filler colours (:data:`FILLER_COLOURS`),
and every frame that would carry the depth carries the remaining excess over the same region
at the same spacing instead (``remaining_excess``, encoded by :func:`encode_remaining`; the
depth too only with the protocol's ``swarf``, which it drives). The page draws filler still
there in its own colour, darker where it is thicker, the surface reached within the tolerance
in the goal colour and the part sanded below the tolerance in the over-sanded colour, shown
whatever the condition says: on a filled part it is the fault to avoid. A part without filler
has ``surface`` None and frames as before.

Examples
--------
>>> import dataclasses, tempfile, pathlib
>>> from teleosand.experiments.protocol import load_builtin_protocol
>>> from teleosand.experiments.session import ParticipantSession
>>> from teleosand.experiments.storage import Storage
>>> protocol = dataclasses.replace(load_builtin_protocol(), practice=None)
>>> s = ParticipantSession.start(Storage(pathlib.Path(tempfile.mkdtemp()) / "x.sqlite"), protocol)
>>> step_view(s)["step"], step_view(s)["kind"]
('slide', 'consent')
>>> s.consent(True); s.advance(); s.advance()  # consent, the instructions, the first trial
>>> display = TrialDisplay(s)
>>> display.stride, display.setup()["window"]["spacing"]  # every other point of 0.5 mm
(2, 0.001)
>>> s.set_input(0.5, None, 1.0); _ = s.tick()
>>> sorted(display.frame(0))[:4]
['contact', 'depth', 'force', 'k']
"""

from __future__ import annotations

import base64
import dataclasses
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import SessionError
from ..experiments.protocol import METHOD_LABELS, Condition, Protocol
from ..experiments.session import (
    ParticipantSession,
    QuestionnaireStep,
    SlideStep,
    TrialStep,
)
from ..teleop.station import SandingStation, surface_heights

__all__ = [
    "DEPTH_COUNTS",
    "DEPTH_EVERY",
    "DISPLAY_SPACING",
    "FILLER_COLOURS",
    "REMAINING_UNKNOWN",
    "TrialDisplay",
    "display_stride",
    "encode_depth",
    "encode_remaining",
    "input_rate",
    "notice_view",
    "remaining_range",
    "step_view",
    "test_title",
]

#: Spacing of the depth map the page draws, m (the removal grid is finer).
DISPLAY_SPACING = 1e-3
#: Frames between depth-map updates (30 per second at 60 Hz).
DEPTH_EVERY = 2
#: uint16 depth counts over twice the over-sanded depth.
DEPTH_COUNTS = 65535
#: The count of a remaining-excess map where the excess is not known (a hole in the scan).
REMAINING_UNKNOWN = 65535
#: The page's colours of what is not a layer of the test article on a filled part, ``#rrggbb``:
#: filler, from thin to thick (a lilac that no layer, the sander or the background has), and
#: where the map does not know the excess.
FILLER_COLOURS = {"filler_thin": "#d9bdf0", "filler_thick": "#5e2f94", "unknown": "#b3b9c0"}


def input_rate(protocol: Protocol) -> float:
    """How often the page sends its input while a trial runs, per wall-clock second (Hz).

    The page sends on a timer at this rate, not once per animation frame, so that a slow or
    stalled renderer does not change what the sander does. The server stamps each input
    with its own simulated clock when it arrives (the page's ``seq`` and timing are not
    trusted) and the controller's watchdog lifts the pad once the newest is older than the
    protocol's ``input_timeout`` (simulated s): at this rate that is ``input_timeout *
    frame_rate / time_scale`` inputs missed in a row (15 for the built-in protocols).

    Examples
    --------
    >>> from teleosand.experiments.protocol import load_builtin_protocol
    >>> input_rate(load_builtin_protocol())
    60.0
    """
    return float(protocol.frame_rate)


def display_stride(grid: float) -> int:
    """Every how many grid points (spacing ``grid``, m) the page's depth map takes one.

    Examples
    --------
    >>> display_stride(0.5e-3), display_stride(0.25e-3), display_stride(2e-3)
    (2, 4, 1)
    """
    return max(1, round(DISPLAY_SPACING / grid))


def encode_depth(depth: NDArray[np.float64], scale: float) -> str:
    """A depth map (m) as base64 of little-endian uint16 counts of ``scale`` m, row by row.

    Counts saturate at 65535; the page multiplies by ``scale`` again.

    Examples
    --------
    >>> encode_depth(np.array([[0.0, 1e-6], [2e-6, 1.0]]), 1e-6)
    'AAABAAIA//8='
    """
    counts = np.clip(np.rint(np.asarray(depth) / scale), 0, DEPTH_COUNTS)
    return base64.b64encode(counts.astype("<u2").tobytes()).decode("ascii")


def remaining_range(thickest: float, tolerance: float) -> tuple[float, float]:
    """The lowest remaining excess a count resolves and the metres per count, m.

    The counts of :func:`encode_remaining` cover from below the surface, twice the
    tolerance or a quarter of the thickest filler if that is more (deeper shows as the
    lowest count: over-sanded all the same), up to the thickest filler; 65534 counts, the
    last one (:data:`REMAINING_UNKNOWN`) marking the unknown.

    Parameters
    ----------
    thickest : float
        The largest known excess of the map, m (0 or less: a bare part).
    tolerance : float
        How far below the nominal surface still counts as at the surface, m (>= 0).

    Examples
    --------
    >>> low, scale = remaining_range(300e-6, 5e-6)
    >>> round(low * 1e6, 3), round((low + (REMAINING_UNKNOWN - 1) * scale) * 1e6, 3)  # um
    (-75.0, 300.0)
    """
    top = max(float(thickest), float(tolerance), 1e-6)
    low = -max(2.0 * float(tolerance), 0.25 * top)
    return low, (top - low) / (REMAINING_UNKNOWN - 1)


def encode_remaining(remaining: NDArray[np.float64], low: float, scale: float) -> str:
    """The remaining excess (m; NaN where unknown) as base64 of little-endian uint16 counts of
    ``scale`` m above ``low`` m, row by row, as :func:`encode_depth` encodes the depth.

    Counts saturate at 0 and 65534; 65535 (:data:`REMAINING_UNKNOWN`) is a point whose excess
    is not known. The page reads ``low + count * scale``.

    Examples
    --------
    >>> encode_remaining(np.array([[-1.0, 0.0], [np.nan, 1.0]]), -2e-6, 1e-6)
    'AAACAP///v8='
    """
    r = np.asarray(remaining, dtype=np.float64)
    known = ~np.isnan(r)
    counts = np.full(r.shape, REMAINING_UNKNOWN, dtype="<u2")
    counts[known] = np.clip(np.rint((r[known] - low) / scale), 0, REMAINING_UNKNOWN - 1)
    return base64.b64encode(counts.tobytes()).decode("ascii")


def test_title(kind: str, number: int, count: int) -> str:
    """What the page calls a trial: ``"Practice"`` or ``"Test 3 of 4"``.

    Examples
    --------
    >>> test_title("practice", 1, 4), test_title("trial", 3, 4)
    ('Practice', 'Test 3 of 4')
    """
    return "Practice" if kind == "practice" else f"Test {number} of {count}"


def _shows_oversanded(protocol: Protocol, condition: Condition) -> bool:
    """Whether the page shows over-sanding in a trial of ``condition``: as the condition
    says, and always on a part with filler, where sanding below the surface is the fault."""
    return condition.show_oversanded or protocol.parts[condition.part].has_filler


def _comparison_title(protocol: Protocol, comparison: str) -> str:
    """A comparison's name for the participant: the part's, and the display if hidden."""
    c = next(c for c in protocol.conditions if c.comparison == comparison)
    name = protocol.parts[c.part].display_name
    return name if _shows_oversanded(protocol, c) else f"{name}, over-sanding not shown"


def step_view(session: ParticipantSession) -> dict[str, Any]:
    """What the page shows at the session's current step (a ``view`` message's body)."""
    step = session.step
    protocol = session.protocol
    if isinstance(step, SlideStep):
        paragraphs = [p.strip() for p in step.slide.text.split("\n\n") if p.strip()]
        return {
            "step": "slide",
            "kind": step.slide.kind,
            "title": step.slide.title,
            "paragraphs": paragraphs,
            "index": step.index,
            "count": len(protocol.slides),
        }
    if isinstance(step, TrialStep):
        return {
            "step": session.phase,
            "kind": step.kind,
            "number": step.position + 1,
            "count": session.trial_count,
            "title": test_title(step.kind, step.position + 1, session.trial_count),
            "part": step.condition.part,
            "part_title": protocol.parts[step.condition.part].display_name,
            "show_oversanded": _shows_oversanded(protocol, step.condition),
            "method": METHOD_LABELS[step.condition.method] if session.method_revealed else None,
            "duration": session.duration,
        }
    if isinstance(step, QuestionnaireStep):
        q = protocol.questionnaire
        return {
            "step": "questionnaire",
            "scale": list(q.scale),
            "statements": [{"id": s.id, "text": s.text} for s in q.statements],
            "comparisons": [
                {"id": c, "title": _comparison_title(protocol, c), "test_a": a + 1, "test_b": b + 1}
                for c, (a, b) in session.comparisons().items()
            ],
            "comments": q.comments,
        }
    return {"step": "done", "declined": session.declined}


#: What a participant reads when the session waits for the experimenter, by reason.
NOTICES = {
    "paused": (
        "Paused",
        "The experimenter has paused the session. Please wait; it continues from here.",
    ),
    "not-saved": (
        "Please wait for the experimenter",
        "Your last test could not be written to the database. Nothing is lost: the server "
        "keeps it, and the session continues once the experimenter has saved it.",
    ),
    "withdrawn": (
        "Session ended",
        "You have been withdrawn from the study, and everything recorded of you has been "
        "deleted. Thank you for your time.",
    ),
}


def notice_view(reason: str) -> dict[str, Any]:
    """A ``view`` of a notice (``step`` ``"notice"``): the session waits, or has ended.

    Examples
    --------
    >>> notice_view("paused")["title"]
    'Paused'
    """
    title, text = NOTICES[reason]
    return {"step": "notice", "reason": reason, "title": title, "paragraphs": [text]}


def _page_number(value: float, digits: int) -> float:
    """A number for the page, rounded; 0 for a value not known (NaN: no input yet)."""
    return round(value, digits) if math.isfinite(value) else 0.0


class TrialDisplay:
    """The page's drawing of the session's running trial: its setup, then every frame.

    Parameters
    ----------
    session : ParticipantSession
        With a trial running.

    Attributes
    ----------
    stride : int
        Every how many removal-grid points the page's depth map takes one.
    depth_scale : float
        Metres per depth count of the streamed map: the counts cover twice the over-sanded
        depth, so every colour the page draws is resolved.
    whole_part : bool
        Whether the page shows the removal over the whole part (the protocol's ``view``
        ``"whole-part"``) rather than in the station's visible window.
    tolerance : float or None
        On a filled part (the station has an excess map), how far below the nominal surface
        still shows as at the surface, m; None on a part without filler.
    remaining_low, remaining_scale : float or None
        The remaining excess of count 0 and the metres per count of the streamed map
        (:func:`remaining_range` of the thickest filler shown); None without filler.
    """

    def __init__(self, session: ParticipantSession) -> None:
        station = session.station
        if station is None:
            raise SessionError("request", "trial display", "made while a trial runs")
        self.session = session
        self.station: SandingStation = station
        self.stride = display_stride(station.grid)
        self.depth_scale = 2.0 * session.part_spec.oversanded_depth / DEPTH_COUNTS
        self.whole_part = session.protocol.view == "whole-part"
        w = station.window
        self._rows, self._cols = (slice(None), slice(None)) if self.whole_part else (w.rows, w.cols)
        self.tolerance: float | None = None
        self.remaining_low: float | None = None
        self.remaining_scale: float | None = None
        self._thickest, self._holes = 0.0, False
        if station.excess is not None:
            self.tolerance = _tolerance(station)
            shown = self._region(station.excess.thickness)
            known = shown[~np.isnan(shown)]
            self._thickest = float(known.max()) if known.size else 0.0
            self._holes = bool(known.size < shown.size)
            low, scale = remaining_range(self._thickest, self.tolerance)
            self.remaining_low, self.remaining_scale = low, scale

    def setup(self) -> dict[str, Any]:
        """What the page needs to draw the trial (the ``trial`` message's body), SI units."""
        s, st = self.session, self.station
        step = s.step
        assert isinstance(step, TrialStep)
        spec = s.part_spec
        w = st.window
        hx = np.linspace(-0.5 * spec.length, 0.5 * spec.length, 126)
        hy = np.linspace(-0.5 * spec.width, 0.5 * spec.width, 13)
        shown = self._shown()
        x, y = st.x[self._cols], st.y[self._rows]
        p = s.protocol
        return {
            "title": test_title(step.kind, step.position + 1, s.trial_count),
            "kind": step.kind,
            "view": p.view,
            "noise": p.noise,
            "swarf": p.swarf,
            "part": {
                "name": spec.name,
                "title": spec.display_name,
                "kind": spec.kind,
                "length": spec.length,
                "width": spec.width,
                "heights": {
                    "nx": int(hx.size),
                    "ny": int(hy.size),
                    "z": [round(float(v), 7) for v in surface_heights(st.part, hx, hy).ravel()],
                },
            },
            "pad_radius": st.sander.pad_radius,
            "orbital_speed": st.sander.orbital_speed,
            "max_force": spec.max_force,
            "travel": list(st.travel),
            # The region whose depth the frames carry: the window, or the whole part.
            "window": {
                "x_min": float(x[0]) if self.whole_part else w.x_min,
                "x_max": float(x[-1]) if self.whole_part else w.x_max,
                "y_min": float(y[0]) if self.whole_part else w.y_min,
                "y_max": float(y[-1]) if self.whole_part else w.y_max,
                "x0": float(x[0]),
                "y0": float(y[0]),
                "spacing": self.stride * st.grid,
                "nx": int(shown.shape[1]),
                "ny": int(shown.shape[0]),
                "stride": self.stride,
            },
            "colours": dataclasses.asdict(s.protocol.colours),
            "goal_depth": spec.goal_depth,
            "oversanded_depth": spec.oversanded_depth,
            "show_oversanded": _shows_oversanded(p, step.condition),
            "duration": s.duration,
            "frame_rate": s.protocol.frame_rate,
            "time_scale": s.protocol.time_scale,
            "input_rate": input_rate(s.protocol),
            "allow_finish": s.protocol.allow_early_finish,
            "depth_scale": self.depth_scale,
            "surface": self._surface_setup(),
        }

    def _surface_setup(self) -> dict[str, Any] | None:
        """The ``trial`` message's ``surface``: how to read and colour the remaining excess."""
        if self.station.excess is None:
            return None
        return {
            "tolerance": self.tolerance,
            "remaining_low": self.remaining_low,
            "remaining_scale": self.remaining_scale,
            "unknown": REMAINING_UNKNOWN,
            "thickest": self._thickest,
            "holes": self._holes,
            "colours": dict(FILLER_COLOURS),
            # what remains now, so that the page draws the part before the first frame
            "remaining_excess": self.remaining_excess(),
        }

    def frame(self, k: int) -> dict[str, Any]:
        """The ``k``-th frame of the trial as the page draws it (the ``frame`` message's
        body): the newest frame, and every :data:`DEPTH_EVERY` frames (and the last) the
        shown region's depth - on a filled part its remaining excess instead, and the depth
        only with the protocol's swarf, which it raises."""
        s, st = self.session, self.station
        f = st.frames[-1]
        out: dict[str, Any] = {
            "type": "frame",
            "k": k,
            "t": round(f.t, 5),
            "x": round(f.x, 7),
            "v": round(f.vx, 6),
            "force": round(f.force_command, 4),
            "trigger": _page_number(f.trigger, 4),
            "contact": f.force_command > 0.0,
            "stationary": f.stationary,
            "reason": f.reason,
            "remaining": round(max(s.duration - st.t, 0.0), 3),
        }
        if k % DEPTH_EVERY == 0 or s.trial_over:
            # a filled part is drawn by what remains; its depth only raises the swarf
            if st.excess is None or s.protocol.swarf:
                out["depth"] = self.depth()
            if st.excess is not None:
                out["remaining_excess"] = self.remaining_excess()
        return out

    def _region(self, grid_map: NDArray[np.float64]) -> NDArray[np.float64]:
        """A map on the station's grid over the region the page shows, every ``stride``-th
        point."""
        a = np.asarray(grid_map)[self._rows, self._cols]
        return np.asarray(a[:: self.stride, :: self.stride], dtype=np.float64)

    def _shown(self) -> NDArray[np.float64]:
        """The depth of the region the page shows, every ``stride``-th grid point, m."""
        if not self.whole_part:
            return self.station.window_depth(self.stride)
        return np.asarray(self.station.depth[:: self.stride, :: self.stride])

    def depth(self) -> str:
        """The shown region's depth (the window, or the whole part) at the page's spacing,
        encoded."""
        return encode_depth(self._shown(), self.depth_scale)

    def remaining_excess(self) -> str:
        """What remains of the filler over the shown region at the page's spacing, encoded
        (:func:`encode_remaining`); the part's true remaining excess, the station's.

        Raises
        ------
        SessionError
            On a part without filler (the station has no excess map).
        """
        remaining = self.station.remaining
        if remaining is None or self.remaining_low is None or self.remaining_scale is None:
            raise SessionError("request", "remaining excess", "asked of a part with filler")
        return encode_remaining(self._region(remaining), self.remaining_low, self.remaining_scale)


def _tolerance(station: SandingStation) -> float:
    """How far below the nominal surface the station's part still counts as at it, m: its
    controller's (the station gives every excess map a surface target)."""
    target = station.controller.surface
    return 0.0 if target is None else float(target.tolerance)
