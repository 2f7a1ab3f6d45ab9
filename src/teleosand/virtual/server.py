"""The web server of the virtual environment: FastAPI, uvicorn, one websocket per page.

Routes: ``/`` the page, ``/static/*`` its ES modules, ``/vendor/three/*`` three.js's build
folder from ``node_modules`` (see :func:`find_three`), ``/api/info`` a small status, and
``/ws`` the session's websocket.

Per websocket a :class:`_Connection` owns one :class:`~teleosand.experiments.session.
ParticipantSession`; what it sends of the session is shaped in :mod:`.views`. Messages are
checked by :func:`~teleosand.virtual.messages.parse_client_message`; a bad one, or one the
current step does not allow, gets an ``error`` message back and changes nothing. While a
trial runs, a task ticks the session at the protocol's frame rate on the server's clock - the
page only supplies the latest input, so a slow, hidden or hostile page cannot speed the
simulation up; inputs that stop coming go stale, and the controller's watchdog lifts the pad.
The page sends its inputs from a worker on a clock of its own, over a second websocket (a
``hello`` with ``channel`` ``"input"`` and the session's token), so that rendering, which
may hold the page's main thread for tens of milliseconds, cannot delay them; the server stamps
each input when it arrives and judges staleness by that alone (:func:`.views.input_rate`).
A finished trial is committed in a worker thread, so that writing it does not stall other
pages' frames. A page that goes away mid-trial loses that trial only; the same token resumes
at it. A second page that resumes a token takes the session over and the first is closed.

The server binds 127.0.0.1 unless told otherwise (``--host``).
"""

from __future__ import annotations

import asyncio
import contextlib
import dataclasses
import gzip
import json
import logging
import math
import os
import secrets
import time
from collections import deque
from collections.abc import AsyncIterator, Callable, Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import FastAPI, HTTPException, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse
from fastapi.staticfiles import StaticFiles

from ..errors import (
    EnvironmentProblemError,
    InvalidInputError,
    InvalidParameterError,
    StorageError,
    TeleosandError,
)
from ..experiments.protocol import Protocol
from ..experiments.session import ParticipantSession, SessionError, warm_up_protocol
from ..experiments.storage import Attempt, ParticipantRecord, Storage, TrialRecord
from .messages import (
    MAX_MESSAGE_BYTES,
    Answers,
    Consent,
    Finish,
    Hello,
    Input,
    MessageError,
    Next,
    parse_client_message,
)
from .views import TrialDisplay, notice_view, step_view

__all__ = ["DEFAULT_HOST", "create_app", "find_three", "serve", "server_config"]

_log = logging.getLogger(__name__)

#: Loopback only: a participant's data must not be served to the network by accident.
DEFAULT_HOST = "127.0.0.1"


def find_three(explicit: str | Path | None = None) -> Path | None:
    """The ``three/build`` folder of an ``npm ci`` (holding ``three.module.js``), or None.

    Looked for in ``explicit``, ``$TELEOSAND_THREE_DIR``, ``./node_modules/three`` and the
    ``node_modules/three`` of the source checkout this module lives in.
    """
    here = Path(__file__).resolve()
    candidates = [Path(explicit)] if explicit is not None else []
    if os.environ.get("TELEOSAND_THREE_DIR"):
        candidates.append(Path(os.environ["TELEOSAND_THREE_DIR"]))
    candidates.append(Path.cwd() / "node_modules" / "three")
    candidates += [p / "node_modules" / "three" for p in here.parents]
    for c in candidates:
        for build in (c, c / "build"):
            if (build / "three.module.js").is_file():
                return build
    return None


#: New websocket connections one address may open in :data:`FLOOD_WINDOW`; more are refused.
FLOOD_LIMIT = 30
#: The window of :data:`FLOOD_LIMIT`, s.
FLOOD_WINDOW = 10.0
#: Open websocket connections at once, from everyone; more are refused.
MAX_CONNECTIONS = 64
#: The header that carries the experimenter's key on the experimenter's requests.
KEY_HEADER = "X-Experimenter-Key"


@dataclass
class _Unsaved:
    """A finished trial the database refused, kept here until the experimenter saves it."""

    participant_id: int
    number: int
    record: TrialRecord
    error: str
    spilled: Path | None


