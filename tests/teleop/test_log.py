"""The loop's log can be bounded, for loops that run for hours."""

from __future__ import annotations

import pytest

from teleosand.teleop.loop import TeleopLog


def test_a_bounded_log_keeps_the_newest_rows() -> None:
    log = TeleopLog(2)
    width = len(TeleopLog.COLUMNS)
    for k in range(5):
        log.rows.append((float(k),) * width)
    assert [row[0] for row in log.rows] == [3.0, 4.0]
    assert log.arrays()["t"].tolist() == [3.0, 4.0]


def test_an_unbounded_log_keeps_everything_and_a_zero_limit_is_refused() -> None:
    log = TeleopLog()
    for k in range(1000):
        log.rows.append((float(k),) * len(TeleopLog.COLUMNS))
    assert len(log.arrays()["t"]) == 1000
    with pytest.raises(ValueError, match="at least 1"):
        TeleopLog(0)


def test_the_log_columns_are_the_frames_fields_and_rows_decode_by_name() -> None:
    import dataclasses
    import math

    from teleosand.control import CommandReason
    from teleosand.removal import ContactCase
    from teleosand.teleop.loop import REASONS, Frame

    assert tuple(f.name for f in dataclasses.fields(Frame)) == TeleopLog.COLUMNS
    for name in ("target_x", "contact_case", "stationary", "stationary_p", "force_measured"):
        assert name in TeleopLog.COLUMNS
    row = [0.5] * len(TeleopLog.COLUMNS)
    c = TeleopLog.COLUMNS.index
    row[c("reason")] = float(REASONS.index(CommandReason.STALE_INPUT))
    row[c("contact_case")] = float(ContactCase.FULLY_CONSTRAINED)
    row[c("stationary")] = 1.0
    row[c("faults")] = 3.0
    f = Frame.from_row(tuple(row))
    assert (f.reason, f.contact_case, f.stationary, f.faults) == (
        "stale-input",
        "fully_constrained",
        True,
        3,
    )
    assert f.row()[0] == 0.5
    assert len(f.row()) == len(TeleopLog.COLUMNS)
    row[c("contact_case")] = math.nan
    assert Frame.from_row(tuple(row)).contact_case == ""
    log = TeleopLog()
    log.rows.append(tuple(row))
    assert log.frames() == [Frame.from_row(tuple(row))]
