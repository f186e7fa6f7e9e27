"""``python -m tsfuzzy`` is the ``tsfuzzy`` command line: same version, same exit codes; the shipped designs by name."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import tsfuzzy

SHIPPED = {f.stem: f for f in (Path(__file__).resolve().parents[1] / "designs").glob("*.toml")}


def _run(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tsfuzzy", *args], capture_output=True, text=True, timeout=120,
                          cwd=cwd)


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    return lines[0]


def test_version_is_the_package_version():
    out = _run("--version")
    assert out.returncode == 0
    assert tsfuzzy.__version__ in out.stdout + out.stderr


def test_missing_file_is_bad_input(tmp_path):
    out = _run("verify", str(tmp_path / "nowhere.json"))
    assert out.returncode == 2
    assert "nowhere.json" in out.stderr


def test_designs_lists_every_shipped_file_with_the_start_of_its_description(tmp_path):
    out = _run("designs", cwd=tmp_path)  # from a folder with no designs/ in it
    assert out.returncode == 0, out.stderr
    lines = [ln.split(None, 1) for ln in out.stdout.splitlines() if ln.strip()]
    assert [name for name, _ in lines] == sorted(SHIPPED)
    for name, text in lines:
        description = " ".join(tomllib.loads(SHIPPED[name].read_text())["description"].split())
        assert description.startswith(text.strip()) and len(text.strip()) > 20, name


def test_a_name_that_is_neither_a_file_nor_shipped_is_bad_input_listing_the_shipped_names(tmp_path):
    for arg in ("no_such_design", "no_such_design.toml", str(tmp_path / "pendulum_pdc.toml")):
        out = _run("design", arg, "--out", str(tmp_path / "o"), cwd=tmp_path)
        line = _one_line(out.stderr)
        assert out.returncode == 2 and line.startswith("tsfuzzy: error: ") and arg in line, line
        assert all(name in line for name in SHIPPED), line
    assert not (tmp_path / "o" / "report.md").exists()


def test_a_file_in_the_working_directory_wins_over_a_shipped_name(tmp_path):
    (tmp_path / "pendulum_pdc").write_text("name = [\n")  # not TOML: refused by name, so it was read
    out = _run("design", "pendulum_pdc", "--out", str(tmp_path / "o"), cwd=tmp_path)
    assert out.returncode == 2 and "pendulum_pdc: not valid TOML" in _one_line(out.stderr)


def test_design_help_points_to_the_design_file_reference():
    out = _run("design", "--help")
    assert out.returncode == 0
    text = " ".join(out.stdout.split())
    assert "docs/design-file.md" in text and "tsfuzzy.design.spec" in text and "tsfuzzy designs --reference" in text


def test_designs_reference_prints_every_key_the_loader_accepts():
    from tsfuzzy.design.spec import ALLOWED

    out = _run("designs", "--reference")
    assert out.returncode == 0
    for table, keys in ALLOWED.items():
        for key in keys:
            if table:  # (top-level keys name the tables themselves)
                assert f"`{key}`" in out.stdout, (table, key)
