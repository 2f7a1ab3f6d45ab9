"""The real server (uvicorn on 127.0.0.1) through its websocket, and where it binds."""

from __future__ import annotations

import base64
import contextlib
import io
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

from teleosand.experiments.protocol import load_builtin_protocol
from teleosand.experiments.storage import Storage
from teleosand.virtual.server import DEFAULT_HOST, find_three

from ..experiments.helpers import quick_protocol
from .live import add_participant, experimenter, free_port, live_server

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


def _hello(ws: ClientConnection, token: str) -> tuple[dict, dict]:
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
        session, view = _hello(ws, add_participant(url))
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
        assert _hello(ws, add_participant(url))[0]["type"] == "session"


def _to_practice(ws: ClientConnection, url: str) -> str:
    session, _ = _hello(ws, add_participant(url))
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
        _to_practice(ws, url)
        setup, frames, trial_id = _run_trial(ws)
        assert _recv(ws)["step"] == "trial-intro"  # the first trial is next
    assert setup["part"]["name"] == "flat"
    assert setup["pad_radius"] == 0.0285
    w = setup["window"]
    assert w["x_min"] == pytest.approx(-0.093)  # the 300 mm part less a 57 mm pad per end
    assert w["x_max"] == pytest.approx(0.093)
    assert [f["k"] for f in frames] == list(range(len(frames)))
    assert frames[-1]["remaining"] == 0.0
    assert max(f["x"] for f in frames) > 0.0
    assert any(f["contact"] for f in frames)
    depth = base64.b64decode(frames[-1]["depth"])
    assert len(depth) == 2 * w["nx"] * w["ny"]
    with Storage(db) as store:
        (t,) = store.trials()
        assert (t.id, t.kind, t.frames) == (trial_id, "practice", len(frames))


def test_a_huge_integer_gets_an_error_and_the_trial_goes_on(server: tuple[str, Path]) -> None:
    # Python refuses to parse integers of more than 4300 digits with a ValueError.
    url, db = server
    with _ws(url) as ws:
        _to_practice(ws, url)
        _send(ws, {"type": "next"})
        _until(ws, "trial")
        _until(ws, "frame")
        ws.send('{"type": "input", "seq": 1, "stick": ' + "9" * 4301 + ', "trigger": 1}')
        err = _until(ws, "error")
        assert err["code"] == "invalid-message"
        assert "digits" in err["message"]
        msg = _until(ws, "saved")  # the same trial ran on and was stored
    with Storage(db) as store:
        assert [t.id for t in store.trials()] == [msg["trial_id"]]


def test_a_closed_page_loses_only_the_trial_in_progress(server: tuple[str, Path]) -> None:
    url, db = server
    with _ws(url) as ws:
        token = _to_practice(ws, url)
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


@pytest.fixture
def long_practice(tmp_path: Path, three: Path) -> Iterator[str]:
    """A server whose practice lasts long enough (15 s) to still run when a second page
    connects on a loaded machine; closing the page ends it early."""
    protocol = quick_protocol(practice=60.0, time_scale=4.0)
    with live_server(tmp_path / "x.sqlite", protocol, three) as url:
        yield url


def test_a_second_page_during_the_practice_starts_the_practice_again(long_practice: str) -> None:
    url = long_practice
    with _ws(url) as first:
        token = _to_practice(first, url)
        _send(first, {"type": "next"})
        _until(first, "trial")
        _until(first, "frame")
        with _ws(url) as second:
            _, view = _hello(second, token)
            assert (view["step"], view["kind"]) == ("trial-intro", "practice")
    with _ws(url) as third:  # and a reload after the page closed mid-practice
        _, view = _hello(third, token)
        _send(third, {"type": "next"})
        _until(third, "frame")
    time.sleep(0.2)  # the server notices the closed socket
    with _ws(url) as fourth:
        _, view = _hello(fourth, token)
        assert (view["step"], view["kind"]) == ("trial-intro", "practice")


def test_a_second_page_takes_the_session_over(server: tuple[str, Path]) -> None:
    url, _ = server
    with _ws(url) as first:
        token = _to_practice(first, url)
        with _ws(url) as second:
            session, view = _hello(second, token)
            assert session["token"] == token
            assert view["kind"] == "instructions"  # shown again: no trial stored yet
            assert _recv(first)["code"] == "taken-over"