@dataclass
class _State:
    storage: Storage
    protocol: Protocol
    key: str
    origins: frozenset[str] | None
    spill_dir: Path | None
    active: dict[str, _Connection] = field(default_factory=dict)
    unsaved: dict[str, _Unsaved] = field(default_factory=dict)
    opened: dict[str, deque[float]] = field(default_factory=dict)

    def flooding(self, address: str, now: float) -> bool:
        """Whether ``address`` opened too many connections lately (and note this one)."""
        times = self.opened.setdefault(address, deque())
        while times and times[0] < now - FLOOD_WINDOW:
            times.popleft()
        times.append(now)
        if len(self.opened) > 10_000:  # forget idle addresses
            for a in [a for a, t in self.opened.items() if not t]:
                del self.opened[a]
        return len(times) > FLOOD_LIMIT or len(self.active) >= MAX_CONNECTIONS


def origin_allowed(origin: str | None, host: str | None, allowed: frozenset[str] | None) -> bool:
    """Whether a websocket from a page of ``origin`` may connect.

    A browser always sends its page's origin; without one the client is not a web page
    (nothing a site can make a browser do). ``allowed`` None means the server's own origin
    only: the page's host, port included, is the ``Host`` it asked.

    Examples
    --------
    >>> origin_allowed("http://127.0.0.1:8000", "127.0.0.1:8000", None)
    True
    >>> origin_allowed("http://evil.example", "127.0.0.1:8000", None)
    False
    >>> origin_allowed("https://lab.example", "10.0.0.2:8000", frozenset({"https://lab.example"}))
    True
    """
    if origin is None:
        return True
    if allowed is not None:
        return origin in allowed
    if host is None:
        return False
    return origin in (f"http://{host}", f"https://{host}")


def _spill(folder: Path, number: int, record: TrialRecord) -> Path:
    """Write a trial the database refused as gzip'd JSON in ``folder`` (another disk)."""
    folder.mkdir(parents=True, exist_ok=True)
    fields = {f.name: getattr(record, f.name) for f in dataclasses.fields(record)}
    fields["frames"] = [list(_json_row(f)) for f in record.frames]
    d = record.depth
    fields["depth"] = {"x0": d.x0, "y0": d.y0, "spacing": d.spacing, "m": d.depth.tolist()}
    path = (
        folder / f"participant-{number}-{record.kind}-{record.position}-{int(time.time())}.json.gz"
    )
    with gzip.open(path, "wt", encoding="utf-8") as fh:
        json.dump(fields, fh)
    return path


def _json_row(frame: tuple[Any, ...]) -> tuple[Any, ...]:
    return tuple(
        None if isinstance(v, float) and math.isnan(v) else (v.item() if hasattr(v, "item") else v)
        for v in frame
    )


_warmed: set[str] = set()


def _warm_up_once(protocol: Protocol) -> float:
    """Warm up for ``protocol`` unless this process has done so already; the time, s."""
    if protocol.fingerprint in _warmed:
        return 0.0
    took = warm_up_protocol(protocol)
    _warmed.add(protocol.fingerprint)
    return took


def _static_dir() -> Path:
    return Path(str(resources.files(__package__).joinpath("static")))


