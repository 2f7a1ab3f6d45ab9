"""Helpers shared by the simulator tests (a plain module; fixtures live in conftest.py)."""

from __future__ import annotations

import numpy as np

from teleosand.sim import Recorded

KP = 1.362e-9  # Preston coefficient of thesis ch. 4, m s^2/kg


def straight_pass(x_end: float, speed: float, rate: float = 1000.0, y: float = 0.0) -> Recorded:
    """A pass along x from -x_end to +x_end (m) at constant ``speed`` (m/s)."""
    n = round(2.0 * x_end / speed * rate)
    t = np.linspace(0.0, 2.0 * x_end / speed, n + 1)
    return Recorded(t, -x_end + speed * t, np.full(t.size, y), name="straight pass")
