"""Optional dependencies: import them, or say which extra installs them.

The core of teleosand (the law, the simulator, the controller, ``teleosand validate``) needs
numpy, scipy, numba and tqdm only. Every other dependency belongs to one extra of
``pyproject.toml`` - ``plots`` (matplotlib), ``virtual`` (fastapi, uvicorn, websockets,
pydantic), ``gamepad`` (pygame), ``scan`` (trimesh, pypcd4, charset-normalizer), ``fit``
(scikit-learn), ``ros`` - and is imported only through this module, so that a missing one is
a :class:`~teleosand.errors.MissingExtraError` naming the extra (exit code 3 at the command
line) instead of a bare ``ModuleNotFoundError``.

Two forms, the same rule:

- :func:`optional_imports` around ordinary import statements, at the top of a module that
  only an optional feature uses or inside a function (type checkers still see the imports);
- :func:`require` where a module object is wanted, or to check a feature's dependencies
  before anything else runs.

Examples
--------
>>> require("plots", "json").__name__          # a module that is there is imported
'json'
>>> require("virtual", "no_such_module_here")
Traceback (most recent call last):
...
teleosand.errors.MissingExtraError: this feature needs the optional dependency \
'no_such_module_here': pip install 'teleosand[virtual]'
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator
from contextlib import contextmanager
from types import ModuleType

from .errors import MissingExtraError

__all__ = ["optional_imports", "require"]


@contextmanager
def optional_imports(extra: str) -> Iterator[None]:
    """Imports in the block belong to ``extra``: a missing module raises MissingExtraError.

    Parameters
    ----------
    extra : str
        The extra of ``pyproject.toml`` that installs the modules imported in the block.

    Raises
    ------
    MissingExtraError
        A module imported in the block (or one it imports) is not installed. The error names
        the missing top-level package and the extra; the ``ModuleNotFoundError`` is its cause.
        A missing ``teleosand`` module is a bug, not a missing extra, and is raised as it is.

    Examples
    --------
    >>> with optional_imports("plots"):
    ...     import no_such_plotting_library
    Traceback (most recent call last):
    ...
    teleosand.errors.MissingExtraError: this feature needs the optional dependency \
'no_such_plotting_library': pip install 'teleosand[plots]'
    """
    try:
        yield
    except ModuleNotFoundError as err:
        missing = (err.name or "").partition(".")[0]
        if not missing or missing == __name__.partition(".")[0]:
            raise
        raise MissingExtraError(extra, missing) from err


def require(extra: str, module: str) -> ModuleType:
    """Import ``module``, an optional dependency installed by ``extra``.

    Parameters
    ----------
    extra : str
        The extra that installs it, e.g. ``"virtual"``.
    module : str
        The module's import name, e.g. ``"fastapi"`` or ``"sklearn.mixture"``.

    Returns
    -------
    types.ModuleType
        The imported module.

    Raises
    ------
    MissingExtraError
        The module, or a module it imports, is not installed.
    """
    with optional_imports(extra):
        return importlib.import_module(module)
