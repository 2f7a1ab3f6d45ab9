"""The stationary detector on motion cues against the thesis's, on held-out sessions.

The sessions here use seeds from 2000 up; the detector's parameters were chosen on seeds
0-9 (``scripts/detector_study.py`` keeps the same split), so these are held out.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pytest

from teleosand.control import (
    CommandReason,
    MixtureTracker,
    MotionCueDetector,
    MotionCueTracker,
    TeleopController,
    load_default_detector,
)
from teleosand.control.recording import (
    DetectionScores,
    OperatorSession,
    StationaryTracker,
    operator_session,
    score_detections,
    stationary_decisions,
)
from teleosand.errors import InvalidParameterError

from .helpers import config, inputs

HELD_OUT = 2000  # first held-out seed


def cues() -> MotionCueTracker:
    return MotionCueTracker(MotionCueDetector(), MixtureTracker(load_default_detector(), 0.05, 0.5))


def thesis() -> MixtureTracker:
    return MixtureTracker(load_default_detector(), 0.05, 0.5)


def scores(
    sessions: list[OperatorSession],
    make: Callable[[], StationaryTracker],
    rate: float,
    *,
    with_command: bool = True,
) -> DetectionScores:
    out = []
    for s in sessions:
        r = s.resampled(rate)
        decided = stationary_decisions(r, make(), with_command=with_command)
        out.append(score_detections(r, decided))
    return DetectionScores.combined(out)


def test_session_labels_match_its_motion() -> None:
    s = operator_session(90.0, noise=0.0, seed=HELD_OUT + 70)
    lag = round(s.delay * s.rate)
    np.testing.assert_array_equal(s.velocity[lag:], s.command[:-lag])  # the robot, late
    assert np.all(s.velocity[s.at_rest] == 0.0)
    creep = np.abs(s.velocity[s.creep])
    assert 2e-3 <= creep.max() <= 5e-3
    for r in s.reversals:
        k = round(r * s.rate)
        assert s.velocity[k - 5] * s.velocity[k + 5] < 0.0  # through zero, either way
    for a, b in s.pauses[1:]:  # after the initial one
        assert 0.2 - 1e-9 <= b - a <= 3.0 + 1e-9 or b >= s.t[-1]  # the last may be cut
    assert s.resampled(20.0).t.size == s.t.size // 50
    with pytest.raises(InvalidParameterError):
        s.resampled(30.0)


@pytest.fixture(scope="module")
def noisy() -> list[OperatorSession]:
    """Held out, at the noisiest level of the study (2 mm/s on each axis)."""
    return [operator_session(90.0, noise=2e-3, seed=HELD_OUT + k) for k in range(2)]


@pytest.mark.parametrize("rate", [100.0, 20.0])
def test_cues_meet_the_targets_on_held_out_sessions(
    noisy: list[OperatorSession], rate: float
) -> None:
    c = scores(noisy, cues, rate)
    assert c.pauses >= 8
    assert c.reversals >= 15
    assert c.creep_ticks > 0
    assert c.precision >= 0.95
    assert c.recall >= 0.98
    assert c.median_onset <= 0.05
    assert c.pauses_missed == 0
    assert c.creep_flagged == 0  # creep is commanded: never rest
    if rate >= 100.0:
        assert c.reversals_flagged == 0


def test_the_thesis_detector_misses_the_targets_on_the_same_sessions(
    noisy: list[OperatorSession],
) -> None:
    """The comparison can fail: the mixture takes reversals and creep for rest."""
    c = scores(noisy, thesis, 100.0, with_command=False)
    assert c.precision < 0.95
    assert c.reversals_flagged > 0.5 * c.reversals
    assert c.creep_flagged > 0


def test_without_a_command_the_cues_are_the_thesis_detector() -> None:
    s = operator_session(30.0, noise=1e-3, seed=HELD_OUT + 50).resampled(100.0)
    a = stationary_decisions(s, cues(), with_command=False)
    b = stationary_decisions(s, thesis(), with_command=False)
    np.testing.assert_array_equal(a, b)
    bare = MotionCueTracker(MotionCueDetector())  # and nothing without a mixture
    assert not stationary_decisions(s, bare, with_command=False).any()


def test_a_command_lead_that_does_not_match_the_robot_costs_precision() -> None:
    """command_lead must be the robot's delay: 100 ms off, precision and recall fall."""
    s = [operator_session(60.0, noise=1e-3, delay=0.35, seed=HELD_OUT + 60)]
    c = scores(s, cues, 100.0)
    assert c.precision < 0.95
    assert c.median_onset < -0.05  # the commands say rest before the late robot stops