def create_app(
    db: str | Path,
    protocol: Protocol,
    *,
    three_dir: str | Path | None = None,
    experimenter_key: str | None = None,
    allowed_origins: Iterable[str] | None = None,
    spill_dir: str | Path | None = None,
    announce: Callable[[str], None] | None = None,
) -> FastAPI:
    """The application: the page, its modules, three.js, the session websocket and the
    experimenter's page and requests.

    Parameters
    ----------
    db : str or Path
        The experiment's SQLite file (created if missing).
    protocol : Protocol
    three_dir : str or Path, optional
        three.js's package or build folder; found by :func:`find_three` if not given.
    experimenter_key : str, optional
        The secret of the experimenter's page (``/experimenter#key=...``) and requests; a
        fresh random one if not given (``app.state.experimenter_key``).
    allowed_origins : iterable of str, optional
        The page origins (``https://host:port``) whose websockets are accepted; the
        server's own origin only if not given.
    spill_dir : str or Path, optional
        Where a trial the database refuses (a full disk) is also written, as gzip'd JSON;
        it is kept in memory in any case until the experimenter saves it.
    announce : callable, optional
        Called with a line of text once the server has warmed up, before it listens.

    Notes
    -----
    Before the server listens, its start-up runs a throwaway station of every condition of
    the protocol (:func:`~teleosand.experiments.session.warm_up_protocol`), so that the
    removal law's and the simulator's kernels are compiled then and not at a participant's
    first contact, which would stop the trial's clock for seconds. The time it took is
    ``app.state.warm_up_time`` (s) and in ``/api/info``.
    """
    three = find_three(three_dir)
    key = experimenter_key or secrets.token_urlsafe(24)
    origins = None if allowed_origins is None else frozenset(allowed_origins)
    spill = None if spill_dir is None else Path(spill_dir)

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        storage = Storage(db)
        storage.register_protocol(protocol)
        app.state.warm_up_time = await asyncio.to_thread(_warm_up_once, protocol)
        if announce is not None:
            announce(f"warmed up in {app.state.warm_up_time:.1f} s: no trial waits for compiling")
        app.state.teleosand = _State(storage, protocol, key, origins, spill)
        try:
            yield
        finally:
            for conn in list(app.state.teleosand.active.values()):
                conn.abandon()
            storage.close()

    app = FastAPI(
        title="teleosand virtual environment",
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
        openapi_url=None,
    )
    app.state.experimenter_key = key
    static = _static_dir()

    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(static / "index.html", media_type="text/html")

    @app.get("/experimenter", include_in_schema=False)
    async def experimenter_page() -> FileResponse:
        return FileResponse(static / "experimenter.html", media_type="text/html")

    @app.get("/favicon.ico", include_in_schema=False)
    async def favicon() -> PlainTextResponse:
        return PlainTextResponse("", status_code=204)

    @app.get("/api/info")
    async def info() -> JSONResponse:
        return JSONResponse(
            {
                "protocol": protocol.name,
                "fingerprint": protocol.fingerprint,
                "three": three is not None,
                "warm_up_s": getattr(app.state, "warm_up_time", None),
            }
        )

    _add_experimenter_routes(app)
    app.mount("/static", StaticFiles(directory=static), name="static")
    if three is not None:
        app.mount("/vendor/three", StaticFiles(directory=three), name="three")
    else:

        @app.get("/vendor/three/{path:path}", include_in_schema=False)
        async def no_three(path: str) -> PlainTextResponse:
            return PlainTextResponse(
                "three.js is not installed: run `npm ci` in the teleosand checkout "
                "(or pass --three-dir)",
                status_code=503,
            )

    @app.websocket("/ws")
    async def ws(websocket: WebSocket) -> None:
        st: _State = websocket.app.state.teleosand
        origin = websocket.headers.get("origin")
        if not origin_allowed(origin, websocket.headers.get("host"), st.origins):
            _log.warning("websocket from origin %r refused", origin)
            await websocket.close(code=4003)  # before accepting: the handshake gets a 403
            return
        address = websocket.client.host if websocket.client else ""
        if st.flooding(address, time.monotonic()):
            _log.warning("websocket from %s refused: too many connections", address)
            await websocket.close(code=1013)
            return
        await _Connection(websocket, st).run()

    return app


# -- the experimenter ---------------------------------------------------------------------


def _experimenter_state(request: Request) -> _State:
    st: _State = request.app.state.teleosand
    given = request.headers.get(KEY_HEADER, "")
    if not secrets.compare_digest(given.encode(), st.key.encode()):
        raise HTTPException(status_code=403, detail="the experimenter's key is needed")
    return st


def _participant_row(st: _State, p: ParticipantRecord) -> dict[str, Any]:
    trials = st.storage.trials(p.id)
    conn = st.active.get(p.token)
    names = [f"{c.part} / {c.method}" for c in (st.protocol.conditions[i] for i in p.order)]
    return {
        "number": p.number,
        "label": p.label,
        "order": names,
        "status": p.status,
        "trials": sum(t.kind == "trial" for t in trials),
        "of": len(p.order),
        "attempts": len(st.storage.attempts(p.id)),
        "connected": conn is not None,
        "phase": conn.session.phase if conn is not None and conn.session else None,
        "paused": conn is not None and conn.paused,
        "unsaved": p.token in st.unsaved,
        "link": f"/?resume={p.token}",
        "simulated": p.simulated,
    }


