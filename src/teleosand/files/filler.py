"""Filler tables: the synthetic fairing compound a part table may carry, with units.

A protocol's part (``[parts.NAME]``) may hold patches of filler above its nominal surface,
each an ``[[parts.NAME.filler]]`` table of one of the kinds of :mod:`teleosand.parts.filler`::

    kind = "dome"       # x, y, radius, height
    kind = "strip"      # x, y, length, width, height; angle (default "0deg")
    kind = "cluster"    # x, y, radius, count, dome_radius, height; seed (default 0)

Positions are in the part frame (``"-60mm"``, the part's centre at 0), sizes ``> 0`` with their
unit (``"30mm"``, ``"20um"``); ``count`` and ``seed`` are plain integers. :func:`read_filler`
reads them, :func:`filler_table` writes a patch back as a record (SI, JSON-able) and
:func:`patch_from_table` rebuilds it from one, so that a stored trial says exactly which
filler it was sanded on.

Examples
--------
>>> from teleosand.files.reader import Fields
>>> t = Fields({"filler": [{"kind": "dome", "x": "-60mm", "y": "0mm", "radius": "30mm",
...                         "height": "20um"}]})
>>> (dome,) = read_filler(t)
>>> dome
Dome(x=-0.06, y=0.0, radius=0.03, height=2e-05)
>>> patch_from_table(filler_table(dome)) == dome
True
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ..errors import FieldError, InvalidParameterError
from ..parts.filler import Cluster, Dome, Patch, Strip
from .reader import Fields

__all__ = ["FILLER_KINDS", "filler_table", "patch_from_table", "read_filler"]

#: The kinds of filler patch and the class each builds.
FILLER_KINDS: dict[str, type[Dome] | type[Strip] | type[Cluster]] = {
    "dome": Dome,
    "strip": Strip,
    "cluster": Cluster,
}
# Each kind's dimensional keys (all in m but the strip's angle) and integer keys.
_LENGTHS: dict[str, tuple[str, ...]] = {
    "dome": ("radius", "height"),
    "strip": ("length", "width", "height"),
    "cluster": ("radius", "dome_radius", "height"),
}
_INTEGERS: dict[str, tuple[str, ...]] = {"dome": (), "strip": (), "cluster": ("count", "seed")}


def _patch(t: Fields) -> Patch:
    kind = t.text("kind", choices=tuple(FILLER_KINDS))
    values: dict[str, Any] = {"x": t.quantity("x", "m"), "y": t.quantity("y", "m")}
    for key in _LENGTHS[kind]:
        values[key] = t.quantity(key, "m", low=0.0, strict=True)
    if kind == "strip":
        values["angle"] = t.quantity("angle", "rad", 0.0)
    if kind == "cluster":
        values["count"] = t.integer("count", low=1)
        values["seed"] = t.integer("seed", 0)
    t.finish()
    try:
        return FILLER_KINDS[kind](**values)
    except InvalidParameterError as err:  # a strip wider than long, say: name the field
        key = err.name.rpartition(".")[2]
        raise t.error(key, t.raw(key, err.value), err.allowed) from None


def read_filler(t: Fields, key: str = "filler") -> tuple[Patch, ...]:
    """The filler patches of the array of tables ``key`` of ``t`` (empty if absent).

    Parameters
    ----------
    t : Fields
        The part table being read; ``key`` is marked as read.
    key : str
        The array's key.

    Returns
    -------
    tuple of Dome, Strip or Cluster

    Raises
    ------
    FieldError
        A kind that is not ``dome``, ``strip`` or ``cluster``, a missing or unknown key, a size
        that is not ``> 0`` or a value without its unit, naming the field
        (``parts.flat.filler[1].height``).
    """
    return tuple(_patch(p) for p in t.tables(key))


def filler_table(patch: Patch) -> dict[str, Any]:
    """The record of ``patch``: its kind and values in SI units (m, rad), JSON-able.

    Examples
    --------
    >>> filler_table(Strip(0.0, 0.0, length=0.06, width=0.02, height=15e-6))
    {'kind': 'strip', 'x': 0.0, 'y': 0.0, 'length': 0.06, 'width': 0.02, 'height': 1.5e-05, \
'angle': 0.0}
    """
    for kind, cls in FILLER_KINDS.items():
        if type(patch) is cls:
            fields = ("x", "y", *_LENGTHS[kind], *(("angle",) if kind == "strip" else ()))
            record: dict[str, Any] = {"kind": kind}
            record.update({k: float(getattr(patch, k)) for k in fields})
            record.update({k: int(getattr(patch, k)) for k in _INTEGERS[kind]})
            return record
    raise InvalidParameterError("patch", type(patch).__name__, "a Dome, Strip or Cluster")


def patch_from_table(record: Mapping[str, Any]) -> Patch:
    """The patch a record of :func:`filler_table` describes (SI values, no units).

    Raises
    ------
    FieldError
        A record that is not a patch's: an unknown kind, or keys missing or unknown.
    """
    kind = record.get("kind")
    if kind not in FILLER_KINDS:
        raise FieldError("filler.kind", kind, f"one of {', '.join(FILLER_KINDS)}")
    values = {k: v for k, v in record.items() if k != "kind"}
    cls = FILLER_KINDS[str(kind)]
    try:
        return cls(**values)
    except TypeError:
        expected = ("x", "y", *_LENGTHS[str(kind)], *_INTEGERS[str(kind)])
        raise FieldError("filler", sorted(values), f"the keys of a {kind}: {expected}") from None