def test_no_kernel_is_compiled_during_the_first_trials() -> None:
    # A fresh process: the removal law's and simulator's kernels are compiled (or loaded)
    # while the server starts, not at the first contact, where the trial's clock would stop.
    env = {**os.environ, "PYTHONPATH": f"{ROOT / 'src'}{os.pathsep}{ROOT}"}
    cmd = [sys.executable, str(Path(__file__).with_name("_first_trial_compiles.py"))]
    done = subprocess.run(
        cmd, env=env, cwd=ROOT, capture_output=True, text=True, timeout=300, check=False
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1]) == {}


def test_the_server_says_how_long_it_warmed_up(server: tuple[str, Path]) -> None:
    url, _ = server
    took = json.loads(_get(url + "/api/info")[1])["warm_up_s"]
    assert isinstance(took, float)
    assert took >= 0.0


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
def _cli_server(
    tmp_path: Path, three: Path, *extra: str, port: int | None = None
) -> Iterator[subprocess.Popen[bytes]]:
    port = free_port() if port is None else port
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
            yield p
        finally:
            if p.poll() is None:
                p.terminate()
            p.wait(timeout=10)


def _port_of(p: subprocess.Popen[bytes]) -> int:
    return int(p.args[p.args.index("--port") + 1])  # type: ignore[index,union-attr]


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp")
def test_the_server_binds_loopback_by_default(tmp_path: Path, three: Path) -> None:
    assert DEFAULT_HOST == "127.0.0.1"
    with _cli_server(tmp_path, three) as p:
        port = _port_of(p)
        assert _listening(port) == {"0100007F"}  # 127.0.0.1, and nothing else
        status, text = _get(f"http://127.0.0.1:{port}/api/info")
        assert status == 200
        assert json.loads(text)["three"] is True


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp")
def test_host_opens_the_server_to_other_addresses_when_asked(tmp_path: Path, three: Path) -> None:
    with _cli_server(tmp_path, three, "--host", "0.0.0.0") as p:
        assert _listening(_port_of(p)) == {"00000000"}


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp")
def test_a_killed_server_restarts_at_once_on_its_port(tmp_path: Path, three: Path) -> None:
    # The pages reconnect to that port only; the killed server's connections linger there.
    port = free_port()
    with _cli_server(tmp_path, three, port=port) as p, _ws(f"http://127.0.0.1:{port}") as ws:
        _send(ws, {"type": "hello", "token": "x"})
        assert _recv(ws)["type"] == "error"
        p.kill()
        p.wait(timeout=10)
        with _cli_server(tmp_path, three, port=port) as again:
            assert _listening(port) == {"0100007F"}
            assert again.poll() is None
            assert _get(f"http://127.0.0.1:{port}/api/info")[0] == 200


def _printed_key(p: subprocess.Popen[bytes]) -> str:
    assert p.stdout is not None
    for _ in range(20):
        line = p.stdout.readline().decode()
        if "#key=" in line:
            return line.split("#key=", 1)[1].split()[0]
    raise AssertionError("no experimenter link printed")


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp")
def test_the_open_experimenter_page_works_after_a_restart(tmp_path: Path, three: Path) -> None:
    port = free_port()
    url = f"http://127.0.0.1:{port}"
    with _cli_server(tmp_path, three, port=port) as p:
        key = _printed_key(p)
        assert experimenter(url, "/api/experimenter/participants", {"label": "P-1"}, key)[0] == 201
        p.kill()
    with _cli_server(tmp_path, three, port=port) as p:
        assert _printed_key(p) == key
        status, state = experimenter(url, "/api/experimenter/state", key=key)
        assert status == 200
        assert [row["label"] for row in state["participants"]] == ["P-1"]
    with _cli_server(tmp_path, three, "--new-key", port=port) as p:
        fresh = _printed_key(p)
        assert fresh != key
        assert experimenter(url, "/api/experimenter/state", key=key)[0] == 403
        assert experimenter(url, "/api/experimenter/state", key=fresh)[0] == 200


@pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux's /proc/net/tcp")
def test_a_port_in_use_is_still_refused(tmp_path: Path, three: Path) -> None:
    with _cli_server(tmp_path, three) as p:
        done = _teleosand(
            "virtual",
            "--db",
            str(tmp_path / "b.sqlite"),
            "--port",
            str(_port_of(p)),
            "--three-dir",
            str(three),
        )
    assert done.returncode != 0
    assert "address is in use" in done.stderr
    assert "http://" not in done.stdout


