"""The wheel, built from this checkout and installed with its own files only, carries and runs what it ships.

The wheel is built from a copy of the files a build reads (so no ``build/``
folder lands in the clone) with pip, installed with ``pip install --no-deps
--target DIR`` and run from a folder outside the clone with ``PYTHONPATH=DIR``:
the venv's site-packages gives the dependencies, DIR gives tsfuzzy (the test
checks that the imported copy is DIR's, not the clone's). The facts checked
come from the clone's files and the wheel's zip listing: every source file,
``py.typed``, the LICENSE and every ``designs/*.toml`` are in the wheel, byte
for byte; a shipped design runs by name; ``tsfuzzy designs`` names every
shipped file with the start of its own description.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: What a build of the wheel reads (pyproject.toml's package-dir maps tsfuzzy.designs to designs/).
BUILD_INPUTS = ("pyproject.toml", "README.md", "LICENSE", "tsfuzzy", "designs")
FAST_DESIGN = "pendulum_pdc"  # about 5 s here


def _setuptools_builds_here() -> bool:
    """Whether this interpreter's setuptools meets the build-system requirement (>= 77), so no index is needed."""
    try:
        import setuptools
    except ImportError:
        return False
    major = setuptools.__version__.split(".")[0]
    return major.isdigit() and int(major) >= 77


def _run(argv, cwd, env=None, timeout=300) -> subprocess.CompletedProcess:
    return subprocess.run([str(a) for a in argv], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """(source copy, wheel path, install folder)."""
    base = tmp_path_factory.mktemp("packaging")
    src = base / "src"
    src.mkdir()
    for name in BUILD_INPUTS:
        item = ROOT / name
        if item.is_dir():
            shutil.copytree(item, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(item, src / name)
    # pip builds in an isolated environment with setuptools from the index, unless this one is recent enough
    isolation = [] if not _setuptools_builds_here() else ["--no-build-isolation"]
    p = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", *isolation, "-w", base / "dist", src],
             cwd=base)
    assert p.returncode == 0, p.stdout + p.stderr
    (wheel,) = (base / "dist").glob("tsfuzzy-*.whl")
    target = base / "site"
    p = _run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", target, wheel], cwd=base)
    assert p.returncode == 0, p.stdout + p.stderr
    return src, wheel, target


@pytest.fixture(scope="module")
def outside(tmp_path_factory, built):
    """(cwd, env): a folder outside the clone and an environment importing tsfuzzy from the install only."""
    cwd = tmp_path_factory.mktemp("elsewhere")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP")}
    env["PYTHONPATH"] = str(built[2])
    return cwd, env


def test_the_wheel_holds_every_source_file_the_license_py_typed_and_every_design(built):
    src, wheel, _ = built
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        for py in (src / "tsfuzzy").rglob("*.py"):
            arc = py.relative_to(src).as_posix()
            assert arc in names, f"{arc} is not in the wheel (a package missing from pyproject's packages?)"
        assert "tsfuzzy/py.typed" in names
        licenses = [n for n in names if ".dist-info/" in n and n.rsplit("/", 1)[-1] == "LICENSE"]
        assert len(licenses) == 1, sorted(names)
        assert z.read(licenses[0]) == (ROOT / "LICENSE").read_bytes()
        designs = sorted((ROOT / "designs").glob("*.toml"))
        assert designs
        for f in designs:
            assert z.read(f"tsfuzzy/designs/{f.name}") == f.read_bytes(), f.name
        assert {n for n in names if n.startswith("tsfuzzy/designs/")} == {f"tsfuzzy/designs/{f.name}"
                                                                         for f in designs}
        metadata = z.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "License-Expression: BSD-3-Clause" in metadata
    assert "Classifier: Typing :: Typed" in metadata


def test_the_installed_copy_is_the_one_imported(built, outside):
    cwd, env = outside
    p = _run([sys.executable, "-c", "import tsfuzzy; print(tsfuzzy.__file__)"], cwd=cwd, env=env)
    assert p.returncode == 0, p.stderr
    imported = Path(p.stdout.strip()).resolve()
    assert imported.is_relative_to(built[2].resolve()), imported
    assert not imported.is_relative_to(ROOT)


def test_a_shipped_design_runs_by_name_outside_the_clone(outside):
    cwd, env = outside
    assert not (cwd / "designs").exists()
    p = _run([sys.executable, "-m", "tsfuzzy", "design", FAST_DESIGN, "--out", "o"], cwd=cwd, env=env)
    assert p.returncode == 0, p.stdout + p.stderr
    assert (cwd / "o" / "report.md").is_file() and (cwd / "o" / "certificate.json").is_file()


def test_the_installed_script_lists_every_shipped_design(built, outside):
    cwd, env = outside
    script = built[2] / "bin" / "tsfuzzy"
    assert script.is_file()
    p = _run([script, "designs"], cwd=cwd, env=env, timeout=120)
    assert p.returncode == 0, p.stderr
    lines = dict(line.split(None, 1) for line in p.stdout.splitlines() if line.strip())
    files = {f.stem: f for f in (ROOT / "designs").glob("*.toml")}
    assert set(lines) == set(files)
    for name, text in lines.items():
        description = " ".join(tomllib.loads(files[name].read_text())["description"].split())
        assert text.strip() and description.startswith(text.strip()), name
