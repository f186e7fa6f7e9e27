"""Issue 26 items 3 and 4: a report read at a glance, and a certified but useless design said to be so.

The numbers are recomputed here from certificate.json (the certified set's extents from P and the level, the
gains' norms), and the HTML page is measured in headless chromium at 1280 px (its DOM, not the report's text).
"""

import json
import re
import shutil
import subprocess
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tsfuzzy.certificates.core.caveats import set_is_empty
from tsfuzzy.cli.main import main

HERE = Path(__file__).resolve().parent
DESIGNS = HERE.parents[0] / "designs"

#: The Van der Pol design of the issue: decay rate 50 with the actuator clipped at |u| <= 1, on a 1.5 x 2 box.
_VDP = '''
name = "vdp_useless"
description = "Van der Pol, decay rate 50 with |u| <= 1: certified, but for starts no one would use."

[plant]
factory = "vdp_plant:build"

[model]
type = "sector"
region = {x1 = [-1.5, 1.5], x2 = [-2.0, 2.0]}

[gains]
method = "synthesis"
decay_rate = 50.0
saturation = 1.0

[validation]
t_final = 1.0
'''


@pytest.fixture(scope="module")
def vdp(tmp_path_factory):
    """The design run through the command line: (exit code, certificate.json, report.md, the design file)."""
    root = tmp_path_factory.mktemp("vdp")
    shutil.copy(HERE / "vdp_plant.py", root / "vdp_plant.py")
    (root / "vdp.toml").write_text(_VDP)
    code = main(["design", str(root / "vdp.toml"), "--out", str(root / "o")])
    doc = json.loads((root / "o" / "certificate.json").read_text())
    return code, doc, (root / "o" / "report.md").read_text(), root / "vdp.toml"


def test_a_certified_but_useless_design_says_so(vdp):
    """|x1| <= 3e-4 inside |x1| <= 1.5 and ||K|| ~ 1.2e4 against a plant whose own scale is 1/s: both said."""
    code, doc, report, _ = vdp
    assert doc["verified"] is True and code == 0  # the certificate is true: the caveats say what it is worth
    line = doc["verdict"]["line"]
    c = doc["region_of_attraction"]["level"]
    Q = np.linalg.inv(np.array(doc["P"]))
    extents = {s: float(np.sqrt(c * Q[i, i])) for i, s in enumerate(doc["state_names"])}  # max |x_i| on x^T P x <= c
    assert extents["x1"] < 1e-3 * 1.5 and extents["x2"] < 1e-2 * 2.0
    m = re.search(r"certified set: \|x1\| <= ([0-9.e+-]+) \(([0-9.e+-]+) % of the model's ([0-9.]+)\), "
                  r"\|x2\| <= ([0-9.e+-]+) \(([0-9.e+-]+) % of the model's ([0-9.]+)\)", line)
    assert m, line
    assert float(m.group(1)) == pytest.approx(extents["x1"], rel=5e-3)
    assert float(m.group(2)) == pytest.approx(100 * extents["x1"] / 1.5, rel=5e-3) and float(m.group(3)) == 1.5
    assert float(m.group(4)) == pytest.approx(extents["x2"], rel=5e-3)
    assert float(m.group(5)) == pytest.approx(100 * extents["x2"] / 2.0, rel=5e-3) and float(m.group(6)) == 2.0
    assert "caveats: the certified set is a sliver of the model's region" in line
    K = np.array(doc["gains"])
    knorm = max(np.linalg.norm(Kj, 2) for Kj in K)
    assert knorm > 1e4
    gain = re.search(r"\|\|K\|\| = ([0-9.e+]+)", line)
    assert gain and float(gain.group(1)) == pytest.approx(knorm, rel=5e-3)
    # the report's summary says it first, in plain words, with what to do
    top = report[: report.index("## What was designed")]
    assert "Certified set (the starts it covers)" in top and "sliver" in top and top.count("*What to do:*") >= 2
    # its math as LaTeX for the page (MathML there), the terminal's plain text left to the verdict line
    assert "$\\lVert K\\rVert$ = " in top and "||K||" not in top and "||K||" in line