# -- who may connect, and who creates participants ------------------------------------------


def test_a_page_of_another_site_cannot_open_the_websocket(server: tuple[str, Path]) -> None:
    from websockets.exceptions import InvalidStatus

    url, _ = server
    ws_url = url.replace("http", "ws") + "/ws"
    with (
        pytest.raises(InvalidStatus, match="403"),
        connect(ws_url, origin="http://evil.example", open_timeout=10),
    ):
        pass
    with connect(ws_url, origin=url, open_timeout=10) as ws:  # the server's own page
        assert _hello(ws, add_participant(url))[0]["type"] == "session"


def test_other_origins_are_accepted_when_allowed(tmp_path: Path, three: Path) -> None:
    from websockets.exceptions import InvalidStatus

    lab = "https://lab.example"
    with live_server(tmp_path / "x.sqlite", quick_protocol(), three, allowed_origins=[lab]) as url:
        ws_url = url.replace("http", "ws") + "/ws"
        with connect(ws_url, origin=lab, open_timeout=10) as ws:
            assert _hello(ws, add_participant(url))[0]["type"] == "session"
        with (
            pytest.raises(InvalidStatus, match="403"),
            connect(ws_url, origin=url, open_timeout=10),  # not in the list
        ):
            pass


def test_only_the_experimenter_creates_participants(server: tuple[str, Path]) -> None:
    url, db = server
    for _ in range(20):  # a page cannot: a hello without a token creates nobody
        with _ws(url) as ws:
            _send(ws, {"type": "hello", "token": None})
            assert _recv(ws)["code"] == "no-participant"
    with Storage(db) as store:
        assert store.participants() == []
    path = "/api/experimenter/participants"
    assert experimenter(url, path, {"label": "P-07"}, key="guess")[0] == 403
    assert experimenter(url, "/api/experimenter/state", key="")[0] == 403
    status, row = experimenter(url, path, {"label": "P-07"})
    assert (status, row["number"], row["label"]) == (201, 1, "P-07")
    status, reply = experimenter(url, path, {"label": "P-07"})  # one person, one ID
    assert (status, reply["detail"]) == (409, "the participant ID 'P-07' is already taken")
    status, reply = experimenter(url, path, {"label": "x" * 65})
    assert (status, reply["detail"]) == (422, "Participant ID: 1 to 64 characters")
    token = row["link"].removeprefix("/?resume=")
    with _ws(url) as ws:
        session, view = _hello(ws, token)
        assert (session["participant"], view["kind"]) == (1, "consent")
    status, state = experimenter(url, "/api/experimenter/state")
    assert [p["label"] for p in state["participants"]] == ["P-07"]
    with Storage(db) as store:
        assert [(p.number, p.label) for p in store.participants()] == [(1, "P-07")]


def test_a_flood_of_connections_is_refused(server: tuple[str, Path]) -> None:
    from websockets.exceptions import InvalidStatus

    url, _ = server
    opened, refused = 0, 0
    for _ in range(60):
        try:
            with connect(url.replace("http", "ws") + "/ws", open_timeout=10):
                opened += 1
        except InvalidStatus:
            refused += 1
    print(f"{opened} connections opened, {refused} refused")
    assert opened <= 30 < opened + refused


# -- a full disk ------------------------------------------------------------------------------


@contextlib.contextmanager
def _small_disk(folder: Path, size: str = "4m") -> Iterator[Path]:
    """A tmpfs of ``size`` mounted at ``folder`` (needs root: skips otherwise)."""
    folder.mkdir()
    done = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(folder)],
        capture_output=True,
        text=True,
        check=False,
    )
    if done.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {done.stderr.strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=False)


def _fill(folder: Path) -> Path:
    filler = folder / "filler"
    with filler.open("wb") as fh, contextlib.suppress(OSError):
        while True:
            fh.write(b"\0" * 65536)
            fh.flush()
    return filler


