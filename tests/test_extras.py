"""Optional dependencies: each is imported through teleosand.extras and, when missing, is an
error that names its extra (exit code 3 at the command line)."""

from __future__ import annotations

import ast
import sys
import tomllib
from collections.abc import Callable
from pathlib import Path

import pytest

from teleosand.cli import EXIT_ENVIRONMENT, main
from teleosand.errors import EnvironmentProblemError, MissingExtraError
from teleosand.extras import optional_imports, require

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "teleosand"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
EXTRAS = PYPROJECT["project"]["optional-dependencies"]

#: Import name -> the extra that installs it.
OPTIONAL = {
    "matplotlib": "plots",
    "fastapi": "virtual",
    "uvicorn": "virtual",
    "websockets": "virtual",
    "pydantic": "virtual",
    "starlette": "virtual",
    "pygame": "gamepad",
    "trimesh": "scan",
    "pypcd4": "scan",
    "charset_normalizer": "scan",
    "sklearn": "fit",
    "cyclonedds": "ros2",
    "rosbags": "bags",
    "dask": "sweep",
    "distributed": "sweep",
    "pyarrow": "sweep",
    "zarr": "sweep",
}


def test_require_imports_a_module_that_is_there() -> None:
    assert require("plots", "json.decoder").__name__ == "json.decoder"


def test_require_names_the_extra_of_a_missing_module() -> None:
    with pytest.raises(MissingExtraError) as info:
        require("virtual", "teleosand_test_absent.sub")
    err = info.value
    assert (err.extra, err.module) == ("virtual", "teleosand_test_absent")
    assert "pip install 'teleosand[virtual]'" in str(err)
    assert isinstance(err, EnvironmentProblemError)
    assert isinstance(err, ImportError)  # `except ImportError` still catches it
    assert isinstance(err.__cause__, ModuleNotFoundError)


def test_a_missing_teleosand_module_is_a_bug_not_an_extra() -> None:
    with pytest.raises(ModuleNotFoundError) as info, optional_imports("plots"):
        import teleosand.no_such_module  # noqa: F401
    assert not isinstance(info.value, MissingExtraError)


def test_core_dependencies_are_the_core_only() -> None:
    names = {d.split(">")[0].split("=")[0].strip() for d in PYPROJECT["project"]["dependencies"]}
    assert names == {"numpy", "scipy", "numba", "tqdm"}


def test_all_holds_every_other_extra() -> None:
    (spec,) = EXTRAS["all"]
    inside = set(spec.partition("[")[2].rstrip("]").split(","))
    assert inside == set(EXTRAS) - {"all", "dev", "docs"}


def test_the_optional_packages_are_in_the_extras_named_here() -> None:
    distribution = {
        "sklearn": "scikit-learn",
        "charset_normalizer": "charset-normalizer",
        "distributed": "dask[distributed]",
    }
    for module, extra in OPTIONAL.items():
        if module == "starlette":  # fastapi's own
            continue
        wanted = distribution.get(module, module)
        assert any(d.startswith(wanted) for d in EXTRAS[extra]), (module, extra)


