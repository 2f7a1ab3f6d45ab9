"""Shared fixtures: the thesis's two pads and its Preston coefficient."""

from __future__ import annotations

import pytest

from teleosand.removal import Preston, Sander

KP = 1.362e-9  # thesis ch. 4, m s^2/kg


@pytest.fixture
def curved_pad() -> Sander:
    """57 mm pad of the curved validations (thesis sec. 4.2): 672 kPa, 9 mm."""
    return Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)


@pytest.fixture
def flat_pad() -> Sander:
    """88 mm pad of the flat validation (thesis sec. 4.1)."""
    return Sander(0.044, 0.0047, 350.0, 672e3, 0.009)


@pytest.fixture
def preston() -> Preston:
    return Preston(KP)