def test_a_full_disk_keeps_the_trial_and_the_experimenter_saves_it(
    tmp_path: Path, three: Path
) -> None:
    with _small_disk(tmp_path / "disk") as disk:
        db, spill = disk / "x.sqlite", tmp_path / "spill"
        with (
            live_server(db, quick_protocol(time_scale=4.0), three, spill_dir=spill) as url,
            _ws(url) as ws,
        ):
            _to_practice(ws, url)
            _run_trial(ws)  # the practice is stored
            assert _recv(ws)["step"] == "trial-intro"
            filler = _fill(disk)
            _send(ws, {"type": "next"})
            _until(ws, "trial")
            err = _until(ws, "error")
            print("page told:", err)
            assert err["code"] == "not-saved"
            view = _until(ws, "view")
            assert (view["step"], view["reason"]) == ("notice", "not-saved")
            _send(ws, {"type": "next"})  # the page waits; the connection is kept
            assert _recv(ws)["code"] == "not-allowed"
            status, state = experimenter(url, "/api/experimenter/state")
            print("experimenter told:", state["unsaved"])
            (kept,) = state["unsaved"]
            assert (kept["number"], kept["trial"]) == (1, "trial 1")
            assert "full" in kept["error"]
            assert len(list(spill.glob("participant-1-trial-0-*.json.gz"))) == 1
            # Still full: saving again fails, and the trial is still kept.
            assert experimenter(url, "/api/experimenter/save-again", {})[1]["failed"]
            filler.unlink()  # the experimenter frees space
            status, reply = experimenter(url, "/api/experimenter/save-again", {})
            assert status == 200
            assert reply["saved"][0]["number"] == 1, reply
            saved = _until(ws, "saved")
            view = _until(ws, "view")
            assert (view["step"], view["number"]) == ("trial-intro", 2)
            assert not list(spill.iterdir())  # saved: the spilled copy is removed
        with Storage(db) as store:
            trials = store.trials()
            assert [(t.kind, t.position) for t in trials] == [("practice", 0), ("trial", 0)]
            assert trials[1].id == saved["trial_id"]
            assert trials[1].frames == len(store.samples(trials[1].id)["t"]) > 0
            outcomes = [(a.kind, a.outcome) for a in store.attempts()]
            assert outcomes == [("practice", "saved"), ("trial", "saved")]


# -- the command line's refusals --------------------------------------------------------------


def _teleosand(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    cmd = [sys.executable, "-m", "teleosand", *args]
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60, check=False)


@pytest.mark.parametrize(
    ("db", "code"), [("/proc/no-such-folder/x.sqlite", 3), ("{tmp}", 3), ("{tmp}/ok.sqlite", 2)]
)
def test_a_bad_database_or_port_is_refused_in_one_line_before_any_url(
    tmp_path: Path, three: Path, db: str, code: int
) -> None:
    port = "70000" if code == 2 else str(free_port())
    done = _teleosand(
        "virtual", "--db", db.format(tmp=tmp_path), "--port", port, "--three-dir", str(three)
    )
    print(done.returncode, done.stdout, done.stderr)
    assert done.returncode == code
    assert "http://" not in done.stdout
    assert "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_participants_are_added_listed_and_withdrawn_on_the_command_line(tmp_path: Path) -> None:
    db = str(tmp_path / "lab.sqlite")
    added = _teleosand("participants", "add", db, "--label", "P-01", "--protocol", "ch5-virtual")
    assert added.returncode == 0, added.stderr
    assert added.stdout.startswith("participant 1 (P-01): /?resume=")
    again = _teleosand("participants", "add", db, "--label", "P-01")
    assert again.returncode == 2
    assert "the participant ID 'P-01' is already taken" in again.stderr
    listed = _teleosand("participants", "list", db)
    assert "P-01" in listed.stdout
    gone = _teleosand("participants", "withdraw", db, "--number", "1")
    assert gone.returncode == 0, gone.stderr
    assert "withdrawn: 1" in _teleosand("participants", "list", db).stdout


