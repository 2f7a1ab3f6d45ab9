"""The real server (uvicorn on 127.0.0.1) through its websocket, and where it binds."""

from __future__ import annotations

import base64
import contextlib
import json
import os
import subprocess
import sys
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import ClientConnection, connect

from teleosand.experiments.storage import Storage
from teleosand.virtual.server import DEFAULT_HOST, find_three

from ..experiments.helpers import quick_protocol
from .live import free_port, live_server

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def three(tmp_path: Path) -> Path:
    """A stand-in three.js package (these tests do not render)."""
    d = tmp_path / "three" / "build"
    d.mkdir(parents=True)
    (d / "three.module.js").write_text("export const REVISION = 'test';\n")
    return d.parent


@pytest.fixture
def server(tmp_path: Path, three: Path) -> Iterator[tuple[str, Path]]:
    db = tmp_path / "x.sqlite"
    with live_server(db, quick_protocol(time_scale=4.0), three) as url:
        yield url, db


def _get(url: str) -> tuple[int, str]:
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as err:
        with err:
            return err.code, err.read().decode()


@contextlib.contextmanager
def _ws(url: str) -> Iterator[ClientConnection]:
    with connect(url.replace("http", "ws") + "/ws", max_size=2**22) as ws:
        yield ws


def _recv(ws: ClientConnection) -> dict[str, Any]:
    return dict(json.loads(ws.recv(timeout=10)))


def _send(ws: ClientConnection, msg: dict[str, Any]) -> None:
    ws.send(json.dumps(msg))


def _until(ws: ClientConnection, kind: str, limit: int = 5000) -> dict[str, Any]:
    for _ in range(limit):
        msg = _recv(ws)
        if msg["type"] == kind:
            return msg
    raise AssertionError(f"no {kind!r} message")


def _hello(ws: ClientConnection, token: str | None = None) -> tuple[dict, dict]:
    _send(ws, {"type": "hello", "token": token})
    return _recv(ws), _recv(ws)


def test_pages_and_modules_are_served(server: tuple[str, Path]) -> None:
    url, _ = server
    status, text = _get(url + "/")
    assert status == 200
    assert "importmap" in text
    assert "/vendor/three/" in text
    for path in ("/static/app.js", "/static/scene.js", "/static/input.js", "/static/style.css"):
        assert _get(url + path)[0] == 200, path
    assert "REVISION" in _get(url + "/vendor/three/three.module.js")[1]
    assert _get(url + "/static/../server.py")[0] == 404
    assert json.loads(_get(url + "/api/info")[1])["three"] is True


def test_without_three_the_page_says_how_to_install_it(tmp_path: Path, monkeypatch: Any) -> None:
    monkeypatch.setattr("teleosand.virtual.server.find_three", lambda explicit=None: None)
    with live_server(tmp_path / "x.sqlite", quick_protocol()) as url:
        status, text = _get(url + "/vendor/three/three.module.js")
    assert status == 503
    assert "npm ci" in text


def test_three_from_npm_is_found_in_the_checkout() -> None:
    found = find_three()
    if found is None:
        pytest.skip("node_modules/three is not installed (run `npm ci`)")
    assert (found / "three.module.js").is_file()
    assert "node_modules" in found.parts


HOSTILE = [
    "not json",
    "[]",
    '{"type": "shutdown"}',
    '{"type": "input", "seq": 1, "trigger": NaN}',
    '{"type": "input", "seq": 1, "trigger": 5}',
    '{"type": "consent", "agree": "yes", "extra": 1}',
    '{"type": "hello", "token": "\'; DROP TABLE participants; --"}',
    "{" * 30_000,
    "x" * 70_000,
]


def test_hostile_messages_get_errors_and_the_session_goes_on(server: tuple[str, Path]) -> None:
    url, db = server
    with _ws(url) as ws:
        _send(ws, {"type": "consent", "agree": True})  # before hello
        assert _recv(ws)["code"] == "not-allowed"
        session, view = _hello(ws)
        assert session["type"] == "session"
        assert view["kind"] == "consent"
        for text in HOSTILE:
            ws.send(text)
            err = _recv(ws)
            assert err["type"] == "error", text[:40]
            assert err["code"] in ("invalid-message", "too-large")
        ws.send(b"\x00\x01binary")
        assert _recv(ws)["code"] == "invalid-message"
        for out_of_turn in (
            {"type": "next"},
            {"type": "finish"},
            {"type": "answers", "answers": []},
            {"type": "hello", "token": None},
        ):
            _send(ws, out_of_turn)
            assert _recv(ws)["code"] == "not-allowed"
        _send(ws, {"type": "consent", "agree": True})  # still alive, still at consent
        assert _recv(ws)["kind"] == "instructions"
    with _ws(url) as ws:
        _send(ws, {"type": "hello", "token": "A" * 16})
        assert _recv(ws)["code"] == "unknown-session"
    with Storage(db) as store:
        assert len(store.participants()) == 1  # no message created or changed anything else


def test_an_oversized_frame_closes_only_that_socket(server: tuple[str, Path]) -> None:
    url, _ = server
    with _ws(url) as ws:
        ws.send("x" * 2**20)  # above uvicorn's frame limit: the socket is closed (1009)
        with pytest.raises(ConnectionClosed):
            ws.recv(timeout=10)
    with _ws(url) as ws:  # the server is fine
        assert _hello(ws)[0]["type"] == "session"


