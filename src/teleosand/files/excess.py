"""Excess maps as files: a self-describing NumPy ``.npz`` archive, written and read exactly.

An :class:`~teleosand.parts.ExcessMap` (the filler above the nominal surface, on a grid of
the part frame) is what the scan of a filled part gives once, and what the controller, the
dwell-time bound and the analysis read many times after; :func:`write_excess` stores it and
:func:`read_excess` gives it back bit for bit. The archive holds these arrays, no others::

    format     "teleosand excess map"   # what the file is
    version    1                        # of this layout
    unit       "m"                      # of x, y, thickness and sigma
    x, y       (nx,), (ny,)             # the grid's axes, part frame, evenly spaced
    thickness  (ny, nx)                 # NaN where unknown (a hole)
    sigma      (ny, nx)                 # optional: absent where the map has none
    source     ""                       # where the map came from

It is read without unpickling anything. A file that is not such an archive is a
:class:`~teleosand.errors.FileFormatError`; an archive of the format with a bad array (a
missing or unknown key, another version or unit, mismatched shapes, uneven axes, negative
sigma) is a :class:`~teleosand.errors.FieldError` naming the file and the key.

The controller's configuration file names such a map in its ``[surface]`` table, read by
:func:`read_surface` into the :class:`~teleosand.control.surface.SurfaceTarget` of
:attr:`ControllerConfig.surface <teleosand.control.ControllerConfig.surface>`::

    [surface]
    excess = "map.npz"        # the map, relative to the configuration file
    tolerance = "4um"         # how far below the nominal surface the part may go
    max_age = "30min"         # optional: the map is stale this long after scanned_at
    scanned_at = "0s"         # optional, with max_age: on the controller's clock (default 0 s,
                              # the start of a simulated run)

Examples
--------
>>> import pathlib, tempfile
>>> import numpy as np
>>> from teleosand.parts import ExcessMap
>>> m = ExcessMap([0.0, 1e-3, 2e-3], [0.0, 1e-3], [[5e-6, 7e-6, np.nan], [0.0, 1e-6, 2e-6]],
...               source="coupon 3")
>>> path = write_excess(pathlib.Path(tempfile.mkdtemp()) / "map.npz", m)
>>> back = read_excess(path)
>>> np.array_equal(back.thickness, m.thickness, equal_nan=True), back.sigma, back.source
(True, None, 'coupon 3')
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from ..control.surface import SurfaceTarget
from ..errors import FieldError, FileFormatError, InvalidParameterError, TeleosandError
from ..parts import ExcessMap
from .reader import Fields

__all__ = ["EXCESS_FORMAT", "EXCESS_VERSION", "read_excess", "read_surface", "write_excess"]

#: The ``format`` an excess-map archive names itself by.
EXCESS_FORMAT = "teleosand excess map"
#: The layout's version this module writes and reads.
EXCESS_VERSION = 1

_REQUIRED = ("format", "version", "unit", "x", "y", "thickness", "source")
_KEYS = (*_REQUIRED, "sigma")


def write_excess(path: str | Path, excess: ExcessMap) -> Path:
    """Write ``excess`` to the archive ``path`` (see the module), making its folder.

    Parameters
    ----------
    path : str or Path
        The file; ``.npz`` is added if the name has another suffix (as NumPy would).
    excess : ExcessMap
        The map.

    Returns
    -------
    Path
        The file written.
    """
    if not isinstance(excess, ExcessMap):
        raise InvalidParameterError("excess", type(excess).__name__, "a teleosand.parts.ExcessMap")
    out = Path(path)
    if out.suffix != ".npz":
        out = out.with_name(out.name + ".npz")
    out.parent.mkdir(parents=True, exist_ok=True)
    arrays: dict[str, Any] = {
        "format": np.array(EXCESS_FORMAT),
        "version": np.array(EXCESS_VERSION, dtype=np.int64),
        "unit": np.array("m"),
        "x": excess.x,
        "y": excess.y,
        "thickness": excess.thickness,
        "source": np.array(excess.source),
    }
    if excess.sigma is not None:
        arrays["sigma"] = excess.sigma
    with out.open("wb") as f:
        np.savez_compressed(f, **arrays)
    return out


def _text(data: Any, key: str, where: str) -> str:
    a = data[key]
    if a.dtype.kind != "U" or a.ndim != 0:
        raise FieldError(key, f"an array of {a.dtype} and shape {a.shape}", "text", source=where)
    return str(a[()])


def _floats(data: Any, key: str, ndim: int, where: str) -> np.ndarray[Any, Any]:
    a = data[key]
    if a.dtype.kind != "f" or a.ndim != ndim:
        shape = "(n,)" if ndim == 1 else "(y.size, x.size)"
        raise FieldError(
            key, f"an array of {a.dtype} and shape {a.shape}", f"floats of shape {shape}, m",
            source=where,
        )  # fmt: skip
    return np.asarray(a, dtype=np.float64)


def read_excess(path: str | Path) -> ExcessMap:
    """The excess map in the archive ``path`` (see the module), exactly as written.

    Parameters
    ----------
    path : str or Path
        The ``.npz`` file of :func:`write_excess`.

    Returns
    -------
    ExcessMap

    Raises
    ------
    FileFormatError
        The file is not a NumPy archive, or an archive of another format.
    FieldError
        A missing, unknown or bad array, another version or unit, or arrays that make no
        map (mismatched shapes, uneven axes, negative sigma), named by its key.
    """
    p = Path(path)
    where = str(p)
    try:
        loaded = np.load(p, allow_pickle=False)
    except (OSError, ValueError, zipfile.BadZipFile):
        if not p.is_file():
            raise FieldError("excess map", where, "a file that exists") from None
        raise FileFormatError(
            f"{where}: not an excess map: not a NumPy .npz archive (write_excess writes one)"
        ) from None
    if not isinstance(loaded, np.lib.npyio.NpzFile):
        raise FileFormatError(f"{where}: a single .npy array, not an excess map (.npz archive)")
    with loaded as data:
        try:
            return _read(data, where)
        except TeleosandError:
            raise
        except (ValueError, OSError, zipfile.BadZipFile) as err:  # an object array, say
            raise FileFormatError(f"{where}: an unreadable array ({err})") from None


def _read(data: Any, where: str) -> ExcessMap:
    keys = set(data.files)
    if "format" not in keys or _text(data, "format", where) != EXCESS_FORMAT:
        shown = _text(data, "format", where) if "format" in keys else sorted(keys)
        raise FileFormatError(
            f"{where}: not an excess map ({shown!r}; an excess map's archive names its format "
            f"{EXCESS_FORMAT!r}, see teleosand.files.excess)"
        )
    for key in _REQUIRED:
        if key not in keys:
            raise FieldError(key, "missing", "present in an excess map's archive", source=where)
    unknown = sorted(keys - set(_KEYS))
    if unknown:
        raise FieldError(
            unknown[0], "unknown", f"one of {', '.join(_KEYS)} (a key of the format)",
            source=where,
        )  # fmt: skip
    version = data["version"]
    if version.dtype.kind not in "iu" or version.ndim != 0 or int(version) != EXCESS_VERSION:
        raise FieldError(
            "version", version.tolist(), f"{EXCESS_VERSION} (the version this teleosand reads)",
            source=where,
        )  # fmt: skip
    unit = _text(data, "unit", where)
    if unit != "m":
        raise FieldError("unit", unit, "'m' (the unit write_excess writes)", source=where)
    x, y = _floats(data, "x", 1, where), _floats(data, "y", 1, where)
    thickness = _floats(data, "thickness", 2, where)
    sigma = _floats(data, "sigma", 2, where) if "sigma" in keys else None
    source = _text(data, "source", where)
    try:
        return ExcessMap(x, y, thickness, sigma=sigma, source=source)
    except InvalidParameterError as err:
        raise FieldError(err.name, err.value, err.allowed, source=where) from None


def read_surface(t: Fields, base: Path | None = None) -> SurfaceTarget:
    """The to-surface target of a ``[surface]`` table (see the module).

    Reads the table's keys and leaves :meth:`Fields.finish` to the caller; ``base`` is the
    folder a relative ``excess`` path starts from (the configuration file's).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> g = np.arange(-0.05, 0.0501, 1e-3)
    >>> _ = write_excess(d / "map.npz", ExcessMap(g, g, np.full((g.size, g.size), 30e-6)))
    >>> target = read_surface(Fields({"excess": "map.npz", "tolerance": "4um"}), base=d)
    >>> target.excess.shape, target.tolerance, target.max_age
    ((101, 101), 4e-06, None)
    """
    name = t.text("excess")
    path = Path(name)
    if not path.is_absolute() and base is not None:
        path = base / path
    if not path.is_file():
        raise t.error("excess", name, f"an excess map file that exists ({path} does not)")
    try:
        excess = read_excess(path)
    except (FieldError, FileFormatError) as err:
        raise t.error("excess", name, f"an excess map file of write_excess ({err})") from None
    tolerance = t.quantity("tolerance", "m", low=0.0)
    max_age = t.quantity("max_age", "s", low=0.0, strict=True) if t.has("max_age") else None
    scanned_at = None
    if t.has("scanned_at"):
        if max_age is None:
            raise t.error("scanned_at", t.raw("scanned_at"), "given with max_age only")
        scanned_at = t.quantity("scanned_at", "s")
    elif max_age is not None:
        scanned_at = 0.0
    try:
        return SurfaceTarget(excess, tolerance, scanned_at=scanned_at, max_age=max_age)
    except InvalidParameterError as err:
        key = err.name if err.name in ("tolerance", "max_age", "scanned_at") else "excess"
        raise t.error(key, t.raw(key, err.value), err.allowed) from None
