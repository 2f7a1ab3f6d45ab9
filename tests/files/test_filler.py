"""Filler tables: each kind read with its units, refused with the field named, and recorded."""

from __future__ import annotations

import math

import pytest

from teleosand.errors import FieldError
from teleosand.files.filler import filler_table, patch_from_table, read_filler
from teleosand.files.reader import Fields
from teleosand.parts.filler import Cluster, Dome, Strip

TABLES = [
    {"kind": "dome", "x": "-60mm", "y": "2mm", "radius": "28.5mm", "height": "30um"},
    {"kind": "strip", "x": "0mm", "y": "3mm", "length": "62mm", "width": "24mm",
     "height": "20um", "angle": "10deg"},
    {"kind": "cluster", "x": "62mm", "y": "0mm", "radius": "22mm", "count": 7,
     "dome_radius": "12mm", "height": "15um", "seed": 9},
]  # fmt: skip


def _read(tables: list[dict[str, object]]) -> tuple[object, ...]:
    return read_filler(Fields({"filler": tables}, source="p.toml", path="parts.flat"))


def test_each_kind_is_read_in_si() -> None:
    dome, strip, cluster = _read(TABLES)
    assert dome == Dome(-0.06, 0.002, 0.0285, 30e-6)
    assert strip == Strip(0.0, 0.003, 0.062, 0.024, 20e-6, math.radians(10.0))
    assert cluster == Cluster(0.062, 0.0, 0.022, 7, 0.012, 15e-6, 9)
    assert _read([]) == ()


def test_defaults_of_angle_and_seed() -> None:
    strip, cluster = _read(
        [{k: v for k, v in t.items() if k not in ("angle", "seed")} for t in TABLES[1:]]
    )
    assert isinstance(strip, Strip)
    assert strip.angle == 0.0
    assert isinstance(cluster, Cluster)
    assert cluster.seed == 0


@pytest.mark.parametrize(
    ("change", "field", "says"),
    [
        ({"kind": "blob"}, "parts.flat.filler[0].kind", "dome"),
        ({"height": "-5um"}, "parts.flat.filler[0].height", "> 0"),
        ({"height": 5e-6}, "parts.flat.filler[0].height", "unit"),
        ({"colour": "red"}, "parts.flat.filler[0]", "colour"),
    ],
)
def test_a_bad_table_names_its_field(change: dict[str, object], field: str, says: str) -> None:
    with pytest.raises(FieldError) as err:
        _read([{**TABLES[0], **change}])
    assert field in str(err.value)
    assert says in str(err.value)


def test_a_strip_wider_than_long_names_the_width() -> None:
    with pytest.raises(FieldError, match=r"filler\[0\]\.width.*length"):
        _read([{**TABLES[1], "width": "70mm"}])


def test_records_rebuild_the_patches() -> None:
    for patch in _read(TABLES):
        record = filler_table(patch)  # type: ignore[arg-type]
        assert all(isinstance(v, str | float | int) for v in record.values())
        assert patch_from_table(record) == patch
    with pytest.raises(FieldError, match="kind"):
        patch_from_table({"kind": "blob"})
    with pytest.raises(FieldError, match="keys of a dome"):
        patch_from_table({"kind": "dome", "x": 0.0})
