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
