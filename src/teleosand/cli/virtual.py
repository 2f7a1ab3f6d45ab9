"""The ``virtual``, ``export`` and ``analyze`` commands: operator experiments in the browser.

The experiment itself (protocol, sessions, storage, analysis) is :mod:`teleosand.experiments`;
the page and its server are :mod:`teleosand.virtual`.
"""

from __future__ import annotations

import argparse
import socket
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import AddressInUseError, EnvironmentProblemError, InvalidParameterError
from ._options import command

if TYPE_CHECKING:
    from ..experiments.protocol import Protocol

__all__ = ["add_parsers"]


def _protocol(name: str | None) -> Protocol:
    from ..experiments.protocol import builtin_protocol_names, load_builtin_protocol, load_protocol

    if name is None:
        return load_builtin_protocol()
    if Path(name).exists():
        return load_protocol(name)
    if name in builtin_protocol_names():
        return load_builtin_protocol(name)
    raise InvalidParameterError(
        "--protocol",
        name,
        f"a protocol file or a built-in name ({', '.join(builtin_protocol_names())})",
    )


def _existing_database(path: str) -> None:
    if not Path(path).is_file():
        raise InvalidParameterError("DB", path, "an existing experiment database (SQLite file)")


def _port(text: str) -> int:
    """An argparse ``type=``: a TCP port number."""
    try:
        port = int(text)
    except ValueError:
        port = -1
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"--port = {text!r}: a whole number 1..65535")
    return port


def _check_free(host: str, port: int) -> None:
    """Raise :class:`AddressInUseError` now, not from inside the server, if the port is taken.

    The probe binds as uvicorn does, with ``SO_REUSEADDR``: the connections of a server that
    was just killed linger (``TIME_WAIT``, ``FIN_WAIT``) for up to a minute and must not keep
    its restart off the port its participants' pages reconnect to; a listening socket still
    refuses the bind.
    """
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((host, port))
        except OSError as err:
            raise AddressInUseError(
                f"cannot listen on {host}:{port}, the address is in use or not this "
                f"computer's ({err.strerror}): pass another --port or --host"
            ) from None


def _cmd_virtual(args: argparse.Namespace) -> int:
    """Serve the virtual sanding environment and its experiment protocol.

    Serve the virtual sanding environment (thesis ch. 5-7) on a web page: the part from above
    and the sander from the side (three.js), mouse, keyboard or gamepad, the protocol's slides,
    trials and questionnaire; every finished trial is written to DB at once.
    """
    protocol = _protocol(args.protocol)
    if args.simulate:
        from ..experiments.participants import run_simulated_participants
        from ..experiments.storage import Storage

        with Storage(args.db) as db:
            tokens = run_simulated_participants(db, protocol, args.simulate, seed=args.seed)
        print(f"{len(tokens)} simulated participants ({protocol.name}) written to {args.db}")
        return 0
    from ..virtual.server import find_three, serve

    if find_three(args.three_dir) is None:
        raise EnvironmentProblemError(
            "three.js not found - run `npm ci` in the teleosand checkout "
            "or pass --three-dir node_modules/three"
        )
    if args.host not in ("127.0.0.1", "localhost", "::1"):
        print(
            f"teleosand virtual: serving on {args.host}: the page and its data are reachable "
            "from the network",
            file=sys.stderr,
        )
    _check_free(args.host, args.port)
    from ..experiments.storage import Storage

    with Storage(args.db) as db:  # a bad path is refused here, in one line, not by the server
        key = db.experimenter_key(new=args.new_key)
    base = f"http://{args.host}:{args.port}"
    print(f"teleosand virtual: {protocol.name}, data in {args.db}")
    print(f"experimenter: open {base}/experimenter#key={key} (keep this link to yourself)")
    print("participants join by the link the experimenter page gives; Ctrl-C stops the server")
    sys.stdout.flush()
    serve(
        args.db,
        protocol,
        host=args.host,
        port=args.port,
        three_dir=args.three_dir,
        log_level=args.log_level,
        experimenter_key=key,
        allowed_origins=args.allow_origin or None,
        spill_dir=args.spill_dir,
        announce=lambda line: print(f"teleosand virtual: {line}", flush=True),
    )
    return 0


def _cmd_participants(args: argparse.Namespace) -> int:
    """Add, list or withdraw the participants of an experiment.

    add: a new participant (the next number, their balanced order) with the ID given by
    --label; prints the link path they join by (/?resume=TOKEN on the server). withdraw:
    delete everything of participant --number; their number is not given again.
    """
    from ..experiments.storage import Storage

    if args.action != "add":
        _existing_database(args.db)
    with Storage(args.db) as db:
        if args.action == "add":
            protocol = _protocol(args.protocol)
            p = db.create_participant(protocol, label=args.label)
            print(f"participant {p.number} ({p.label or 'no ID'}): /?resume={p.token}")
        elif args.action == "withdraw":
            if args.number is None:
                raise InvalidParameterError("--number", None, "the participant number to withdraw")
            deleted = db.withdraw(args.number)
            print(f"participant {args.number} withdrawn: {deleted} trials and all answers deleted")
        else:
            # The status in the experimenter page's words; columns as wide as their longest.
            rows = [("No.", "ID", "Status", "Order")] + [
                (str(p.number), p.label or "-", p.status, str(list(p.order)))
                for p in db.participants()
            ]
            widths = [max(len(r[k]) for r in rows) for k in range(3)]
            for r in rows:
                print(f"{r[0]:>{widths[0]}}  {r[1]:<{widths[1]}}  {r[2]:<{widths[2]}}  {r[3]}")
            withdrawn = db.withdrawn_numbers()
            if withdrawn:
                print(f"withdrawn: {', '.join(map(str, withdrawn))}")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    """Write an experiment database as CSV files.

    Write every table of DB as CSV, and each trial's depth map as depth/trial-N.csv (um, x and
    y in mm).
    """
    from ..experiments.storage import Storage

    _existing_database(args.db)
    with Storage(args.db) as db:
        written = db.export_csv(args.out)
    print(f"{len(written)} CSV files in {args.out}/")
    return 0


