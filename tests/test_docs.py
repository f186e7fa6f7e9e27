"""The documentation: numpydoc sections on every public name, the design-file reference, the Sphinx site.

The site (docs/) is built with warnings as errors, as CI builds it; the test
skips, saying why, where Sphinx and its extensions are not installed (the
``test`` extra installs them).
"""

from __future__ import annotations

import importlib.util
import inspect
import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import tsfuzzy
from tsfuzzy.design import spec
from tsfuzzy.design.reference import design_file_reference, stale_descriptions, undocumented_keys
from tsfuzzy.exceptions import DesignFileError

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PUBLIC = [n for n in tsfuzzy.__all__ if n != "__version__"]
SPHINX_MISSING = [m for m in ("sphinx", "numpydoc", "myst_nb") if importlib.util.find_spec(m) is None]


def _section(doc: str, title: str) -> str | None:
    """The body of a numpydoc section, or None when the docstring has none."""
    m = re.search(rf"^{title}\n-{{{len(title)}}}\n(.*?)(?=^\S[^\n]*\n-{{3,}}\n|\Z)", doc, re.S | re.M)
    return m.group(1) if m else None


def _documented(body: str) -> set[str]:
    """The parameter names a Parameters section lists (``a, b : type`` lines)."""
    names = set()
    for line in body.splitlines():
        if line and not line[0].isspace():
            for name in line.split(" : ")[0].split(","):
                names.add(name.strip().lstrip("*"))
    return names


CALLABLES = [n for n in PUBLIC if callable(getattr(tsfuzzy, n))]  # data: a ``#:`` comment, checked below
#: the callables whose arguments a Parameters section describes (exceptions take a message; the classes that
#: are records of results document Attributes)
WITH_PARAMETERS = [n for n in CALLABLES
                   if not (inspect.isclass(getattr(tsfuzzy, n)) and issubclass(getattr(tsfuzzy, n), BaseException))
                   and _section(inspect.getdoc(getattr(tsfuzzy, n)) or "", "Parameters") is not None]


@pytest.mark.parametrize("name", CALLABLES)
def test_public_name_has_numpydoc_sections(name):
    obj = getattr(tsfuzzy, name)
    doc = inspect.getdoc(obj) or ""
    sections = [t for t in ("Parameters", "Attributes") if _section(doc, t) is not None]
    assert sections, f"tsfuzzy.{name}: no numpydoc Parameters (or, for a class, Attributes) section"
    if not inspect.isclass(obj):
        assert "Parameters" in sections, f"tsfuzzy.{name}: a function needs a Parameters section"
        assert _section(doc, "Returns") is not None, f"tsfuzzy.{name}: no Returns section"


def test_functions_document_parameters():
    assert {"certify", "synthesize", "simulate", "sector_model", "local_model"} <= set(WITH_PARAMETERS)


@pytest.mark.parametrize("name", WITH_PARAMETERS)
def test_every_parameter_is_documented(name):
    """Each argument of the signature is in the Parameters section (``synthesize`` once said "those of certify")."""
    obj = getattr(tsfuzzy, name)
    body = _section(inspect.getdoc(obj) or "", "Parameters")
    params = [p for p, v in inspect.signature(obj).parameters.items()
              if v.kind not in (v.VAR_POSITIONAL, v.VAR_KEYWORD)]
    missing = [p for p in params if p not in _documented(body)]
    assert not missing, f"tsfuzzy.{name}: parameters not in its Parameters section: {missing}"


def test_public_data_is_documented():
    """``RELAXATIONS`` and ``CERTIFICATE_SCHEMA`` carry a ``#:`` comment where they are defined."""
    homes = {"RELAXATIONS": ROOT / "tsfuzzy/lmi/relaxations.py",
             "CERTIFICATE_SCHEMA": ROOT / "tsfuzzy/certificates/core/certificate_schema.py"}
    data = [n for n in PUBLIC if not callable(getattr(tsfuzzy, n))]
    assert sorted(data) == sorted(homes), f"public data names changed: {data}; say where each is documented"
    for name, path in homes.items():
        assert re.search(rf"^#: .+\n(#: .*\n)*{name}\b", path.read_text(), re.M), f"{name}: no #: comment"


def test_design_file_reference_describes_exactly_the_loaders_keys():
    assert undocumented_keys() == [], "keys the loader accepts without a description in tsfuzzy/design/reference.py"
    assert stale_descriptions() == [], "descriptions of keys the loader no longer accepts"