def test_reversal_through_zero_is_not_rest_but_a_pause_is() -> None:
    tr = MotionCueTracker(MotionCueDetector(command_lead=0.25, look_ahead=0.15))
    dt = 0.01
    # a command through zero at t = 1 s at 0.5 m/s^2, then the same command holding zero
    for stop in (False, True):
        tr.reset()
        seen = []
        for k in range(300):
            t = k * dt
            c = 0.5 * (1.0 - t) if not (stop and t >= 1.0) else 0.0
            r = t - 0.25  # the robot, 250 ms behind
            v = 0.5 * (1.0 - r) if r > 0.0 and not (stop and r >= 1.0) else 0.0
            seen.append(tr.update(t, v if r > 0.0 else 0.0, 0.0, (c, 0.0), t))
        if stop:
            first = int(np.argmax(np.array(seen) == 1.0))
            assert first * dt == pytest.approx(1.25, abs=dt + 1e-9)  # the robot stops then
        else:
            assert max(seen[30:]) == 0.0


def _sinusoid_flags(tracker: StationaryTracker, rate: float, command: bool) -> int:
    """Ticks judged stationary on the thesis's pass x = A sin(2 pi t / 4 s), robot 250 ms
    behind its commands: it never rests, its speed passes zero every 2 s."""
    w, a = 2.0 * math.pi / 4.0, 0.104 * 2.0 * math.pi / 4.0
    flagged, prev = 0, None
    for k in range(round(20.0 * rate)):
        t = k / rate
        v = a * math.cos(w * (t - 0.25)) if t > 0.25 else 0.0
        if command and prev is not None:
            p = tracker.update(t, v, 0.0, prev, t - 1.0 / rate)
        else:
            p = tracker.update(t, v, 0.0)
        prev = (a * math.cos(w * t), 0.0)
        flagged += int(t > 1.0 and p > 0.5)
    return flagged


@pytest.mark.parametrize("rate", [100.0, 20.0, 10.0, 5.0])
def test_the_sinusoid_reversals_are_not_rest_at_any_tick_rate(rate: float) -> None:
    assert _sinusoid_flags(cues(), rate, command=True) == 0


def test_the_thesis_detector_flags_the_sinusoid_at_20_hz() -> None:
    assert _sinusoid_flags(thesis(), 20.0, command=False) > 0


def test_zero_lead_needs_the_rest_to_have_lasted() -> None:
    """With no lead (a robot that is where its commands put it) nothing of the future is
    known: the commanded rest must already have lasted look_ahead."""
    tr = MotionCueTracker(MotionCueDetector(command_lead=0.0, look_ahead=0.15))
    values = [tr.update(k * 0.01, 0.0, 0.0, (0.0, 0.0), k * 0.01) for k in range(30)]
    assert values.index(1.0) == 15


def test_measured_motion_vetoes_a_commanded_rest() -> None:
    tr = MotionCueTracker(MotionCueDetector(command_lead=0.1))
    for k in range(100):
        v = tr.update(k * 0.01, 0.05, 0.0, (0.0, 0.0), k * 0.01)  # moved by something else
    assert v == 0.0


