"""Every IDL type of teleosand.ros2.msgs against the ROS 2 ``.msg`` definitions, field by field.

The definitions are those of ros2/common_interfaces and ros2/rcl_interfaces
(``interfaces/``, a copy of the reference set beside the repository, which is checked to be
the same where it is there). For each type: the DDS type name, and per field, in order, the
name, the type (a primitive's IDL kind, or the nested type's DDS name), the array kind
(none, unbounded sequence, bounded sequence, fixed array) with its bound, and the default.
"""

from __future__ import annotations

import filecmp
import re
from dataclasses import MISSING, dataclass, fields
from pathlib import Path
from typing import Any, get_args, get_origin

import pytest

pytest.importorskip("cyclonedds", reason="the ros2 extra (cyclonedds) is not installed")

from cyclonedds.idl import IdlStruct
from cyclonedds.idl._main import get_extended_type_hints
from cyclonedds.idl.types import array, bounded_str, sequence

from teleosand.ros2 import msgs

HERE = Path(__file__).resolve().parent
INTERFACES = HERE / "interfaces"
SHARED = HERE.parents[2] / "shared" / "ros2-interfaces"

#: ROS 2 primitive -> the IDL kind cyclonedds annotates it with (rosidl's mapping).
PRIMITIVES = {
    "bool": "bool",
    "byte": "byte",
    "char": "uint8",
    "int8": "int8",
    "uint8": "uint8",
    "int16": "int16",
    "uint16": "uint16",
    "int32": "int32",
    "uint32": "uint32",
    "int64": "int64",
    "uint64": "uint64",
    "float32": "float32",
    "float64": "float64",
    "string": "string",
}


@dataclass(frozen=True)
class MsgField:
    name: str
    base: str  # a primitive, or pkg/msg/Type
    kind: str  # "single", "sequence", "bounded", "array"
    bound: int | None
    default: str | None


def parse_msg(path: Path) -> list[MsgField]:
    """The fields of a ``.msg`` file, in order (constants skipped: they are not on the wire)."""
    pkg = path.parent.parent.name
    out = []
    for raw in path.read_text(encoding="utf-8").splitlines():
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split(None, 2)
        type_, name = parts[0], parts[1]
        if "=" in name or (len(parts) > 2 and parts[2].startswith("=")):
            continue  # a constant
        default = parts[2].strip() if len(parts) > 2 else None
        m = re.fullmatch(r"([\w/]+?)(<=\d+)?(\[(<=)?(\d*)\])?", type_)
        assert m, f"{path}: cannot read the type {type_!r}"
        base = m.group(1)
        kind, bound = "single", None
        if m.group(3):
            if m.group(5) == "":
                kind = "sequence"
            else:
                kind, bound = ("bounded" if m.group(4) else "array"), int(m.group(5))
        if base not in PRIMITIVES:
            p, _, t = base.rpartition("/")
            base = f"{p or pkg}/msg/{t}"
        out.append(MsgField(name, base, kind, bound, default))
    return out


def definitions() -> dict[str, Path]:
    return {
        f"{p.parent.parent.name}/msg/{p.stem}": p for p in sorted(INTERFACES.glob("*/msg/*.msg"))
    }


def idl_base(hint: Any) -> str:
    """The primitive kind or nested DDS type name of one (element) type hint."""
    if isinstance(hint, type) and issubclass(hint, IdlStruct):
        return str(hint.__idl_typename__)
    if hint is str or isinstance(hint, bounded_str):
        return "string"
    if hint is bool:
        return "bool"
    if get_origin(hint) is not None:  # Annotated[int, "int32"]
        return str(get_args(hint)[1])
    if isinstance(hint, str):
        return hint
    raise AssertionError(f"unexpected type hint {hint!r}")


def dds_name(ros_name: str) -> str:
    pkg, _, name = ros_name.partition("/msg/")
    return f"{pkg}::msg::dds_::{name}_"


def test_the_reference_definitions_are_the_shared_set() -> None:
    if not SHARED.is_dir():
        pytest.skip(f"no {SHARED} beside the repository to compare with")
    names = sorted(p.relative_to(SHARED) for p in SHARED.rglob("*") if p.is_file())
    ours = sorted(p.relative_to(INTERFACES) for p in INTERFACES.rglob("*") if p.is_file())
    assert names == ours
    for name in names:
        assert filecmp.cmp(SHARED / name, INTERFACES / name, shallow=False), name


def test_every_idl_type_has_a_definition_and_every_definition_a_type() -> None:
    assert set(msgs.MESSAGE_TYPES) == set(definitions())