def _tables(text: str) -> dict[str, set[str]]:
    """{table: keys} as the rendered reference lists them ("" the top level)."""
    out: dict[str, set[str]] = {}
    table = None
    for line in text.splitlines():
        if line.startswith("#"):  # a section: a table's, or another (its rows are not keys)
            m = re.match(r"#+ (top level|\[(\w+)\])$", line)
            table = (m.group(2) or "") if m else None
            if table is not None:
                out[table] = set()
        elif table is not None and (k := re.match(r"\| `(\w+)` \|", line)):
            out[table].add(k.group(1))
    return out


def test_every_key_of_the_shipped_designs_is_in_the_reference():
    """The keys the shipped designs use (facts from designs/, not from the loader) are listed in their tables."""
    listed = _tables(design_file_reference())
    files = sorted((ROOT / "designs").glob("*.toml"))
    assert len(files) >= 10
    used: set[tuple[str, str]] = set()
    for path in files:
        raw = tomllib.loads(path.read_text())
        for key, value in raw.items():
            used.add(("", key))
            if isinstance(value, dict):
                used.update((key, k) for k in value)
    missing = sorted((t, k) for t, k in used if k not in listed.get(t, ()))
    assert not missing, f"keys of designs/*.toml missing from the reference: {missing}"
    assert {"plant", "model", "gains", "certificate", "validation", "reference", "robustness"} <= set(listed)


def test_reference_lists_what_the_loader_accepts_and_no_more(tmp_path):
    """Every listed key is one the loader accepts; a key not listed is refused."""
    listed = _tables(design_file_reference())
    for table, keys in spec.ALLOWED.items():
        assert listed[table] == set(keys), table
    base = (ROOT / "designs/pendulum_pdc.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(base.replace("[gains]", "[gains]\nnot_a_key = 1", 1))
    with pytest.raises(DesignFileError, match="not_a_key"):
        spec.load_design(bad)
    assert "not_a_key" not in design_file_reference()


def test_reference_lists_the_allowed_values():
    text = design_file_reference()
    gains = text.split("## [gains]")[1].split("\n## ")[0]
    for value in ("rulewise-lqr", "synthesis", "guaranteed-cost", "wtg1996", "polya", "fuzzy"):
        assert f'"{value}"' in gains
    validation = text.split("## [validation]")[1].split("\n## ")[0]
    for value in ("lsoda", "radau", "rk4"):
        assert f'"{value}"' in validation


@pytest.mark.skipif(bool(SPHINX_MISSING), reason=f"the docs tools are not installed ({', '.join(SPHINX_MISSING)}"
                    "); pip install -e '.[test]' installs them")
def test_docs_site_builds_without_warnings(tmp_path):
    out = tmp_path / "html"
    proc = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q",
                           str(DOCS), str(out), "-d", str(tmp_path / "doctrees")],
                          capture_output=True, text=True, timeout=400, cwd=ROOT)
    assert proc.returncode == 0, f"sphinx-build -W failed:\n{proc.stderr[-6000:]}"
    pages = {p.relative_to(out).as_posix() for p in out.rglob("*.html")}
    expected = {"index.html", "getting-started.html", "design-file.html", "cli.html", "api.html", "design.html",
                "notebooks.html", "guide/index.html"}
    expected |= {f"guide/{p.stem}.html" for p in (DOCS / "guide").glob("*.md")}
    expected |= {f"notebooks/{p.stem}.html" for p in (ROOT / "notebooks").glob("*.ipynb")}
    assert expected <= pages, f"pages missing: {sorted(expected - pages)}"
    assert len(list((ROOT / "notebooks").glob("*.ipynb"))) >= 6
    api = (out / "api.html").read_text()
    missing = [n for n in PUBLIC if f'id="tsfuzzy.{n}"' not in api]
    assert not missing, f"public names without an entry in the API reference: {missing}"
    reference = (out / "design-file.html").read_text()
    for table, keys in spec.ALLOWED.items():
        for key in keys:
            assert f"<code class=\"docutils literal notranslate\"><span class=\"pre\">{key}</span></code>" in reference, \
                (table, key)
    cli = (out / "cli.html").read_text()
    for command in ("design", "verify", "paper"):
        assert f"usage: tsfuzzy {command}" in cli
    assert "Parameters" in api and "Returns" in api  # numpydoc rendered the sections
    for path in (ROOT / "notebooks").glob("*.ipynb"):  # the figures stored with a notebook appear on its page
        cells = json.loads(path.read_text())["cells"]
        figures = sum("image/png" in o.get("data", {}) for c in cells for o in c.get("outputs", []))
        page = (out / "notebooks" / f"{path.stem}.html").read_text()
        assert page.count("<img") >= figures, f"{path.name}: {figures} stored figures, fewer on its page"