def test_the_participants_list_has_columns_and_the_experimenter_pages_words(
    tmp_path: Path,
) -> None:
    from teleosand.experiments.session import ParticipantSession

    db = tmp_path / "lab.sqlite"
    long_id = "a-participant-id-of-forty-characters-xyz"
    for label in ("P-01", long_id, "P-03"):
        assert _teleosand("participants", "add", str(db), "--label", label).returncode == 0
    protocol = load_builtin_protocol()
    with Storage(db) as store:
        (first,) = (p for p in store.participants() if p.label == "P-01")
        ParticipantSession.resume(store, protocol, first.token).consent(True)
        (third,) = (p for p in store.participants() if p.label == "P-03")
        ParticipantSession.resume(store, protocol, third.token).consent(False)
    lines = _teleosand("participants", "list", str(db)).stdout.splitlines()
    head, rows = lines[0], lines[1:4]
    assert head.split() == ["No.", "ID", "Status", "Order"]
    at = head.index("Status")
    assert [r[at:].split("[")[0].strip() for r in rows] == [
        "in progress",
        "not started",
        "declined",
    ]  # the words of the experimenter page (_participant_row's "status")
    assert all(r[at - 2 : at] == "  " for r in rows)  # the longest ID does not run into it
    assert long_id in rows[1]
    assert {r.index("[") for r in rows} == {head.index("Order")}


