"""What every command's parser shares: one-line errors, commands and options with units."""

from __future__ import annotations

import argparse
import inspect
from collections.abc import Callable
from typing import Any, NoReturn

from ..files.units import quantity_type

__all__ = ["EXIT_BAD_INPUT", "Parser", "command", "quantity", "sheet"]

#: Exit code of a malformed command line or any other bad input.
EXIT_BAD_INPUT = 2


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, as every other error of the CLI."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: {message} (see {self.prog} --help)\n")


def command(
    sub: Any, name: str, run: Callable[[argparse.Namespace], int]
) -> argparse.ArgumentParser:
    """Add the command ``name``, run by ``run(args) -> exit code``, to the sub-parsers.

    ``run``'s docstring is the command's help: its first line is the summary in
    ``teleosand --help`` (ending in a full stop, which is dropped there), the rest the
    description in ``teleosand NAME --help``.
    """
    doc = inspect.getdoc(run) or ""
    summary, _, rest = doc.partition("\n\n")
    p: argparse.ArgumentParser = sub.add_parser(
        name,
        help=summary.rstrip(".").replace("%", "%%"),
        description=" ".join(rest.split()) or summary,
    )
    p.set_defaults(run=run)
    return p


def quantity(
    p: argparse.ArgumentParser,
    flag: str,
    unit: str,
    *,
    example_unit: str | None = None,
    **options: Any,
) -> None:
    """Add an option that parses a quantity with its unit into the SI ``unit`` (``10um``).

    The unit is required: a bare number (``--depth 10``) is an error that shows the unit to
    add, ``example_unit`` (default ``unit``); the option's name is in every error.
    """
    parse = quantity_type(unit, flag, require_unit=True, example_unit=example_unit)
    p.add_argument(flag, type=parse, **options)


def sheet(w: dict[str, Any]) -> str:
    """The sheet's wear over the run, its state in the unit a ``[wear]`` table takes."""
    scale, unit = (1e6, "cm^3") if w["unit"] == "m^3" else (1.0, "s")
    return (
        f"{w['model']}: efficiency {w['efficiency_first']:.4g} to {w['efficiency_last']:.4g}, "
        f"used {w['used_start'] * scale:.6g} to {w['used_end'] * scale:.6g} {unit} "
        f"(the next run's wear.used)"
    )