def _add_experimenter_routes(app: FastAPI) -> None:
    """The experimenter's requests: each needs the key in :data:`KEY_HEADER` (which a page
    of another site cannot send, not being allowed to read or set it)."""

    @app.get("/api/experimenter/state")
    async def state(request: Request) -> JSONResponse:
        st = _experimenter_state(request)
        rows = [_participant_row(st, p) for p in st.storage.participants()]
        unsaved = [
            {"number": u.number, "trial": f"{u.record.kind} {u.record.position + 1}",
             "error": u.error, "spilled": None if u.spilled is None else str(u.spilled)}
            for u in st.unsaved.values()
        ]  # fmt: skip
        return JSONResponse(
            {
                "protocol": st.protocol.name,
                "conditions": [f"{c.part} / {c.method}" for c in st.protocol.conditions],
                "participants": rows,
                "withdrawn": st.storage.withdrawn_numbers(),
                "unsaved": unsaved,
            }
        )

    @app.post("/api/experimenter/participants")
    async def add(request: Request) -> JSONResponse:
        st = _experimenter_state(request)
        body = await _json_body(request)
        label = body.get("label")
        if label is not None and (not isinstance(label, str) or not 1 <= len(label.strip()) <= 64):
            raise HTTPException(status_code=422, detail="Participant ID: 1 to 64 characters")
        try:
            record = st.storage.create_participant(
                st.protocol, label=None if label is None else label.strip()
            )
        except SessionError as err:
            raise HTTPException(status_code=409, detail=str(err)) from None
        except StorageError as err:
            raise HTTPException(status_code=503, detail=str(err)) from None
        return JSONResponse(_participant_row(st, record), status_code=201)

    @app.post("/api/experimenter/participants/{number}/{action}")
    async def act(request: Request, number: int, action: str) -> JSONResponse:
        st = _experimenter_state(request)
        record = st.storage.participant_by_number(number)
        if record is None:
            raise HTTPException(status_code=404, detail=f"no participant {number}")
        conn = st.active.get(record.token)
        if action in ("pause", "resume", "abort"):
            if conn is None:
                raise HTTPException(
                    status_code=409, detail=f"participant {number} is not connected"
                )
            done = await getattr(conn, action)()
            if not done:
                raise HTTPException(status_code=409, detail=f"nothing to {action}")
        elif action == "withdraw":
            if conn is not None:
                await conn.withdrawn()
            u = st.unsaved.pop(record.token, None)
            if u is not None and u.spilled is not None:
                u.spilled.unlink(missing_ok=True)
            try:
                deleted = st.storage.withdraw(number)
            except StorageError as err:
                raise HTTPException(status_code=503, detail=str(err)) from None
            return JSONResponse({"withdrawn": number, "trials_deleted": deleted})
        else:
            raise HTTPException(status_code=404, detail=f"no action {action!r}")
        return JSONResponse(_participant_row(st, record))

    @app.post("/api/experimenter/save-again")
    async def save_again(request: Request) -> JSONResponse:
        st = _experimenter_state(request)
        saved, failed = [], []
        for token, u in list(st.unsaved.items()):
            try:
                trial_id = await asyncio.to_thread(
                    st.storage.save_trial, u.participant_id, u.record
                )
            except StorageError as err:
                u.error = str(err)
                failed.append({"number": u.number, "error": u.error})
                continue
            del st.unsaved[token]
            if u.spilled is not None:
                u.spilled.unlink(missing_ok=True)
            saved.append({"number": u.number, "trial_id": trial_id})
            conn = st.active.get(token)
            if conn is not None:
                await conn.saved_later(u.record, trial_id)
            else:
                with contextlib.suppress(StorageError):
                    st.storage.record_attempt(
                        Attempt(u.participant_id, u.record.kind, u.record.position,
                                u.record.started_at, u.record.ended_at, "saved", trial_id)
                    )  # fmt: skip
        return JSONResponse({"saved": saved, "failed": failed})


async def _json_body(request: Request) -> dict[str, Any]:
    raw = await request.body()
    if len(raw) > MAX_MESSAGE_BYTES:
        raise HTTPException(status_code=413, detail="body too large")
    try:
        body = json.loads(raw or b"{}", parse_int=lambda t: int(t[:20]))
    except ValueError:
        raise HTTPException(status_code=422, detail="a JSON object is expected") from None
    if not isinstance(body, dict):
        raise HTTPException(status_code=422, detail="a JSON object is expected")
    return body