def _enclosing_extra(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> str | None:
    """The extra of the ``with optional_imports("x")`` around ``node``, if any."""
    while node in parents:
        node = parents[node]
        if isinstance(node, ast.With):
            for item in node.items:
                call = item.context_expr
                if (
                    isinstance(call, ast.Call)
                    and isinstance(call.func, ast.Name)
                    and call.func.id == "optional_imports"
                    and isinstance(call.args[0], ast.Constant)
                ):
                    return str(call.args[0].value)
    return None


def _imports() -> list[tuple[Path, int, str, str | None, bool]]:
    """Every import of an optional package in src/: (file, line, package, its extra, whether
    the import is at module level)."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            up, top_level = node, True
            while up in parents:
                up = parents[up]
                top_level &= not isinstance(up, ast.FunctionDef | ast.AsyncFunctionDef)
            for name in names:
                top = name.partition(".")[0]
                if top in OPTIONAL:
                    extra = _enclosing_extra(node, parents)
                    found.append((path, node.lineno, top, extra, top_level))
    return found


def _module_name(path: Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_every_optional_import_names_its_extra() -> None:
    """Optional packages are imported inside ``optional_imports(<their extra>)``; the modules
    of teleosand.virtual are checked once, by the package (see its ``__init__``)."""
    imports = _imports()
    assert {top for _, _, top, _, _ in imports} >= {"matplotlib", "pygame", "trimesh", "sklearn"}
    for path, line, top, extra, _ in imports:
        where = f"{path.relative_to(ROOT)}:{line}"
        if path.parent.name == "virtual":
            assert extra is None or extra == "virtual", where
            continue
        assert extra == OPTIONAL[top], f"{where}: {top} outside optional_imports({OPTIONAL[top]!r})"


def test_extras_named_in_the_code_exist() -> None:
    used = set()
    for path in SRC.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (
                isinstance(node, ast.Call)
                and isinstance(node.func, ast.Name)
                and node.func.id in ("optional_imports", "require")
                and node.args
                and isinstance(node.args[0], ast.Constant)
            ):
                used.add(node.args[0].value)
    assert used
    assert used <= set(EXTRAS)


# ---------------------------------------------------------------- as a user meets them


@pytest.fixture
def without(monkeypatch: pytest.MonkeyPatch) -> Callable[..., None]:
    """Make packages unimportable, as in an install without their extra, for one test.

    teleosand modules that import optional packages are dropped from ``sys.modules`` too, so
    that they import again (and fail), with their attributes on their parent packages;
    everything is restored afterwards.
    """

    # Modules that import an optional package when they are imported, and the package that
    # checks the virtual environment's dependencies.
    importing = {_module_name(path) for path, _, _, _, top_level in _imports() if top_level}
    importing.add("teleosand.virtual")

    def block(*packages: str) -> None:
        for name in list(sys.modules):
            if name.partition(".")[0] in packages:
                monkeypatch.setitem(sys.modules, name, None)
            elif name in importing or name.startswith("teleosand.virtual."):
                monkeypatch.delitem(sys.modules, name)
                # `from .sim import plots` takes the package's attribute if it is there.
                parent, _, child = name.rpartition(".")
                if hasattr(sys.modules.get(parent), child):
                    monkeypatch.delattr(sys.modules[parent], child)
        for package in packages:
            monkeypatch.setitem(sys.modules, package, None)

    return block


def test_figures_without_matplotlib(without: Callable[..., None], tmp_path: Path) -> None:
    from teleosand import validation

    without("matplotlib")
    with pytest.raises(MissingExtraError, match=r"teleosand\[plots\]"):
        validation.write_figures([], tmp_path)


@pytest.mark.parametrize(
    ("blocked", "argv", "extra"),
    [
        ("fastapi", ["virtual", "--db", "{tmp}/x.sqlite"], "virtual"),
        ("pydantic", ["virtual", "--db", "{tmp}/x.sqlite"], "virtual"),
        ("matplotlib", ["analyze", "{tmp}/x.sqlite", "--out", "{tmp}/a"], "plots"),
        ("trimesh", ["curvature", "{tmp}/part.stl", "--at", "0mm,0mm"], "scan"),
        ("sklearn", ["fit-stationary", "{tmp}/speeds.csv", "--out", "{tmp}/d.json"], "fit"),
        ("pygame", ["teleop", "--sim", "--gamepad", "--out", "{tmp}/t"], "gamepad"),
        (
            "distributed",
            ["sweep", "table41-flat-force", "--grid", "seed=0", "--out", "{tmp}/s"],
            "sweep",
        ),
    ],
)
def test_the_command_line_names_the_missing_extra(
    blocked: str,
    argv: list[str],
    extra: str,
    without: Callable[..., None],
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
) -> None:
    (tmp_path / "x.sqlite").write_bytes(b"")
    (tmp_path / "part.stl").write_text("solid s\nendsolid s\n", encoding="utf-8")
    (tmp_path / "speeds.csv").write_text(
        "speed\n" + "\n".join(f"{0.01 * k}" for k in range(50)), encoding="utf-8"
    )
    without(blocked)
    code = main([a.format(tmp=tmp_path) for a in argv])
    err = capsys.readouterr().err.strip()
    assert code == EXIT_ENVIRONMENT, err
    assert err.count("\n") == 0  # one line
    assert err.startswith(f"teleosand {argv[0]}: ")
    assert f"pip install 'teleosand[{extra}]'" in err
