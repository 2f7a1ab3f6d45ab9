"""The ``teleosand`` command line: the one place that parses units and paths from people.

One module per group of commands (:mod:`.law`, :mod:`.sim`, :mod:`.measure`, :mod:`.calibrate`,
:mod:`.cycletime`, :mod:`.sweep`, :mod:`.surface`, :mod:`.teleop`, :mod:`.ros`, :mod:`.ros2`,
:mod:`.geometry`, :mod:`.virtual`), each with ``add_parsers(sub)``; :func:`main` is the one
boundary where errors become a line on stderr and an exit code by cause.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .. import __version__
from ..errors import EnvironmentProblemError, InvalidInputError, TeleosandError
from . import (
    calibrate,
    cycletime,
    geometry,
    law,
    measure,
    ros,
    ros2,
    sim,
    surface,
    sweep,
    teleop,
    virtual,
)
from ._options import EXIT_BAD_INPUT, Parser

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_BUG",
    "EXIT_ENVIRONMENT",
    "EXIT_FAILED",
    "build_parser",
    "exit_code",
    "main",
]

#: A command ran but its result fails its check (a Table 4.1 cell off, a rejected estimate).
EXIT_FAILED = 1
#: The machine, not the input: a missing optional part, an unwritable folder, a taken port.
EXIT_ENVIRONMENT = 3
#: An error teleosand raised on purpose that is neither: a bug, please report it.
EXIT_BUG = 4


def exit_code(err: BaseException) -> int:
    """The exit code for an error that reached the command line.

    2 for bad input (:class:`~teleosand.errors.InvalidInputError`), 3 for a problem of the
    machine (:class:`~teleosand.errors.EnvironmentProblemError`, or an ``OSError`` such as an
    unwritable output folder), 4 for anything else teleosand raised on purpose (a bug).
    """
    if isinstance(err, InvalidInputError):
        return EXIT_BAD_INPUT
    if isinstance(err, EnvironmentProblemError | OSError):
        return EXIT_ENVIRONMENT
    return EXIT_BUG


def build_parser() -> argparse.ArgumentParser:
    """The ``teleosand`` parser with every command (sub-parsers share its one-line errors)."""
    parser = Parser(
        prog="teleosand",
        description="Material-removal control for teleoperated robotic orbital sanding.",
    )
    parser.add_argument("--version", action="version", version=f"teleosand {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    groups = (
        law, sim, measure, calibrate, cycletime, sweep, surface, teleop, ros, ros2, geometry,
        virtual,
    )  # fmt: skip
    for group in groups:
        group.add_parsers(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``teleosand`` console script and of ``python -m teleosand``.

    Every error teleosand raises on purpose is caught here, once, and printed as one line
    naming the command; the exit code says its cause (:func:`exit_code`). ``argparse``
    itself exits with 2 on a malformed command line, also in one line.
    """
    args = build_parser().parse_args(argv)
    try:
        return int(args.run(args))
    except (TeleosandError, OSError) as err:
        print(f"teleosand {args.command}: {err}", file=sys.stderr)
        return exit_code(err)
    except KeyboardInterrupt:
        return 130
