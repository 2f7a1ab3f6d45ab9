"""The page's messages: valid ones parse; anything else is a MessageError, never a crash."""

from __future__ import annotations

import json
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from teleosand.virtual.messages import (
    MAX_MESSAGE_BYTES,
    Answers,
    Hello,
    Input,
    MessageError,
    parse_client_message,
)


@pytest.mark.parametrize(
    ("text", "kind"),
    [
        ('{"type": "hello", "token": null}', Hello),
        ('{"type": "hello", "token": "abcdEFGH_-12"}', Hello),
        ('{"type": "input", "seq": 3, "stick": -1, "trigger": 0.5, "source": "gamepad"}', Input),
        ('{"type": "input", "seq": 4, "stick": 1, "trigger": 0.7, "source": "keyboard"}', Input),
        ('{"type": "input", "seq": 3, "target_x": 0.12, "trigger": 1}', Input),
        (
            '{"type": "answers", "answers": [{"comparison": "flat", "statement": "preferred",'
            ' "value": 7}], "comment": "ok"}',
            Answers,
        ),
    ],
)
def test_valid_messages(text: str, kind: type) -> None:
    assert isinstance(parse_client_message(text), kind)


HOSTILE = [
    "",
    "not json",
    "[1, 2, 3]",
    '"hello"',
    "null",
    '{"kind": "hello"}',
    '{"type": "shutdown"}',
    '{"type": {"$ne": null}}',
    '{"type": "hello", "token": "\'; DROP TABLE participants; --"}',
    '{"type": "hello", "token": "../../etc/passwd"}',
    '{"type": "hello", "token": "short"}',
    '{"type": "hello", "token": 12345678}',
    '{"type": "hello", "__proto__": {"admin": true}}',
    '{"type": "consent", "agree": "yes"}',
    '{"type": "consent", "agree": 1}',
    '{"type": "consent"}',
    '{"type": "input", "seq": 1, "trigger": NaN}',
    '{"type": "input", "seq": 1, "trigger": Infinity}',
    '{"type": "input", "seq": 1, "trigger": 1e999}',
    '{"type": "input", "seq": 1, "trigger": 1.5}',
    '{"type": "input", "seq": 1, "trigger": -0.1}',
    '{"type": "input", "seq": 1, "trigger": "1"}',
    '{"type": "input", "seq": 1, "trigger": true}',
    '{"type": "input", "seq": -1, "trigger": 1}',
    '{"type": "input", "seq": 1.5, "trigger": 1}',
    '{"type": "input", "seq": 1, "stick": 2, "trigger": 1}',
    '{"type": "input", "seq": 1, "target_x": 1e300, "trigger": 1}',
    '{"type": "input", "seq": 1, "trigger": 1, "source": "joystick"}',
    '{"type": "input", "seq": 1, "trigger": 1, "force": 1000}',
    '{"type": "answers", "answers": [{"comparison": "flat", "statement": "x", "value": 99}]}',
    '{"type": "answers", "answers": [{"comparison": "", "statement": "x", "value": 3}]}',
    '{"type": "answers", "answers": {"flat": 3}}',
    '{"type": "answers", "answers": [], "comment": ' + json.dumps("x" * 10_001) + "}",
    "[" * 50_000 + "]" * 50_000,
    '{"type": "hello", "token": null, "pad": "' + "x" * MAX_MESSAGE_BYTES + '"}',
    b"\xff\xfe\x00garbage",
]


@pytest.mark.parametrize("text", HOSTILE, ids=range(len(HOSTILE)))
def test_hostile_messages_are_refused_with_a_reason(text: str | bytes) -> None:
    with pytest.raises(MessageError) as err:
        parse_client_message(text)
    assert 0 < len(str(err.value)) < 400


json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
    lambda inner: (
        st.lists(inner, max_size=5) | st.dictionaries(st.text(max_size=8), inner, max_size=5)
    ),
    max_leaves=20,
)
typed = st.fixed_dictionaries(
    {"type": st.sampled_from(["hello", "consent", "next", "input", "finish", "answers"])},
    optional={
        "token": json_values,
        "agree": json_values,
        "seq": json_values,
        "stick": json_values,
        "trigger": json_values,
        "answers": json_values,
        "comment": json_values,
        "target_x": json_values,
    },
)


@settings(max_examples=150, deadline=None)
@given(st.one_of(json_values, typed))
def test_any_json_is_parsed_or_refused(value: Any) -> None:
    text = json.dumps(value)
    try:
        msg = parse_client_message(text)
    except MessageError:
        return
    if isinstance(msg, Input):  # what passes is in range
        assert 0.0 <= msg.trigger <= 1.0
        assert msg.stick is None or -1.0 <= msg.stick <= 1.0


def test_an_integer_longer_than_any_message_needs_is_an_invalid_message() -> None:
    # 4301 digits is past Python's int-parsing limit, which raises a bare ValueError.
    for digits in (21, 4301, 60_000):
        with pytest.raises(MessageError, match="digits"):
            parse_client_message('{"type": "input", "seq": 1, "stick": ' + "9" * digits + "}")
    assert parse_client_message('{"type": "input", "seq": 12345, "trigger": 1}').seq == 12345
