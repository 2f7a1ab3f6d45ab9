"""One typed reader for every file and parameter format: TOML tables and ROS parameters.

Scenarios, controller configurations, protocols, part files and the ROS nodes' private
parameters are all mappings once parsed (TOML by :mod:`tomllib`, ROS by ``rospy.get_param``).
:class:`Fields` reads one such mapping and applies the same rules to every format:

- **A dimensional quantity is a string with its unit** (``"250mm"``, ``"500Hz"``, ``"18.5N"``,
  ``"2/m"``), parsed by :func:`teleosand.files.units.parse_quantity` into SI. A bare number
  (``500`` or ``"500"``) is refused, with a message that names the unit to write
  (``write 500 with one, e.g. '500Hz'``): a number without its unit is a guess about the unit.
- **A unitless value is a plain number** (a threshold, a seed, an axis index, a trigger value).
- **Every key is known.** A key left over once a table has been read is an error that lists the
  known keys and suggests a close spelling; a missing required key suggests a present key of
  close spelling.
- **Errors name the field as its author wrote it** — by dotted path in TOML (``part.length``,
  ``conditions[2].method``), as ``~section/key`` for ROS parameters (``~limits/max_force``) —
  and the file or parameter set it came from, as :class:`~teleosand.errors.FieldError`.

Several mappings can be read as one, the upper overriding the lower key by key (ROS
parameters over a ``~config`` file, see :meth:`Fields.layered`); an error then names the
source of the value it is about.

Examples
--------
>>> t = Fields({"length": "250mm", "rate": 500}, source="my.toml", path="part")
>>> t.quantity("length", "m")
0.25
>>> t.quantity("rate", "Hz")
Traceback (most recent call last):
...
teleosand.errors.FieldError: my.toml: part.rate = 500 is not allowed: part.rate must be a \
frequency with its unit; the unit is missing: write 500 with one, e.g. '500Hz'
>>> ros = Fields({"limits": {"max_forse": "40N"}}, source="ROS parameters", style="ros")
>>> limits = ros.sub("limits")
>>> limits.quantity("max_force", "N", 60.0)
60.0
>>> limits.finish()
Traceback (most recent call last):
...
teleosand.errors.FieldError: ROS parameters: ~limits/max_forse = '40N' is not allowed: \
~limits/max_forse must be absent: unknown parameter under ~limits/; did you mean 'max_force'? \
(known: max_force)
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

from ..errors import FieldError, InvalidParameterError
from .units import EXAMPLE_SUFFIX, parse_quantity

__all__ = ["Fields", "Style", "parse_toml", "read_text", "read_toml"]

#: How fields are named: ``toml`` by dotted path (``part.length``), ``ros`` as
#: ``~section/key``.
Style = Literal["toml", "ros"]

# SI unit -> (what it is, an example written as people write it).
_QUANTITIES: dict[str, tuple[str, str]] = {
    "m": ("a length", "250mm"),
    "s": ("a time", "4s"),
    "N": ("a force", "18.5N"),
    "N/s": ("a force rate", "500N/s"),
    "Hz": ("a frequency", "1kHz"),
    "1/m": ("a curvature", "2/m"),
    "rad": ("an angle", "45deg"),
    "m/s": ("a speed", "0.126m/s"),
    "m/s^2": ("an acceleration", "0.252m/s^2"),
    "rad/s": ("an angular speed", "350rad/s"),
    "Pa": ("a pressure", "672kPa"),
    "m^3": ("a volume", "10cm^3"),
}
_MISSING: Any = object()

Layer = tuple[Mapping[str, Any], str | None]


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _bare_number(value: object) -> str | None:
    """The text of ``value`` if it is a number without a unit (``500``, ``"0.25"``)."""
    if _is_number(value):
        return repr(value) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        try:
            float(value)
        except ValueError:
            return None
        return value.strip()
    return None


def _bound(low: float | None, strict: bool) -> str:
    return "" if low is None else f" {'>' if strict else '>='} {low:g}"


def _near(word: str, candidates: Iterable[str]) -> str | None:
    found = difflib.get_close_matches(word, [str(c) for c in candidates], n=1)
    return found[0] if found else None


class Fields:
    """A table (TOML) or namespace (ROS parameters) being read, field by field.

    Every accessor marks its key as used; :meth:`finish` then refuses the keys left over.
    Errors are :class:`~teleosand.errors.FieldError` naming the field (by ``style``) and the
    ``source``.

    Parameters
    ----------
    data : mapping
        The parsed table or parameter namespace.
    source : str, optional
        The file name, or ``"ROS parameters"``, prefixed to error messages.
    path : str
        Where ``data`` sits: ``""`` for the top level, ``"part"``, ``"conditions[2]"`` (TOML);
        ``"~"`` or ``"~limits"`` (ROS).
    style : {"toml", "ros"}
        How fields are named in errors: ``part.length`` or ``~limits/max_force``.

    Examples
    --------
    >>> t = Fields({"kind": "flat", "periods": 2}, source="s.toml", path="part")
    >>> t.text("kind", choices=("flat", "constant")), t.integer("periods", low=1)
    ('flat', 2)
    >>> t.quantity("width", "m", "90mm"), t.has("width")
    (0.09, False)
    >>> t.finish()
    >>> t.text("kind", choices=("constant", "variable"))
    Traceback (most recent call last):
    ...
    teleosand.errors.FieldError: s.toml: part.kind = 'flat' is not allowed: part.kind must be \
