"""Run in a fresh process: a server, the practice and the first trial through its websocket;
prints, as JSON, the numba kernels of teleosand that got a new compiled signature during them."""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path


def compiled() -> dict[str, int]:
    """Compiled signatures of every numba dispatcher in teleosand's loaded modules."""
    from numba.core.registry import CPUDispatcher

    return {
        f"{name}.{attr}": len(v.signatures)
        for name, mod in list(sys.modules.items())
        if name.startswith("teleosand")
        for attr, v in vars(mod).items()
        if isinstance(v, CPUDispatcher)
    }


def main() -> None:
    from tests.experiments.helpers import quick_protocol
    from tests.virtual import test_server as ts
    from tests.virtual.live import live_server

    with tempfile.TemporaryDirectory() as d:
        three = Path(d) / "three" / "build"
        three.mkdir(parents=True)
        (three / "three.module.js").write_text("export const REVISION = 'test';\n")
        with live_server(Path(d) / "x.sqlite", quick_protocol(time_scale=4.0), three.parent) as url:
            before = compiled()
            with ts._ws(url) as ws:
                ts._to_practice(ws, url)
                for _ in range(2):  # the practice and the first trial
                    ts._run_trial(ws)
                    ts._recv(ws)
            after = compiled()
    print(json.dumps({k: n - before.get(k, 0) for k, n in after.items() if n != before.get(k, 0)}))


if __name__ == "__main__":
    main()