class _Connection:
    """One page: its websocket, its session, and the ticking of a running trial."""

    def __init__(self, websocket: WebSocket, state: _State) -> None:
        self.ws = websocket
        self.state = state
        self.session: ParticipantSession | None = None
        self.display: TrialDisplay | None = None
        self._ticker: asyncio.Task[None] | None = None
        self._saving = False
        self._closed = False
        self.paused = False
        self._unpaused = asyncio.Event()
        self._unpaused.set()
        self._feeds: _Connection | None = None  # the page this input channel feeds

    async def send(self, payload: dict[str, Any]) -> None:
        if not self._closed:
            try:
                await self.ws.send_json(payload)
            except (WebSocketDisconnect, RuntimeError):
                self._closed = True

    async def error(self, code: str, message: str) -> None:
        await self.send({"type": "error", "code": code, "message": message[:300]})

    async def run(self) -> None:
        await self.ws.accept()
        try:
            while True:
                msg = await self.ws.receive()
                if msg["type"] == "websocket.disconnect":
                    break
                text = msg.get("text")
                if text is None:
                    await self.error("invalid-message", "message: binary frames are not accepted")
                    continue
                await self.handle(text)
        except WebSocketDisconnect:
            pass
        finally:
            self._closed = True
            self.abandon()

    def abandon(self, outcome: str = "abandoned") -> None:
        """The page is gone: stop ticking, drop the trial in progress, free the token."""
        if self._ticker is not None:
            self._ticker.cancel()
            self._ticker = None
        if self.session is not None:
            if not self._saving:
                try:
                    self.session.abandon(outcome)
                except StorageError as err:  # the attempt's log line is all that is lost
                    _log.error("attempt not logged: %s", err)
                    self.session.set_aside()
            if self.state.active.get(self.session.token) is self:
                del self.state.active[self.session.token]

    @property
    def session_number(self) -> int | None:
        return None if self.session is None else self.session.number

    @property
    def waiting(self) -> str | None:
        """Why the page waits for the experimenter (a notice's reason), or None."""
        if self.session is not None and self.session.token in self.state.unsaved:
            return "not-saved"
        return "paused" if self.paused else None

    async def handle(self, text: str) -> None:
        if len(text) > MAX_MESSAGE_BYTES:
            await self.error("too-large", f"message: longer than {MAX_MESSAGE_BYTES} bytes")
            return
        try:
            msg = parse_client_message(text)
        except MessageError as err:
            await self.error("invalid-message", str(err))
            return
        try:
            await self.dispatch(msg)
        except InvalidInputError as err:  # a step the session refuses, a bad answer, ...
            await self.error("not-allowed", str(err))
        except EnvironmentProblemError as err:  # the database refused a write, ...
            _log.error("message %s failed: %s", msg.type, err)
            await self.error("server-problem", str(err))
        except Exception:  # a bug must not end the participant's session: log it, go on
            _log.exception("message %s failed", msg.type)
            await self.error("internal-error", f"{msg.type}: the server failed; see its log")

    async def dispatch(self, msg: Hello | Consent | Next | Input | Finish | Answers) -> None:
        if isinstance(msg, Hello):
            await self.hello(msg)
            return
        if self._feeds is not None:
            await self.feed(msg)
            return
        s = self.session
        if s is None:
            raise SessionError("request", msg.type, "sent after 'hello'")
        if isinstance(msg, Input):
            if s.running and not s.trial_over and not self._saving and not self.paused:
                s.set_input(msg.stick, msg.target_x, msg.trigger)
            return  # inputs between trials are expected and ignored
        if self.waiting is not None:
            raise SessionError("request", msg.type, f"sent while {self.waiting}")
        if self._saving:
            raise SessionError("request", msg.type, "sent after the trial is saved")
        if isinstance(msg, Consent):
            s.consent(msg.agree)
        elif isinstance(msg, Next):
            s.advance()
            if s.running:
                await self.start_ticking()
        elif isinstance(msg, Finish):
            s.finish()
            return  # the ticker sees the end and saves
        elif isinstance(msg, Answers):
            answers: dict[tuple[str, str], int] = {}
            for a in msg.answers:
                answers[(a.comparison, a.statement)] = a.value
            s.submit_questionnaire(answers, msg.comment)
        await self.send({"type": "view", **step_view(s)})

    async def start_ticking(self) -> None:
        assert self.session is not None
        self.display = TrialDisplay(self.session)
        await self.send({"type": "trial", **self.display.setup()})
        self._ticker = asyncio.create_task(self.tick_trial(self.display))

    async def feed(self, msg: Consent | Next | Input | Finish | Answers) -> None:
        """An input channel's message: an input goes to its page while that page holds the
        session; anything else is refused."""
        page = self._feeds
        assert page is not None
        if not isinstance(msg, Input):
            raise SessionError("request", msg.type, "sent on the page's websocket")
        if page.session is None or self.state.active.get(page.session.token) is not page:
            await self.error("taken-over", "the page this input channel fed has gone")
            self._closed = True
            with contextlib.suppress(Exception):
                await self.ws.close(code=4001)
            return
        await page.dispatch(msg)

    async def hello(self, msg: Hello) -> None:
        if self.session is not None or self._feeds is not None:
            raise SessionError("request", "hello", "sent once per connection")
        st = self.state
        if msg.channel == "input":
            page = st.active.get(msg.token or "")
            if page is None:
                await self.error("unknown-session", "no page has this session open")
                return
            self._feeds = page
            await self.send({"type": "input-channel", "participant": page.session_number})
            return
        if msg.token is None:
            await self.error(
                "no-participant",
                "a session starts from the link the experimenter gives you; ask them for it",
            )
            return
        try:
            s = ParticipantSession.resume(st.storage, st.protocol, msg.token)
        except SessionError as err:
            await self.error("unknown-session", str(err))
            return
        other = st.active.get(s.token)
        if other is not None:  # the newest page wins; the old one's trial is dropped
            other.abandon()
            await other.error("taken-over", "this session continues in another page")
            with contextlib.suppress(Exception):
                await other.ws.close(code=4001)
            # Resumed again after the drop, which logs the attempt: the step is that test's.
            s = ParticipantSession.resume(st.storage, st.protocol, msg.token)
        st.active[s.token] = self
        self.session = s
        await self.send({"type": "session", "token": s.token, "participant": s.number})
        await self.send_view()

    async def send_view(self) -> None:
        assert self.session is not None
        why = self.waiting
        view = notice_view(why) if why is not None else step_view(self.session)
        await self.send({"type": "view", **view})

    # -- the experimenter's actions ----------------------------------------------------

    async def pause(self) -> bool:
        """Stop the session where it is (a running trial's clock too); the page says so."""
        if self.paused:
            return False
        self.paused = True
        self._unpaused.clear()
        await self.send_view()
        return True

    async def resume(self) -> bool:
        """Go on from where :meth:`pause` stopped."""
        if not self.paused:
            return False
        self.paused = False
        s = self.session
        assert s is not None
        if s.running and self.display is not None:  # the page draws the trial again
            await self.send({"type": "trial", **self.display.setup()})
        await self.send_view()
        self._unpaused.set()
        return True

    async def abort(self) -> bool:
        """Drop the running trial (logged as aborted); the page is back at its start."""
        s = self.session
        if s is None or not s.running or self._saving:
            return False
        if self._ticker is not None:
            self._ticker.cancel()
            self._ticker = None
        try:
            s.abandon("aborted")
        except StorageError as err:
            _log.error("attempt not logged: %s", err)
            s.set_aside()
        self.paused = False
        self._unpaused.set()
        await self.error("aborted", "the experimenter stopped this test; it starts again")
        await self.send_view()
        return True

    async def withdrawn(self) -> None:
        """The participant is withdrawn: drop everything, say so, close the page."""
        if self._ticker is not None:
            self._ticker.cancel()
            self._ticker = None
        if self.session is not None:
            self.session.set_aside()
        await self.send({"type": "view", **notice_view("withdrawn")})
        self.abandon()
        self._closed = True
        with contextlib.suppress(Exception):
            await self.ws.close(code=4002)

    async def saved_later(self, record: TrialRecord, trial_id: int) -> None:
        """The experimenter saved this page's kept trial: move on."""
        s = self.session
        assert s is not None
        with contextlib.suppress(StorageError):
            s.trial_stored(record, trial_id)
        await self.send({"type": "saved", "trial_id": trial_id})
        await self.send_view()

    # -- the running trial -------------------------------------------------------------

    async def tick_trial(self, display: TrialDisplay) -> None:
        """Tick the running trial on the server's clock; save it when it ends."""
        s = self.session
        assert s is not None
        loop = asyncio.get_running_loop()
        period = 1.0 / (s.protocol.frame_rate * s.protocol.time_scale)
        deadline = loop.time()
        k = 0
        try:
            while not s.trial_over:
                if self.paused:
                    await self._unpaused.wait()
                    deadline = loop.time()
                s.tick()
                await self.send(display.frame(k))
                k += 1
                deadline += period
                delay = deadline - loop.time()
                if delay < -10.0 * period:  # far behind (a stalled machine): do not race
                    deadline = loop.time()
                await asyncio.sleep(max(delay, 0.0))
            await self.save(s)
        except asyncio.CancelledError:
            raise
        except TeleosandError as err:  # a session out of step
            _log.error("trial not saved: %s", err)
            await self.error("not-saved", str(err))
        except Exception:
            _log.exception("the trial failed")
            await self.error("not-saved", "the server failed; see its log")
        finally:
            if self._ticker is asyncio.current_task():
                self._ticker = None

    async def save(self, s: ParticipantSession) -> None:
        """Store the ended trial; if the database refuses, keep it and tell everyone."""
        record = s.ended_trial()
        self._saving = True
        try:
            trial_id = await asyncio.to_thread(s.storage.save_trial, s.record.id, record)
        except StorageError as err:
            self._saving = False
            await self.keep(s, record, err)
            return
        self._saving = False
        try:
            s.trial_stored(record, trial_id)
        except StorageError as err:  # stored; only the attempt's log line is lost
            _log.error("attempt not logged: %s", err)
        await self.send({"type": "saved", "trial_id": trial_id})
        await self.send_view()

    async def keep(self, s: ParticipantSession, record: TrialRecord, err: StorageError) -> None:
        st = self.state
        spilled = None
        if st.spill_dir is not None:
            try:
                spilled = await asyncio.to_thread(_spill, st.spill_dir, s.number, record)
            except OSError as spill_err:
                _log.error("trial not written to %s either: %s", st.spill_dir, spill_err)
        st.unsaved[s.token] = _Unsaved(s.record.id, s.number, record, str(err), spilled)
        s.set_aside()
        _log.error(
            "participant %d's %s %d not saved, kept in memory%s: %s",
            s.number,
            record.kind,
            record.position,
            f" and in {spilled}" if spilled else "",
            err,
        )
        await self.error(
            "not-saved",
            "the database could not store this test; it is kept, and the experimenter "
            "has been told",
        )
        await self.send_view()