one of 'constant', 'variable'
    """

    def __init__(
        self,
        data: Any,
        *,
        source: str | None = None,
        path: str = "",
        style: Style = "toml",
    ) -> None:
        self._init([(data, source)], path, style)

    @classmethod
    def layered(cls, layers: Sequence[Layer], *, path: str = "", style: Style = "toml") -> Fields:
        """Read several mappings as one: the first wins, sub-tables merge key by key.

        Parameters
        ----------
        layers : sequence of (mapping, source)
            Top first, e.g. ``[(params, "ROS parameters"), (file_table, "teleop.toml")]``.
            A key's value comes from the first layer that has it; when it is a table there
            and in lower layers, the tables merge key by key (a lower value that is not a
            table is replaced). Errors name the source of the value concerned.
        path, style
            As for :class:`Fields`.

        Examples
        --------
        >>> f = Fields.layered(
        ...     [({"limits": {"slew_rate": "100N/s"}}, "ROS parameters"),
        ...      ({"limits": {"max_force": "45N", "slew_rate": "300N/s"}}, "teleop.toml")],
        ...     style="ros")
        >>> limits = f.sub("limits")
        >>> limits.quantity("max_force", "N"), limits.quantity("slew_rate", "N/s")
        (45.0, 100.0)
        >>> limits.error("max_force", "45N", "below 40 N").args[0]
        "teleop.toml: ~limits/max_force = '45N' is not allowed: ~limits/max_force must be \
below 40 N"
        """
        self = cls.__new__(cls)
        self._init(list(layers), path, style)
        return self

    def _init(self, layers: list[Layer], path: str, style: Style) -> None:
        if style == "ros" and path in ("", "~"):
            path = "~"
        self.path = path
        self.style: Style = style
        self.source: str | None = layers[0][1] if layers else None
        for data, source in layers:
            if not isinstance(data, Mapping):
                where = path or "(the top level)"
                noun = "a namespace" if style == "ros" else "a table"
                raise FieldError(where, data, noun, source=source)
        self._layers: list[Layer] = layers
        self.used: set[str] = set()

    # -- names and errors ------------------------------------------------------------------

    def name(self, key: str) -> str:
        """The field's full name: ``part.length`` (TOML) or ``~limits/max_force`` (ROS)."""
        if self.style == "ros":
            return f"~{key}" if self.path == "~" else f"{self.path}/{key}"
        return f"{self.path}.{key}" if self.path else key

    def source_of(self, key: str) -> str | None:
        """The source of ``key``'s value: its layer's, or this table's if it is absent."""
        for data, source in self._layers:
            if key in data:
                return source
        return self.source

    def error(self, key: str, value: object, allowed: str) -> FieldError:
        """A :class:`FieldError` about ``key``, naming it and where its value came from."""
        return FieldError(self.name(key), value, allowed, source=self.source_of(key))

    def all_keys(self) -> list[str]:
        """Every key present, in order, all marked as used (for tables of named entries)."""
        found: dict[str, None] = {}
        for data, _ in self._layers:
            found.update(dict.fromkeys(str(k) for k in data))
        self.used.update(found)
        return list(found)

    def has(self, key: str) -> bool:
        """Whether ``key`` is present; asking makes it a known key (absent is not unknown)."""
        self.used.add(key)
        return any(key in data for data, _ in self._layers)

    # -- raw values ------------------------------------------------------------------------

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        """The value of ``key`` as written; ``default`` if absent, an error if none is given."""
        self.used.add(key)
        for data, _ in self._layers:
            if key in data:
                return data[key]
        if default is _MISSING:
            near = _near(key, (k for data, _ in self._layers for k in data))
            hint = f"; is {near!r} a misspelling?" if near else ""
            noun = "parameter" if self.style == "ros" else "field"
            raise self.error(key, None, f"given (the {noun} is missing{hint})")
        return default

    # -- typed values ----------------------------------------------------------------------

    def text(self, key: str, default: str | None = None, *, choices: Sequence[str] = ()) -> str:
        """A string, one of ``choices`` if given; required unless ``default`` is given."""
        value = self.raw(key, _MISSING if default is None else default)
        if isinstance(value, str) and (not choices or value in choices):
            return value
        if not choices:
            raise self.error(key, value, "a string")
        allowed = f"one of {', '.join(map(repr, choices))}"
        near = _near(value, choices) if isinstance(value, str) else None
        raise self.error(key, value, allowed + (f" (did you mean {near!r}?)" if near else ""))

    def flag(self, key: str, default: bool | None = None) -> bool:
        """``true`` or ``false``; required unless ``default`` is given."""
        value = self.raw(key, _MISSING if default is None else default)
        if not isinstance(value, bool):
            raise self.error(key, value, "true or false")
        return value

    def integer(self, key: str, default: int | None = None, *, low: int | None = None) -> int:
        """A whole number (no unit), ``>= low`` if given; required unless ``default`` is given."""
        value = self.raw(key, _MISSING if default is None else default)
        if (
            isinstance(value, bool)
            or not isinstance(value, int)
            or (low is not None and value < low)
        ):
            raise self.error(key, value, f"a whole number{_bound(low, False)} (no unit)")
        return value

    def number(
        self,
        key: str,
        default: float | None = None,
        *,
        low: float | None = None,
        strict: bool = False,
    ) -> float:
        """A finite plain number (no unit), ``>= low`` (``> low`` if ``strict``) if given.

        Required unless ``default`` is given.
        """
        value = self.raw(key, _MISSING if default is None else default)
        return _number(self.name(key), value, low, strict, self.source_of(key))

    def quantity(
        self,
        key: str,
        unit: str,
        default: float | str | None = None,
        *,
        low: float | None = None,
        strict: bool = False,
    ) -> float:
        """A dimensional quantity written with its unit, in the SI ``unit``.

        Parameters
        ----------
        key : str
        unit : str
            The SI unit of the result: ``"m"``, ``"s"``, ``"N"``, ``"Hz"``, ``"1/m"``, ...
        default : float or str, optional
            Used when the key is absent: an SI float, or a string with its unit; required if
            not given.
        low : float, optional
            The smallest value allowed (SI), ``> low`` if ``strict``.

        Returns
        -------
        float
            The value in ``unit``.
        """
        if not self.has(key) and default is not None:
            self.used.add(key)
            return float(default) if _is_number(default) else parse_quantity(default, unit)
        value = self.raw(key)
        return _quantity(self.name(key), value, unit, low, strict, self.source_of(key))

    def point(
        self,
        key: str,
        unit: str | None,
        default: tuple[float, float] | None = None,
    ) -> tuple[float, float]:
        """A pair ``[x, y]``: two quantities in the SI ``unit``, or plain numbers if None."""
        if not self.has(key) and default is not None:
            self.used.add(key)
            return default
        value = self.raw(key)
        source = self.source_of(key)
        if not isinstance(value, list | tuple) or len(value) != 2:
            what = "plain numbers" if unit is None else _QUANTITIES[unit][0] + " each"
            example = "[1, 0]" if unit is None else "['-85mm', '0mm']"
            raise self.error(key, value, f"a pair [x, y] of {what}, e.g. {example}")
        names = [f"{self.name(key)}[{i}]" for i in (0, 1)]
        if unit is None:
            x, y = (_number(n, v, None, False, source) for n, v in zip(names, value, strict=True))
        else:
            x, y = (
                _quantity(n, v, unit, None, False, source)
                for n, v in zip(names, value, strict=True)
            )
        return x, y

    def vector(self, key: str, unit: str | None, size: int = 3) -> tuple[float, ...]:
        """A list of ``size`` quantities in the SI ``unit`` (plain numbers if None), required:
        ``["12mm", "-3mm", "410mm"]``.

        Examples
        --------
        >>> Fields({"at": ["1mm", "2mm", "3m"]}).vector("at", "m")
        (0.001, 0.002, 3.0)
        """
        value = self.raw(key)
        source = self.source_of(key)
        if not isinstance(value, list | tuple) or len(value) != size:
            what = "plain numbers" if unit is None else _QUANTITIES[unit][0] + " each"
            example = _QUANTITIES[unit][1] if unit is not None else "1"
            shown = ", ".join([repr(example)] * size)
            raise self.error(key, value, f"a list of {size} {what}, e.g. [{shown}]")
        names = [f"{self.name(key)}[{i}]" for i in range(size)]
        if unit is None:
            return tuple(
                _number(n, v, None, False, source) for n, v in zip(names, value, strict=True)
            )
        return tuple(
            _quantity(n, v, unit, None, False, source) for n, v in zip(names, value, strict=True)
        )

    # -- tables ----------------------------------------------------------------------------

    def sub(self, key: str, default: Mapping[str, Any] | None = None) -> Fields:
        """The sub-table (ROS: namespace) ``key``; required unless ``default`` is given."""
        self.used.add(key)
        found = [(data[key], source) for data, source in self._layers if key in data]
        if not found:
            if default is None:
                self.raw(key)  # raises: missing
            found = [(default, self.source)]
        layers: list[Layer] = []
        for value, source in found:
            if not isinstance(value, Mapping):
                if not layers:
                    noun = "a namespace" if self.style == "ros" else "a table"
                    raise FieldError(self.name(key), value, noun, source=source)
                break  # a lower value that is not a table is replaced by the table above
            layers.append((value, source))
        return Fields.layered(layers, path=self.name(key), style=self.style)

    def tables(self, key: str) -> list[Fields]:
        """The array of tables ``key`` (``[[key]]``), empty if absent."""
        value = self.raw(key, [])
        if not isinstance(value, list) or not all(isinstance(e, Mapping) for e in value):
            raise self.error(key, value, f"an array of tables ([[{key}]])")
        source = self.source_of(key)
        return [
            Fields(e, source=source, path=f"{self.name(key)}[{i}]", style=self.style)
            for i, e in enumerate(value)
        ]

    def finish(self, ignore: Iterable[str] = ()) -> None:
        """Refuse the keys not read (nor in ``ignore``): they are misspelt or misplaced.

        ``ignore`` names keys that are allowed though not read here (read elsewhere).
        """
        present = [k for data, _ in self._layers for k in map(str, data)]
        known = self.used | set(ignore)
        unknown = sorted(set(present) - known)
        if not unknown:
            return
        key = unknown[0]
        if self.style == "ros":
            where = "unknown parameter " + ("in ~" if self.path == "~" else f"under {self.path}/")
        else:
            where = "unknown key " + (f"in [{self.path}]" if self.path else "at the top level")
        near = _near(key, known)
        hint = f"; did you mean {near!r}?" if near else ""
        listed = ", ".join(sorted(known)) or "none"
        value = next(data[key] for data, _ in self._layers if key in data)
        raise self.error(key, value, f"absent: {where}{hint} (known: {listed})")


