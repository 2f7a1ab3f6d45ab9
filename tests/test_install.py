"""A clean install without extras: `pip install .` in a new venv, as a user would.

The core (numpy, scipy, numba, tqdm) must be enough for the main job: ``teleosand validate``
runs and prints its table, and skips the figures with one line naming ``[plots]``; a feature
whose extra is missing exits 3 with one line naming it. Slow (it downloads numba and scipy
unless pip's cache has them); CI runs it with the other slow tests.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import venv
from pathlib import Path

import pytest

import teleosand

ROOT = Path(__file__).resolve().parents[1]

#: Distributions that only an extra may bring (their PyPI names, normalised).
OPTIONAL = {
    "matplotlib", "fastapi", "uvicorn", "websockets", "pydantic", "starlette", "pygame",
    "trimesh", "pypcd4", "charset-normalizer", "scikit-learn", "cyclonedds", "rosbags",
}  # fmt: skip

pytestmark = pytest.mark.slow


def _run(
    args: list[str | Path], cwd: Path, timeout: float = 900
) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(a) for a in args], cwd=cwd, capture_output=True, text=True, timeout=timeout
    )


def _copy_sources(into: Path) -> Path:
    """The files a source distribution holds, so that the build leaves the checkout alone."""
    into.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    shutil.copytree(ROOT / "src", into / "src", ignore=ignore)
    for name in ("pyproject.toml", "README.md", "LICENSE", "CITATION.cff", "MANIFEST.in"):
        if (ROOT / name).exists():
            shutil.copy2(ROOT / name, into / name)
    return into


@pytest.fixture(scope="module")
def core_venv(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A venv holding teleosand installed from its sources with no extras."""
    tmp = tmp_path_factory.mktemp("install")
    source = _copy_sources(tmp / "teleosand")
    env = tmp / "venv"
    venv.EnvBuilder(with_pip=True, clear=True).create(env)
    done = _run([env / "bin" / "python", "-m", "pip", "install", "--quiet", "."], cwd=source)
    assert done.returncode == 0, done.stdout + done.stderr
    return env


def test_the_core_install_holds_no_optional_package(core_venv: Path) -> None:
    done = _run([core_venv / "bin" / "python", "-m", "pip", "list", "--format=json"], core_venv)
    assert done.returncode == 0, done.stderr
    installed = {d["name"].lower().replace("_", "-"): d["version"] for d in json.loads(done.stdout)}
    print("pip list:", ", ".join(f"{k} {v}" for k, v in sorted(installed.items())))
    assert "teleosand" in installed
    assert {"numpy", "scipy", "numba", "tqdm"} <= set(installed)
    assert not OPTIONAL & set(installed)


def test_validate_runs_without_plots(core_venv: Path, tmp_path: Path) -> None:
    done = _run([core_venv / "bin" / "teleosand", "validate", "--no-progress"], cwd=tmp_path)
    print(done.stdout)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "8 of 8 cells within 3 % of the thesis." in done.stdout
    (skipped,) = [line for line in done.stdout.splitlines() if "figures" in line]
    assert skipped.startswith("figures skipped: ")
    assert "pip install 'teleosand[plots]'" in skipped
    assert not (tmp_path / "out").exists()  # nothing half-written


def test_virtual_without_its_extra_exits_3(core_venv: Path, tmp_path: Path) -> None:
    done = _run(
        [core_venv / "bin" / "teleosand", "virtual", "--db", "x.sqlite"], cwd=tmp_path, timeout=120
    )
    print(f"exit {done.returncode}: {done.stderr}", end="")
    assert done.returncode == 3
    assert done.stderr.count("\n") == 1, done.stderr  # one line, no traceback
    assert done.stderr.startswith("teleosand virtual: ")
    assert "pip install 'teleosand[virtual]'" in done.stderr


def test_version_of_the_installed_package(core_venv: Path) -> None:
    done = _run([core_venv / "bin" / "teleosand", "--version"], cwd=core_venv)
    assert done.stdout.strip() == f"teleosand {teleosand.__version__}"
    code = "import importlib.metadata as m; print(m.version('teleosand'))"
    meta = _run([core_venv / "bin" / "python", "-c", code], cwd=core_venv)
    assert meta.stdout.strip() == teleosand.__version__