def _cmd_analyze(args: argparse.Namespace) -> int:
    """The thesis's results of an experiment: figures, paired tests, HTML report.

    RMS variation of the centre section and the whole part, min-max variation, diverging Likert
    charts, Wilcoxon signed-rank tests between the control methods (thesis Figs 5.3-5.5,
    6.4-6.7, 7.3-7.7) as PNGs, results.json and report.html.
    """
    from ..experiments.report import write_report
    from ..experiments.storage import Storage

    _existing_database(args.db)
    with Storage(args.db) as db:
        report = write_report(db, args.out, include_simulated=not args.people_only)
    print(f"{len(report.metrics)} trials analysed")
    print(
        f"{'comparison':<24}{'metric':<15}{'n':>3}{'force um':>10}{'depth um':>10}"
        f"{'change':>9}{'p':>8}"
    )
    for t in report.tests:
        change = f"{t.change_percent:+.1f}%" if t.change_percent == t.change_percent else "n/a"
        p = f"{t.p_value:.4f}" if t.p_value == t.p_value else "n/a"
        print(
            f"{t.comparison:<24}{t.metric:<15}{t.n:>3}{t.mean_force * 1e6:>10.3f}"
            f"{t.mean_depth * 1e6:>10.3f}{change:>9}{p:>8}" + (f"  {t.note}" if t.note else "")
        )
    print(f"\n{len(report.figures)} figures, {report.html}")
    return 0


def add_parsers(subparsers: Any) -> None:
    """Add ``virtual``, ``participants``, ``export`` and ``analyze`` to ``teleosand``."""
    p = command(subparsers, "virtual", _cmd_virtual)
    p.add_argument(
        "--db",
        default="out/experiment.sqlite",
        help="SQLite file for the data, its folder created if missing "
        "(default out/experiment.sqlite)",
    )
    p.add_argument(
        "--protocol",
        default=None,
        metavar="FILE|NAME",
        help="protocol TOML file or built-in name (default ch7-virtual; also ch5-virtual)",
    )
    p.add_argument(
        "--host",
        default="127.0.0.1",
        help="address to bind (default 127.0.0.1, this computer only; 0.0.0.0 for the network)",
    )
    p.add_argument("--port", type=_port, default=8000, help="TCP port 1..65535 (default 8000)")
    p.add_argument(
        "--three-dir", default=None, metavar="DIR", help="three.js from npm (default: found)"
    )
    p.add_argument("--log-level", default="warning", choices=("debug", "info", "warning", "error"))
    p.add_argument(
        "--simulate",
        type=int,
        default=0,
        metavar="N",
        help="instead of serving, run N scripted participants into DB (for trying analyses)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the scripted participants")
    p.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        metavar="ORIGIN",
        help="a page origin (https://host:port) allowed to open the websocket, repeatable "
        "(default: the server's own origin only)",
    )
    p.add_argument(
        "--new-key",
        action="store_true",
        help="replace the experimenter's key kept in DB (the old experimenter link stops "
        "working); without it a restart keeps the key, and an open experimenter page goes on",
    )
    p.add_argument(
        "--spill-dir",
        default=None,
        metavar="DIR",
        help="a folder on another disk where a trial the database refuses is also written "
        "(it is kept in memory in any case until the experimenter saves it)",
    )

    p = command(subparsers, "participants", _cmd_participants)
    p.add_argument("action", choices=("add", "list", "withdraw"), help="what to do")
    p.add_argument("db", metavar="DB", help="experiment database (SQLite)")
    p.add_argument("--label", default=None, help="add: the participant ID you give them")
    p.add_argument("--number", type=int, default=None, help="withdraw: the participant number")
    p.add_argument(
        "--protocol",
        default=None,
        metavar="FILE|NAME",
        help="add: the protocol the server runs (default ch7-virtual)",
    )

    p = command(subparsers, "export", _cmd_export)
    p.add_argument("db", metavar="DB", help="experiment database (SQLite)")
    p.add_argument("--out", default="out/export", metavar="DIR", help="folder (default out/export)")

    p = command(subparsers, "analyze", _cmd_analyze)
    p.add_argument("db", metavar="DB", help="experiment database (SQLite)")
    p.add_argument(
        "--out", default="out/analyze", metavar="DIR", help="folder (default out/analyze)"
    )
    p.add_argument("--people-only", action="store_true", help="leave out simulated participants")
