"""A real uvicorn server on 127.0.0.1 and a free port, in a thread of the test process."""

from __future__ import annotations

import contextlib
import json
import socket
import threading
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import uvicorn

from teleosand.experiments.protocol import Protocol
from teleosand.virtual.server import KEY_HEADER, create_app, server_config

#: The experimenter's key of every test server.
KEY = "experimenter-key-of-the-tests"


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on (just now)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextlib.contextmanager
def live_server(
    db: Path,
    protocol: Protocol,
    three_dir: Path | None = None,
    port: int | None = None,
    **options: Any,
) -> Iterator[str]:
    """Serve the app until the block ends (on ``port``, else a free one); yields its base URL
    (``options``: create_app's)."""
    port = free_port() if port is None else port
    app = create_app(db, protocol, three_dir=three_dir, experimenter_key=KEY, **options)
    server = uvicorn.Server(server_config(app, port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, name="uvicorn", daemon=True)
    thread.start()
    deadline = time.monotonic() + 30.0
    while not server.started:
        if not thread.is_alive() or time.monotonic() > deadline:
            raise RuntimeError("the server did not start")
        time.sleep(0.02)
    try:
        yield f"http://127.0.0.1:{port}"
    finally:
        server.should_exit = True
        thread.join(timeout=15)


def experimenter(
    url: str, path: str, body: dict[str, Any] | None = None, key: str = KEY
) -> tuple[int, Any]:
    """An experimenter's request (POST with ``body``, else GET): status and JSON reply."""
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url + path, data=data, method="GET" if data is None else "POST")
    req.add_header(KEY_HEADER, key)
    req.add_header("Content-Type", "application/json")
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as err:
        with err:
            return err.code, json.loads(err.read() or b"null")


def add_participant(url: str, label: str | None = None) -> str:
    """Create a participant as the experimenter does; their resume token."""
    status, row = experimenter(url, "/api/experimenter/participants", {"label": label})
    assert status == 201, row
    return str(row["link"].split("=", 1)[1])