def test_plain_text_math_becomes_mathml_on_the_page():
    """||K||, x^T P x, |lambda| of the library's sentences: the norm bars U+2016, the transpose U+22A4 (by hand)."""
    from tsfuzzy._markdown import render_html, tex_fragments

    html = render_html(tex_fragments("||K|| = 2 and x^T P x <= 1 and e^T P_final e, |lambda| = 3, |x1| <= 4"))
    assert html.count("<math") == 4 and html.count("&#x02016;") == 2 and html.count("&#x022A4;") == 2
    assert "|x1| ≤ 4" in html  # an absolute value of a state stays text


def test_an_empty_certified_set_is_not_certified(vdp):
    """A region of attraction of level 0 is the origin alone: the verdict says NOT certified."""
    from tsfuzzy.design.pipeline import run_design
    from tsfuzzy.design.spec import load_design

    result = run_design(load_design(vdp[3]))
    cert = result.certificate
    roa = {**cert.region_of_attraction, "level": 0.0, "extents": {k: 0.0 for k in cert.region_of_attraction["extents"]}}
    empty = replace(cert, region_of_attraction=roa, saturation={**cert.saturation, "level": 0.0})
    assert set_is_empty(empty) and not set_is_empty(cert)
    line = replace(result, certificate=empty).verdict_line()
    assert line.startswith("NOT certified: the certified set is empty")


def _chromium():
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("chromium is not installed (CI installs it: .ci/run)")
    return browser


#: Measured in the page once it has loaded: written into the DOM, read back from --dump-dom.
_MEASURE = ("<script>window.addEventListener('load',function(){var d=document.documentElement,b=document.body,"
            "q=document.querySelector('blockquote').getBoundingClientRect(),w=0;"
            "for(var t of document.querySelectorAll('table')){w=Math.max(w,t.getBoundingClientRect().right);}"
            "b.setAttribute('data-measured',JSON.stringify({scroll:d.scrollWidth,inner:window.innerWidth,"
            "summary_bottom:q.bottom,table_right:w,math:document.querySelectorAll('math').length,"
            "math_width:document.querySelector('math').getBoundingClientRect().width}));});</script>")


def test_the_report_reads_at_a_glance_in_a_browser_at_1280_px(tmp_path):
    """lugre_saturated's page at 1280 x 800: no horizontal page scroll, the summary above the fold, math rendered."""
    browser = _chromium()
    assert main(["design", str(DESIGNS / "lugre_saturated.toml"), "--out", str(tmp_path)]) == 0
    page = (tmp_path / "report.html").read_text()
    assert "http://" not in page.replace("http://www.w3.org/1998/Math/MathML", "") and "https://" not in page
    (tmp_path / "measured.html").write_text(page.replace("</head>", _MEASURE + "</head>"))
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tmp_path / 'profile'}", "--window-size=1280,800"]
    dom = subprocess.run([browser, *flags, "--virtual-time-budget=5000", "--dump-dom",
                          (tmp_path / "measured.html").as_uri()], capture_output=True, text=True, timeout=120).stdout
    m = re.search(r'data-measured="([^"]+)"', dom)
    assert m, dom[:500]
    got = json.loads(m.group(1).replace("&quot;", '"'))
    assert got["scroll"] <= got["inner"], got  # no horizontal scroll of the page
    assert got["table_right"] <= got["inner"], got  # every table fits (a wide one scrolls inside its box)
    assert 0 < got["summary_bottom"] <= 800, got  # the summary is above the fold
    assert got["math"] >= 3 and got["math_width"] > 0, got  # MathML rendered, from the page alone
    top = dom[: dom.index("<h2")]
    assert "2.50 mm" in top and "45.0 mm/s" in top and "±100 V" in top  # the guarantee, with units