@pytest.mark.parametrize(
    ("command", "stamp"),
    [
        ((math.nan, 0.0), None),
        ((1e308 * 10, 0.0), None),
        ((10**400, 0), None),
        ("fast", None),
        ((0.0,), None),
        ((0.0, 0.0), 10**400),
        ((0.0, 0.0), math.nan),
        ((0.0, 0.0), "now"),
        ((0.0, 0.0), 1e9),  # in the future
    ],
)
def test_broken_commands_are_no_commands(command: object, stamp: object) -> None:
    tr = MotionCueTracker(MotionCueDetector(), thesis())
    ref = thesis()
    for k in range(100):
        t = k * 0.01
        got = tr.update(t, 0.0, 0.0, command, stamp)  # type: ignore[arg-type]
        assert got == ref.update(t, 0.0, 0.0)


def test_parameters_are_checked() -> None:
    for bad in ({"command_lead": -0.1}, {"moving_speed": 0.0}, {"look_ahead": math.nan}):
        with pytest.raises(InvalidParameterError):
            MotionCueDetector(**bad)  # type: ignore[arg-type]
    with pytest.raises(InvalidParameterError):
        config(stationary_method="gmm")
    with pytest.raises(InvalidParameterError):
        config(cues=0.25)


def _run(ctl: TeleopController, command: float, n: int = 100) -> CommandReason:
    cmd = None
    for k in range(n):
        t = k * 0.01
        u = inputs(t, velocity=(command, 0.0), commanded_velocity=(command, 0.0), command_stamp=t)
        cmd = ctl.step(t, u)
    assert cmd is not None
    return cmd.reason


def test_controller_uses_the_command_to_tell_creep_from_rest() -> None:
    cfg = config(slew_rate=1e9, cues=MotionCueDetector(command_lead=0.1))
    assert _run(TeleopController(cfg), 0.0) is CommandReason.STATIONARY
    assert _run(TeleopController(cfg), 0.002) is CommandReason.DEPTH_CONTROL  # creep
    # the thesis's detector, selected, takes the 2 mm/s creep for rest
    old = config(slew_rate=1e9, stationary_method="thesis")
    assert _run(TeleopController(old), 0.002) is CommandReason.STATIONARY
    assert _run(TeleopController(config(detector=None)), 0.0) is CommandReason.DEPTH_CONTROL


@pytest.mark.slow
@pytest.mark.parametrize("noise", [0.5e-3, 1e-3, 2e-3])
def test_the_detector_table_on_held_out_sessions(noise: float) -> None:
    """The table of scripts/detector_study.py: every noise level and tick rate."""
    i = {0.5e-3: 0, 1e-3: 1, 2e-3: 2}[noise]
    sessions = [operator_session(120.0, noise=noise, seed=HELD_OUT + 100 * i + k) for k in range(4)]
    for rate in (1000.0, 200.0, 100.0, 50.0, 20.0):
        c = scores(sessions, cues, rate)
        assert c.precision >= 0.95, rate
        assert c.recall >= 0.98, rate
        assert c.median_onset <= 0.05, rate
        assert c.creep_flagged == 0, rate
        if rate >= 100.0:
            assert c.reversals_flagged == 0, rate
        old = scores(sessions, thesis, rate, with_command=False)
        assert old.precision < 0.8, rate
        assert old.reversals_flagged > 0.9 * old.reversals, rate


@pytest.mark.parametrize("rate", [10.0, 8.0, 5.0])
def test_a_slow_loop_still_decides_on_the_commands(rate: float) -> None:
    # The loop hands the last tick's command, one gap old: at 10 Hz and below that gap is
    # command_timeout or more, and the mixture used to decide in silence.
    alone = MotionCueTracker(MotionCueDetector())  # no fallback: 0 unless the cues decide
    dt = 1.0 / rate
    values = [alone.update(k * dt, 0.0, 0.0, (0.0, 0.0), (k - 1) * dt) for k in range(1, 30)]
    assert values[-1] == 1.0
    s = scores([operator_session(120.0, noise=1e-3, seed=HELD_OUT + 7)], cues, rate)
    print(
        f"{rate:g} Hz: precision {s.precision:.3f}, {s.reversals_flagged}/{s.reversals} reversals"
    )
    assert s.reversals_flagged == 0  # the mixture flags most of them
    assert s.precision >= 0.85