def _number(name: str, value: Any, low: float | None, strict: bool, source: str | None) -> float:
    allowed = f"a finite number{_bound(low, strict)} (no unit)"
    if not _is_number(value) or not math.isfinite(value):
        raise FieldError(name, value, allowed, source=source)
    x = float(value)
    if low is not None and (x < low or (strict and x == low)):
        raise FieldError(name, value, allowed, source=source)
    return x


def _quantity(
    name: str, value: Any, unit: str, low: float | None, strict: bool, source: str | None
) -> float:
    what, example = _QUANTITIES[unit]
    bare = _bare_number(value)
    if bare is not None:
        if math.isfinite(float(bare)):
            written = f"{bare}{EXAMPLE_SUFFIX.get(unit, unit)}"
            allowed = f"{what} with its unit; the unit is missing: write {bare} with one, e.g. "
            raise FieldError(name, value, f"{allowed}{written!r}", source=source)
        allowed = f"{what} with its unit, e.g. {example!r} (the unit is missing)"
        raise FieldError(name, value, allowed, source=source)
    if not isinstance(value, str):
        raise FieldError(name, value, f"{what} with its unit, e.g. {example!r}", source=source)
    try:
        x = parse_quantity(value, unit, name=name)
    except InvalidParameterError as err:
        raise FieldError(
            name, value, f"{what} with its unit, e.g. {example!r}; {err.allowed}", source=source
        ) from None
    if not math.isfinite(x):
        allowed = f"finite: {what} with its unit, e.g. {example!r}"
        raise FieldError(name, value, allowed, source=source)
    if low is not None and (x < low or (strict and x == low)):
        raise FieldError(name, value, f"{what}{_bound(low, strict)} {unit}", source=source)
    return x