def _to_practice(ws: ClientConnection) -> str:
    session, _ = _hello(ws)
    _send(ws, {"type": "consent", "agree": True})
    assert _recv(ws)["kind"] == "instructions"
    _send(ws, {"type": "next"})
    assert _recv(ws)["step"] == "trial-intro"
    return str(session["token"])


def _run_trial(ws: ClientConnection, stick: float = 1.0) -> tuple[dict, list[dict], int]:
    _send(ws, {"type": "next"})
    setup = _until(ws, "trial")
    frames: list[dict[str, Any]] = []
    while True:
        _send(
            ws,
            {
                "type": "input",
                "seq": len(frames),
                "stick": stick,
                "trigger": 1.0,
                "source": "gamepad",
            },
        )
        msg = _recv(ws)
        if msg["type"] == "frame":
            frames.append(msg)
        elif msg["type"] == "saved":
            return setup, frames, int(msg["trial_id"])


def test_a_trial_through_the_websocket(server: tuple[str, Path]) -> None:
    url, db = server
    with _ws(url) as ws:
        _to_practice(ws)
        setup, frames, trial_id = _run_trial(ws)
        assert _recv(ws)["step"] == "trial-intro"  # the first trial is next
    assert setup["part"]["name"] == "flat"
    assert setup["pad_radius"] == 0.0285
    w = setup["window"]
    assert w["x_min"] == pytest.approx(-0.068)
    assert w["x_max"] == pytest.approx(0.068)
    assert [f["k"] for f in frames] == list(range(len(frames)))
    assert frames[-1]["remaining"] == 0.0
    assert max(f["x"] for f in frames) > 0.0
    assert any(f["contact"] for f in frames)
    depth = base64.b64decode(frames[-1]["depth"])
    assert len(depth) == 2 * w["nx"] * w["ny"]
    with Storage(db) as store:
        (t,) = store.trials()
        assert (t.id, t.kind, t.frames) == (trial_id, "practice", len(frames))


def test_a_closed_page_loses_only_the_trial_in_progress(server: tuple[str, Path]) -> None:
    url, db = server
    with _ws(url) as ws:
        token = _to_practice(ws)
        _run_trial(ws)
        _recv(ws)  # the first trial's introduction
        _send(ws, {"type": "next"})
        _until(ws, "trial")
        for _ in range(10):
            _until(ws, "frame")
    time.sleep(0.2)  # the server notices the closed socket
    with Storage(db) as store:
        assert [(t.kind, t.position) for t in store.trials()] == [("practice", 0)]
    with _ws(url) as ws:
        session, view = _hello(ws, token)
        assert session["token"] == token
        assert (view["step"], view["kind"], view["number"]) == ("trial-intro", "trial", 1)
        _run_trial(ws)
    with Storage(db) as store:
        assert [(t.kind, t.position) for t in store.trials()] == [("practice", 0), ("trial", 0)]


def test_a_second_page_takes_the_session_over(server: tuple[str, Path]) -> None:
    url, _ = server
    with _ws(url) as first:
        token = _to_practice(first)
        with _ws(url) as second:
            session, view = _hello(second, token)
            assert session["token"] == token
            assert view["kind"] == "instructions"  # shown again: no trial stored yet
            assert _recv(first)["code"] == "taken-over"


# -- binding: the command line's server in a subprocess -------------------------------------


def _listening(port: int) -> set[str]:
    """Local addresses (hex, as /proc/net/tcp writes them) listening on ``port``."""
    found = set()
    for name in ("tcp", "tcp6"):
        with contextlib.suppress(FileNotFoundError), open(f"/proc/net/{name}") as fh:
            for line in fh.readlines()[1:]:
                fields = line.split()
                addr, hexport = fields[1].split(":")
                if fields[3] == "0A" and int(hexport, 16) == port:  # 0A: LISTEN
                    found.add(addr)
    return found


@contextlib.contextmanager
def _cli_server(tmp_path: Path, three: Path, *extra: str) -> Iterator[int]:
    port = free_port()
    cmd = [
        sys.executable,
        "-m",
        "teleosand",
        "virtual",
        "--db",
        str(tmp_path / "s.sqlite"),
        "--port",
        str(port),
        "--three-dir",
        str(three),
        *extra,
    ]
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    with subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT) as p:
        try:
            deadline = time.monotonic() + 30.0
            while not _listening(port):
                assert p.poll() is None, p.stdout.read() if p.stdout else ""
                assert time.monotonic() < deadline, "the server did not start"
                time.sleep(0.1)
            yield port
        finally:
            p.terminate()
            p.wait(timeout=10)


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp")
def test_the_server_binds_loopback_by_default(tmp_path: Path, three: Path) -> None:
    assert DEFAULT_HOST == "127.0.0.1"
    with _cli_server(tmp_path, three) as port:
        assert _listening(port) == {"0100007F"}  # 127.0.0.1, and nothing else
        status, text = _get(f"http://127.0.0.1:{port}/api/info")
        assert status == 200
        assert json.loads(text)["three"] is True


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp")
def test_host_opens_the_server_to_other_addresses_when_asked(tmp_path: Path, three: Path) -> None:
    with _cli_server(tmp_path, three, "--host", "0.0.0.0") as port:
        assert _listening(port) == {"00000000"}
