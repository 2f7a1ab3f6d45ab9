"""The ``[wear]`` table of scenarios and controller configurations: a sheet that dulls.

::

    [wear]
    model = "volume"          # eta falls with the volume removed; or "time": with sanding time
    floor = 0.4               # the efficiency of a fully worn sheet, 0 to 1
    volume_scale = "10cm^3"   # model "volume": the volume over which the excess falls by e
    time_constant = "10min"   # model "time": the sanding time over which it falls by e
    used = "2cm^3"            # the sheet's state at start ("90s" for model "time"); 0 if absent

The models are those of :mod:`teleosand.removal.wear`; volumes are written with their unit
(``m^3``, ``cm^3``, ``mm^3``), times with theirs.

Examples
--------
>>> from teleosand.files.reader import Fields
>>> model, used = read_wear(Fields({"floor": 0.4, "volume_scale": "10cm^3", "used": "2cm^3"}))
>>> model.label, round(used * 1e6, 6)
('wear to 0.4 over 10 cm^3 removed', 2.0)
"""

from __future__ import annotations

from ..errors import InvalidParameterError
from ..removal import TimeWear, VolumeWear, WearModel
from .reader import Fields

__all__ = ["read_wear"]

_MODELS = ("volume", "time")


def read_wear(t: Fields) -> tuple[WearModel, float]:
    """The wear model of a ``[wear]`` table and the sheet's state at start (m^3 or s).

    Raises
    ------
    FieldError
        Naming the table's key (``wear.floor``) for a missing, unknown or bad value.
    """
    kind = t.text("model", "volume", choices=_MODELS)
    scale_key, other, unit = (
        ("volume_scale", "time_constant", "m^3") if kind == "volume" else
        ("time_constant", "volume_scale", "s")
    )  # fmt: skip
    if t.has(other):
        raise t.error(other, t.raw(other), f"absent with model = {kind!r} (it takes {scale_key})")
    floor = t.number("floor")
    scale = t.quantity(scale_key, unit, low=0.0, strict=True)
    used = t.quantity("used", unit, 0.0, low=0.0)
    t.finish()
    try:
        model: WearModel = VolumeWear(floor, scale) if kind == "volume" else TimeWear(floor, scale)
    except InvalidParameterError as err:
        key = err.name.removeprefix("wear.")
        raise t.error(key, t.raw(key), err.allowed) from None
    return model, used