def test_the_report_of_one_participant_says_no_test_is_possible(tmp_path: Path) -> None:
    db = str(tmp_path / "one.sqlite")
    assert _teleosand("virtual", "--db", db, "--simulate", "1").returncode == 0
    done = _teleosand("analyze", db, "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    print(done.stdout)
    rows = [line.split() for line in done.stdout.splitlines() if "rms_centre" in line]
    assert rows
    for line in done.stdout.splitlines():
        if "rms_" in line or "minmax_" in line:
            assert line.endswith("n/a  n = 1: no test is possible")  # p: not 1.0000
            assert line.split()[-12] == "1"  # n
    html = (tmp_path / "out" / "report.html").read_text()
    assert "n = 1: no test is possible" in html
    assert "1.0000" not in html


def test_the_neutral_likert_answer_shows_on_white() -> None:
    from teleosand.experiments.report import _diverging

    for points in (5, 7):
        colours = _diverging(points)
        neutral = colours[points // 2]
        assert max(1.0 - c for c in neutral[:3]) > 0.2  # the legend's white background
        assert len(set(colours)) == points


def test_24_participants_made_by_the_experimenter_get_balanced_orders(
    server: tuple[str, Path],
) -> None:
    url, _ = server
    for k in range(24):
        assert experimenter(url, "/api/experimenter/participants", {"label": f"P-{k + 1:02d}"})[0]
    _, state = experimenter(url, "/api/experimenter/state")
    orders = [tuple(p["order"]) for p in state["participants"]]
    names = sorted(state["conditions"])
    print("participant  order")
    for p in state["participants"]:
        print(f"{p['number']:>3} {p['label']}  " + "  ".join(p["order"]))
    position = {(c, k): sum(o[k] == c for o in orders) for c in names for k in range(4)}
    follows = {
        (a, b): sum(o[k] == a and o[k + 1] == b for o in orders for k in range(3))
        for a in names
        for b in names
        if a != b
    }
    depth_first = {
        comp: sum(next(c for c in o if c.startswith(comp + " /")).endswith("depth") for o in orders)
        for comp in ("flat", "variable")
    }
    print("each condition at each position:", sorted(set(position.values())))
    print("each condition right after each other:", sorted(set(follows.values())))
    print("depth control first of its pair, per part:", depth_first, "of 24")
    assert set(position.values()) == {6}
    assert set(follows.values()) == {6}
    assert depth_first == {"flat": 12, "variable": 12}


# -- the export, withdrawal, pause and abort --------------------------------------------------


def _export(db: Path, out: Path) -> dict[str, str]:
    done = _teleosand("export", str(db), "--out", str(out))
    assert done.returncode == 0, done.stderr
    return {p.name: p.read_text(encoding="utf-8") for p in out.glob("*.csv")}


def test_the_export_names_participants_and_conditions_and_no_tokens(
    server: tuple[str, Path], tmp_path: Path
) -> None:
    import csv
    import datetime

    url, db = server
    tokens = []
    for label in ("P-01", "P-02"):
        tokens.append(add_participant(url, label))
        with _ws(url) as ws:
            _hello(ws, tokens[-1])
            _send(ws, {"type": "consent", "agree": True})
            _recv(ws)
            _send(ws, {"type": "next"})
            _recv(ws)
            _run_trial(ws)  # the practice
    files = _export(db, tmp_path / "csv")
    print("samples.csv:\n" + "\n".join(files["samples.csv"].splitlines()[:3]))
    print("trials.csv:\n" + "\n".join(files["trials.csv"].splitlines()[:2])[:400])
    for text in files.values():
        assert not any(t in text for t in tokens)
    samples = list(csv.DictReader(io.StringIO(files["samples.csv"])))
    assert {"participant", "participant_id", "kind", "test", "part", "method"} <= set(samples[0])
    assert {r["participant_id"] for r in samples} == {"P-01", "P-02"}
    assert {(r["kind"], r["part"], r["method"]) for r in samples} == {("practice", "flat", "force")}
    trial = next(csv.DictReader(io.StringIO(files["trials.csv"])))
    started = datetime.datetime.fromisoformat(trial["started_at"])
    assert started.tzinfo is not None
    assert abs((datetime.datetime.now(datetime.UTC) - started).total_seconds()) < 600
    # Withdrawn: nothing of P-01 is left anywhere, in the database or in an export.
    status, reply = experimenter(url, "/api/experimenter/participants/1/withdraw", {})
    assert (status, reply["trials_deleted"]) == (200, 1)
    files = _export(db, tmp_path / "after")
    for name, text in files.items():
        assert "P-01" not in text, name
        assert tokens[0] not in text, name
    assert "P-02" in files["samples.csv"]
    assert files["withdrawals.csv"].splitlines()[1].startswith("1,")
    with Storage(db) as store:
        assert [p.label for p in store.participants()] == ["P-02"]


def test_pause_abort_and_the_attempts_logged(server: tuple[str, Path]) -> None:
    url, db = server
    with _ws(url) as ws:
        token = _to_practice(ws, url)
        _send(ws, {"type": "next"})
        _until(ws, "trial")
        _until(ws, "frame")
        status, _ = experimenter(url, "/api/experimenter/participants/1/pause", {})
        assert status == 200
        view = _until(ws, "view")
        assert (view["step"], view["reason"]) == ("notice", "paused")
        assert experimenter(url, "/api/experimenter/participants/1/resume", {})[0] == 200
        assert _until(ws, "trial")["type"] == "trial"  # the page draws the trial again
        _until(ws, "frame")
        assert experimenter(url, "/api/experimenter/participants/1/abort", {})[0] == 200
        assert _until(ws, "error")["code"] == "aborted"
        view = _until(ws, "view")
        assert (view["step"], view["kind"]) == ("trial-intro", "practice")
        _, frames, _ = _run_trial(ws)  # started again, and saved
    with Storage(db) as store:
        outcomes = [(a.kind, a.position, a.outcome) for a in store.attempts()]
        (who,) = store.participants()
    assert who.token == token
    assert outcomes == [("practice", 0, "aborted"), ("practice", 0, "saved")]
    assert frames


def test_the_input_channel_feeds_only_the_page_that_holds_the_session(
    server: tuple[str, Path],
) -> None:
    url, _ = server
    token = add_participant(url)
    with _ws(url) as lone:  # no page has the session open: refused
        _send(lone, {"type": "hello", "token": token, "channel": "input"})
        assert _recv(lone)["code"] == "unknown-session"
    with _ws(url) as page, _ws(url) as feed:
        _hello(page, token)
        _send(page, {"type": "consent", "agree": True})
        view = _recv(page)
        while view.get("step") != "trial-intro":
            _send(page, {"type": "next"})
            view = _recv(page)
        _send(feed, {"type": "hello", "token": token, "channel": "input"})
        assert _recv(feed)["type"] == "input-channel"
        _send(feed, {"type": "next"})  # the channel carries inputs only
        assert _recv(feed)["code"] == "not-allowed"
        _send(page, {"type": "next"})
        _until(page, "trial")
        for seq in range(3):
            _send(feed, {"type": "input", "seq": seq, "stick": 0.5, "trigger": 1.0,
                         "source": "gamepad"})  # fmt: skip
        frame = _until(page, "frame")
        for _ in range(60):
            frame = _until(page, "frame")
            if frame["v"] > 0.0:
                break
        assert frame["v"] > 0.0  # the channel's input drives the page's trial
        with _ws(url) as other:  # taken over: the old channel feeds nobody
            _hello(other, token)
            _send(feed, {"type": "input", "seq": 9, "trigger": 0.0})
            assert _until(feed, "error")["code"] == "taken-over"