def server_config(
    app: FastAPI, *, host: str = DEFAULT_HOST, port: int = 8000, log_level: str = "info"
) -> Any:
    """The ``uvicorn.Config`` that :func:`serve` runs (tests run it in a thread)."""
    import uvicorn

    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise InvalidParameterError("port", port, "a whole number 0..65535")
    return uvicorn.Config(
        app,
        host=host,
        port=port,
        log_level=log_level,
        ws="websockets-sansio",
        ws_max_size=4 * MAX_MESSAGE_BYTES,  # larger frames close the socket (code 1009)
        lifespan="on",
    )


def serve(
    db: str | Path,
    protocol: Protocol,
    *,
    host: str = DEFAULT_HOST,
    port: int = 8000,
    three_dir: str | Path | None = None,
    log_level: str = "info",
    experimenter_key: str | None = None,
    allowed_origins: Iterable[str] | None = None,
    spill_dir: str | Path | None = None,
    announce: Callable[[str], None] | None = None,
) -> None:
    """Run the server until interrupted (uvicorn with websockets); see :func:`create_app`."""
    import uvicorn

    app = create_app(
        db,
        protocol,
        three_dir=three_dir,
        experimenter_key=experimenter_key,
        allowed_origins=allowed_origins,
        spill_dir=spill_dir,
        announce=announce,
    )
    uvicorn.Server(server_config(app, host=host, port=port, log_level=log_level)).run()