@pytest.mark.parametrize("ros_name", sorted(definitions()))
def test_the_idl_type_matches_the_msg_field_by_field(ros_name: str) -> None:
    cls = msgs.MESSAGE_TYPES[ros_name]
    assert cls.__idl_typename__ == dds_name(ros_name)
    expected = parse_msg(definitions()[ros_name])
    hints = get_extended_type_hints(cls)
    assert list(hints) == [f.name for f in expected], "field names and order"
    by_name = {f.name: f for f in fields(cls)}
    for f in expected:
        hint = hints[f.name]
        where = f"{ros_name}.{f.name}"
        if f.kind == "single":
            assert not isinstance(hint, sequence | array), where
            element = hint
        elif f.kind == "array":
            assert isinstance(hint, array), where
            assert hint.length == f.bound, where
            element = hint.subtype
        else:
            assert isinstance(hint, sequence), where
            assert hint.max_length == f.bound, where  # None: unbounded
            element = hint.subtype
        want = PRIMITIVES.get(f.base, dds_name(f.base) if f.base not in PRIMITIVES else "")
        assert idl_base(element) == want, where
        # The .msg default where it gives one, else rosidl's zero.
        dc = by_name[f.name]
        value = dc.default if dc.default is not MISSING else dc.default_factory()  # type: ignore[misc]
        if f.default is not None:
            assert value == type(value)(f.default), where
        elif f.kind != "single":
            assert list(value) == [], where
        elif f.base in PRIMITIVES:
            assert value == ("" if f.base == "string" else 0), where
        else:
            assert isinstance(value, msgs.MESSAGE_TYPES[f.base]), where


def test_a_message_round_trips_through_xcdr1() -> None:
    joy = msgs.Joy(msgs.Header(msgs.Time(3, 7), "pad"), [0.5, -1.0], [0, 1, 0])
    data = joy.serialize()
    assert data[:2] == b"\x00\x01"  # CDR_LE: XCDR1, as rmw_cyclonedds_cpp writes it
    assert msgs.Joy.deserialize(data) == joy


def _sample(cls: type, seed: list[int]) -> Any:
    """An instance of an IDL struct with a distinct value in every field (sequences of two)."""

    def value(hint: Any) -> Any:
        if isinstance(hint, sequence):
            return [value(hint.subtype), value(hint.subtype)]
        if isinstance(hint, type) and issubclass(hint, IdlStruct):
            return _sample(hint, seed)
        seed[0] += 1
        kind = idl_base(hint)
        if kind == "string":
            return f"s{seed[0]}"
        if kind.startswith("float"):
            return seed[0] + 0.5
        return seed[0] % 100

    hints = get_extended_type_hints(cls)
    return cls(**{name: value(hint) for name, hint in hints.items()})


def _tree(msg: Any) -> Any:
    """A message (cyclonedds or rosbags) as nested plain values, for comparison."""
    if hasattr(msg, "__dataclass_fields__"):
        # rosbags keeps a .msg's constants (OK, WARN, ...) beside the fields: not on the wire
        names = [k for k in msg.__dataclass_fields__ if k != "__msgtype__" and not k.isupper()]
        return {k: _tree(getattr(msg, k)) for k in names}
    if hasattr(msg, "tolist"):
        return msg.tolist()
    if isinstance(msg, list | tuple):
        return [_tree(m) for m in msg]
    return msg


@pytest.mark.parametrize("ros_name", sorted(definitions()))
def test_the_bytes_are_what_an_independent_ros2_cdr_implementation_writes(ros_name: str) -> None:
    """rosbags' CDR serialiser (written from the ROS 2 definitions, not from these classes)
    reads what cyclonedds writes, and writes the same bytes back."""
    rosbags = pytest.importorskip("rosbags.typesys", reason="the bags extra is not installed")
    store = rosbags.get_typestore(rosbags.Stores.ROS2_HUMBLE)
    msg = _sample(msgs.MESSAGE_TYPES[ros_name], [0])
    data = bytes(msg.serialize())
    theirs = store.deserialize_cdr(data, ros_name)
    assert _tree(theirs) == _tree(msg)
    assert bytes(store.serialize_cdr(theirs, ros_name)) == data


def test_the_diagnostic_levels_are_the_msg_constants() -> None:
    text = (INTERFACES / "diagnostic_msgs/msg/DiagnosticStatus.msg").read_text(encoding="utf-8")
    constants = dict(re.findall(r"^byte (\w+)=(\d+)", text, flags=re.MULTILINE))
    assert constants == {"OK": "0", "WARN": "1", "ERROR": "2", "STALE": "3"}
    for name, value in constants.items():
        assert getattr(msgs, name) == int(value)
