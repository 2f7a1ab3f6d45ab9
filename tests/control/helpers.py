"""Shared builders for the controller tests (a plain module)."""

from __future__ import annotations

from teleosand.control import ControlInputs, ControllerConfig, Mode
from teleosand.removal import Preston, Sander

PAD = Sander(0.0285, 0.0047, 350.0, 672e3, 0.009)  # thesis-curved preset
KP = Preston(1.362e-9)


def config(**kw: object) -> ControllerConfig:
    return ControllerConfig(PAD, KP, **kw)  # type: ignore[arg-type]


def inputs(t: float = 0.0, **kw: object) -> ControlInputs:
    """Valid inputs on the unconstrained part, travelling along its k1 axis at 0.1 m/s."""
    base: dict[str, object] = dict(
        velocity=(0.1, 0.0),
        k1=2.0,
        k2=1.33,
        k2_direction=(0.0, 1.0),
        trigger=1.0,
        mode=Mode.DEPTH,
        stamp=t,
        orbital_speed=None,
    )
    base.update(kw)
    return ControlInputs(**base)  # type: ignore[arg-type]
