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
A finished trial is committed in a worker thread, so that writing it does not stall other
pages' frames. A page that goes away mid-trial loses that trial only; the same token resumes
at it. A second page that resumes a token takes the session over and the first is closed.

The server binds 127.0.0.1 unless told otherwise (``--host``).
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import os
from collections.abc import AsyncIterator
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from fastapi import FastAPI, WebSocket, WebSocketDisconnect
from fastapi.responses import FileResponse, JSONResponse, PlainTextResponse
from fastapi.staticfiles import StaticFiles

from ..errors import (
    EnvironmentProblemError,
    InvalidInputError,
    InvalidParameterError,
    TeleosandError,
)
from ..experiments.protocol import Protocol
from ..experiments.session import ParticipantSession, SessionError
from ..experiments.storage import Storage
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
from .views import TrialDisplay, step_view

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


@dataclass
class _State:
    storage: Storage
    protocol: Protocol
    active: dict[str, _Connection] = field(default_factory=dict)


def _static_dir() -> Path:
    return Path(str(resources.files(__package__).joinpath("static")))


def create_app(
    db: str | Path, protocol: Protocol, *, three_dir: str | Path | None = None
) -> FastAPI:
    """The application: the page, its modules, three.js and the session websocket.

    Parameters
    ----------
    db : str or Path
        The experiment's SQLite file (created if missing).
    protocol : Protocol
    three_dir : str or Path, optional
        three.js's package or build folder; found by :func:`find_three` if not given.
    """
    three = find_three(three_dir)

    @contextlib.asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        storage = Storage(db)
        storage.register_protocol(protocol)
        app.state.teleosand = _State(storage, protocol)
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
    static = _static_dir()

    @app.get("/", include_in_schema=False)
    async def index() -> FileResponse:
        return FileResponse(static / "index.html", media_type="text/html")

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
            }
        )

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
        await _Connection(websocket, websocket.app.state.teleosand).run()

    return app


class _Connection:
    """One page: its websocket, its session, and the ticking of a running trial."""

    def __init__(self, websocket: WebSocket, state: _State) -> None:
        self.ws = websocket
        self.state = state
        self.session: ParticipantSession | None = None
        self._ticker: asyncio.Task[None] | None = None
        self._saving = False
        self._closed = False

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

    def abandon(self) -> None:
        """The page is gone: stop ticking, drop the trial in progress, free the token."""
        if self._ticker is not None:
            self._ticker.cancel()
            self._ticker = None
        if self.session is not None:
            if not self._saving:
                self.session.abandon()
            if self.state.active.get(self.session.token) is self:
                del self.state.active[self.session.token]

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
        s = self.session
        if s is None:
            raise SessionError("request", msg.type, "sent after 'hello'")
        if isinstance(msg, Input):
            if s.running and not s.trial_over and not self._saving:
                s.set_input(msg.stick, msg.target_x, msg.trigger)
            return  # inputs between trials are expected and ignored
        if self._saving:
            raise SessionError("request", msg.type, "sent after the trial is saved")
        if isinstance(msg, Consent):
            s.consent(msg.agree)
        elif isinstance(msg, Next):
            s.advance()
            if s.running:
                display = TrialDisplay(s)
                await self.send({"type": "trial", **display.setup()})
                self._ticker = asyncio.create_task(self.tick_trial(display))
        elif isinstance(msg, Finish):
            s.finish()
            return  # the ticker sees the end and saves
        elif isinstance(msg, Answers):
            answers: dict[tuple[str, str], int] = {}
            for a in msg.answers:
                answers[(a.comparison, a.statement)] = a.value
            s.submit_questionnaire(answers, msg.comment)
        await self.send({"type": "view", **step_view(s)})

    async def hello(self, msg: Hello) -> None:
        if self.session is not None:
            raise SessionError("request", "hello", "sent once per connection")
        st = self.state
        if msg.token is None:
            s = ParticipantSession.start(st.storage, st.protocol)
        else:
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
        st.active[s.token] = self
        self.session = s
        await self.send({"type": "session", "token": s.token, "participant": s.number})
        await self.send({"type": "view", **step_view(s)})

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
                s.tick()
                await self.send(display.frame(k))
                k += 1
                deadline += period
                delay = deadline - loop.time()
                if delay < -10.0 * period:  # far behind (a stalled machine): do not race
                    deadline = loop.time()
                await asyncio.sleep(max(delay, 0.0))
            self._saving = True
            try:
                trial_id = await asyncio.to_thread(s.commit_trial)
            finally:
                self._saving = False
            await self.send({"type": "saved", "trial_id": trial_id})
            await self.send({"type": "view", **step_view(s)})
        except asyncio.CancelledError:
            raise
        except TeleosandError as err:  # a refused write (storage), a session out of step
            _log.error("trial not saved: %s", err)
            await self.error("not-saved", str(err))
        except Exception:
            _log.exception("the trial failed")
            await self.error("not-saved", "the server failed; see its log")
        finally:
            if self._ticker is asyncio.current_task():
                self._ticker = None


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
) -> None:
    """Run the server until interrupted (uvicorn with websockets)."""
    import uvicorn

    app = create_app(db, protocol, three_dir=three_dir)
    uvicorn.Server(server_config(app, host=host, port=port, log_level=log_level)).run()
