"""The messages between the page and the server, and their schema (pydantic).

Every message from the page is one JSON object with a ``type``; :func:`parse_client_message`
checks it against the models below - unknown types and fields, wrong types, NaN and
infinities, values off their range and oversized text are all refused with a
:class:`MessageError` whose text says what was wrong, which the server sends back as an
``error`` message. Nothing a page sends can reach the session unchecked.

Page to server:

``hello``    ``{"type": "hello", "token": null | "...", "channel": "page" | "input"}`` - resume a
             participant; ``"input"`` opens the page's input channel (a second websocket,
             of its input clock's worker, that sends only ``input``).
``consent``  ``{"type": "consent", "agree": true}``
``next``     ``{"type": "next"}`` - past a slide, or start the trial being introduced.
``input``    ``{"type": "input", "seq": 12, "stick": -0.4 | null, "target_x": 0.03 | null,
             "trigger": 0.8, "source": "gamepad" | "mouse" | "keyboard"}`` - on the page's
             input clock (the trial's ``input_rate``), never tied to its animation frames;
             the keyboard's arrows are a stick at -1, 0 or 1.
``finish``   ``{"type": "finish"}`` - end the running trial early.
``answers``  ``{"type": "answers", "answers": [{"comparison": "flat", "statement":
             "better-result", "value": 5}, ...], "comment": "..."}``

Server to page: ``session`` (token and participant number), ``view`` (the step to show),
``trial`` (the geometry and colours of a trial that starts), ``frame`` (60 per second while a
trial runs), ``saved`` (a trial is committed), ``error`` (``code`` and ``message``), and to an
input channel ``input-channel`` (attached; nothing else but errors follows).

Examples
--------
>>> parse_client_message('{"type": "input", "seq": 1, "stick": 0.5, "trigger": 1}').stick
0.5
>>> parse_client_message('{"type": "input", "seq": 1, "trigger": NaN}')
Traceback (most recent call last):
...
teleosand.errors.MessageError: input.trigger: Input should be a finite number
"""

from __future__ import annotations

import json
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError

from ..errors import MessageError

__all__ = [
    "MAX_INTEGER_DIGITS",
    "MAX_MESSAGE_BYTES",
    "Answer",
    "Answers",
    "ClientMessage",
    "Consent",
    "Finish",
    "Hello",
    "Input",
    "MessageError",
    "Next",
    "parse_client_message",
]

#: Longest message accepted from a page, bytes (a questionnaire with a long comment fits).
MAX_MESSAGE_BYTES = 65_536
#: Most digits of a JSON integer: every count and number in a message fits in 16.
MAX_INTEGER_DIGITS = 20


class _Message(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True, frozen=True)


class Hello(_Message):
    """Start a new participant (``token`` null) or resume the one with ``token``; with
    ``channel`` ``"input"``, attach the input channel of the page that has it open."""

    type: Literal["hello"]
    token: (
        Annotated[str, Field(min_length=8, max_length=64, pattern=r"^[A-Za-z0-9_-]+$")] | None
    ) = None
    channel: Literal["page", "input"] = "page"


class Consent(_Message):
    """The consent slide's answer."""

    type: Literal["consent"]
    agree: bool


class Next(_Message):
    """Past an instruction slide, or start the introduced trial."""

    type: Literal["next"]


class Input(_Message):
    """The operator's device at one tick of the page's input clock.

    ``stick`` (gamepad, -1..1) takes precedence over ``target_x`` (the pointer along the
    part, m); with neither, the sander is told to stop.
    """

    type: Literal["input"]
    seq: Annotated[int, Field(ge=0, le=2**53)]
    stick: Annotated[float, Field(ge=-1.0, le=1.0)] | None = None
    target_x: Annotated[float, Field(ge=-2.0, le=2.0)] | None = None
    trigger: Annotated[float, Field(ge=0.0, le=1.0)]
    source: Literal["mouse", "gamepad", "keyboard"] = "mouse"


class Finish(_Message):
    """End the running trial early."""

    type: Literal["finish"]


class Answer(_Message):
    """One Likert answer (1 = the scale's first label)."""

    comparison: Annotated[str, Field(min_length=1, max_length=100)]
    statement: Annotated[str, Field(min_length=1, max_length=40)]
    value: Annotated[int, Field(ge=1, le=15)]


class Answers(_Message):
    """The whole questionnaire at once, with the free comment."""

    type: Literal["answers"]
    answers: Annotated[list[Answer], Field(max_length=500)]
    comment: Annotated[str, Field(max_length=10_000)] = ""


ClientMessage = Annotated[
    Hello | Consent | Next | Input | Finish | Answers, Field(discriminator="type")
]
_ADAPTER: TypeAdapter[Hello | Consent | Next | Input | Finish | Answers] = TypeAdapter(
    ClientMessage
)
_TYPES = ("hello", "consent", "next", "input", "finish", "answers")


def _bounded_int(text: str) -> int:
    """A JSON integer, refused when longer than any message needs.

    Python's own limit (4300 digits) raises a ``ValueError`` deep in ``json.loads``; a
    shorter, explicit one makes such a number an ordinary invalid message.
    """
    if len(text.lstrip("-")) > MAX_INTEGER_DIGITS:
        raise MessageError(f"message: an integer of more than {MAX_INTEGER_DIGITS} digits")
    return int(text)


def parse_client_message(text: str | bytes) -> Hello | Consent | Next | Input | Finish | Answers:
    """Check one message from the page against the schema.

    Raises
    ------
    MessageError
        With a short description of the first problems found; the offending values are
        not echoed at length.
    """
    if len(text) > MAX_MESSAGE_BYTES:
        raise MessageError(f"message: longer than {MAX_MESSAGE_BYTES} bytes")
    try:
        data = json.loads(text, parse_int=_bounded_int)
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as err:
        raise MessageError(f"message: not JSON ({err.__class__.__name__})") from None
    if not isinstance(data, dict):
        raise MessageError("message: a JSON object with a 'type' is expected")
    kind = data.get("type")
    if kind not in _TYPES:
        shown = repr(kind)[:40]
        raise MessageError(f"type: {shown} is not one of {', '.join(_TYPES)}")
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as err:
        problems = []
        for e in err.errors()[:3]:
            where = ".".join(str(p) for p in e["loc"])
            problems.append(f"{where}: {e['msg']}")
        raise MessageError("; ".join(problems)) from None
