"""What every command's parser shares: one-line errors, commands and options with units."""

from __future__ import annotations

import argparse
import inspect
import json
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

from ..errors import InvalidParameterError
from ..files.units import quantity_type

if TYPE_CHECKING:
    from ..files.scenario import Scenario

__all__ = [
    "EXIT_BAD_INPUT",
    "Parser",
    "command",
    "load_any_scenario",
    "quantity",
    "sheet",
    "write_json",
]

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


def load_any_scenario(name: str, overrides: Sequence[str]) -> Scenario:
    """The scenario a command's SCENARIO names: a TOML file, or a built-in scenario's name."""
    from ..files.scenario import builtin_names, load_builtin, load_scenario

    if Path(name).exists():
        return load_scenario(name, overrides)
    if name in builtin_names():
        return load_builtin(name, overrides)
    raise InvalidParameterError(
        "SCENARIO", name, f"a scenario file or a built-in name ({', '.join(builtin_names())})"
    )


def write_json(path: str, payload: object) -> None:
    """Write ``payload`` as indented JSON to ``path``, making its folder."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(json.dumps(payload, indent=2) + "\n", encoding="utf-8")