def read_text(path: str | Path, name: str, *, source: str | None = None) -> str:
    """The text of the file ``path`` that the field or option ``name`` names.

    A missing, unreadable or non-UTF-8 file is a :class:`~teleosand.errors.FieldError`
    naming ``name`` (and ``source``, where the name was written), not an ``OSError``.
    """
    try:
        return Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as err:
        why = err.strerror if isinstance(err, OSError) else "not UTF-8 text"
        raise FieldError(name, str(path), f"a readable file ({why})", source=source) from None


def parse_toml(
    text: str, name: str, *, source: str | None = None, value: str | None = None
) -> dict[str, Any]:
    """The TOML document ``text``; a syntax error is a FieldError naming ``name``.

    ``value`` is what the error shows as the field's value (the file's path, say).

    Examples
    --------
    >>> parse_toml('rate = "500Hz"', "config")
    {'rate': '500Hz'}
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        shown = value if value is not None else (source or "(TOML)")
        raise FieldError(name, shown, f"valid TOML ({err})", source=source) from None


def read_toml(path: str | Path, name: str, *, source: str | None = None) -> dict[str, Any]:
    """The TOML file ``path`` that ``name`` names (:func:`read_text`, :func:`parse_toml`).

    Errors show the path as the value, and ``source`` (where ``name`` was written, which may
    be the file itself) in front.
    """
    text = read_text(path, name, source=source)
    return parse_toml(text, name, source=source or str(path), value=str(path))
