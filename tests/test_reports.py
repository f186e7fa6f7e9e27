"""Reports for any plant (issue 11): one Markdown source, rendered once to HTML, tables that parse.

The user's plant here is a mass-spring-damper with a hardening (cubic) spring,
m q'' = -k1 q - k3 q^3 - c q' + f, defined in Python and taken through
NonlinearPlant -> QuasiLPV -> sector_model -> synthesize. The checks read the
written files with markdown-it's own token stream (not the report's code), count
significant digits with their own regular expression, and compare the tables'
numbers with matrices computed here by hand.
"""

import base64
import json
import re
from dataclasses import replace

import numpy as np
import pytest
from markdown_it import MarkdownIt

import tsfuzzy as tsf
from tsfuzzy.cli.main import main

M, C, K1, K3 = 1.0, 0.5, 1.0, 2.0
Q_MAX, W_MAX = 1.5, 3.0
UNITS = {"q": "m", "w": "m/s", "f": "N"}


def _plant():
    def f(t, x, u):
        q, w = x[..., 0], x[..., 1]
        return np.stack([w, (-K1 * q - K3 * q ** 3 - C * w + u[..., 0]) / M], axis=-1)

    return tsf.NonlinearPlant(f, ["q", "w"], ["f"])


def _model():
    theta = tsf.SchedulingVariable("q2", lambda x: x[..., 0] ** 2, ("q",))
    lpv = tsf.QuasiLPV(A0=[[0.0, 1.0], [-K1 / M, -C / M]], B0=[[0.0], [1.0 / M]],
                       A_terms=[[[0.0, 0.0], [-K3 / M, 0.0]]], B_terms=[[[0.0], [0.0]]], scheduling=[theta],
                       state_names=("q", "w"), input_names=("f",))
    return tsf.sector_model(lpv, {"q": (-Q_MAX, Q_MAX), "w": (-W_MAX, W_MAX)})


@pytest.fixture(scope="module")
def user_design():
    ts = _model()
    design = tsf.synthesize(ts, decay_rate=0.5, input_bound=20.0, phi=1.0)
    assert design.verified
    plant = _plant()
    pdc = tsf.PDC(ts, design.gains)
    sims = [tsf.simulate(plant, pdc, 6.0, x0=x0) for x0 in ([1.0, 0.0], [0.0, 2.5])]
    sims.append(tsf.simulate(plant, pdc, 6.0, x0=[[-1.2, 1.0], [0.5, -1.0]]))  # a batch of two
    return ts, design, sims


@pytest.fixture(scope="module")
def user_report(user_design, tmp_path_factory):
    ts, design, sims = user_design
    out = tmp_path_factory.mktemp("msd")
    files = tsf.write_report(design, out, simulations=sims, title="Cubic-spring mass", units=UNITS)
    return out, files


# --- independent readers -----------------------------------------------------------------------
def _parser():
    return MarkdownIt("commonmark").enable("table")


def _tables(text):
    """Every table as (source lines, header cells, body rows of cells), read from markdown-it's tokens."""
    tokens = _parser().parse(text)
    lines = text.splitlines()
    out = []
    for k, tok in enumerate(tokens):
        if tok.type != "table_open":
            continue
        src = lines[tok.map[0]:tok.map[1]]
        rows, row, in_head = [], None, False
        head = []
        for t in tokens[k + 1:]:
            if t.type == "table_close":
                break
            if t.type == "thead_open":
                in_head = True
            elif t.type == "thead_close":
                in_head = False
            elif t.type == "tr_open":
                row = []
            elif t.type == "inline" and row is not None:
                row.append(t.content)
            elif t.type == "tr_close":
                (head.extend(row) if in_head else rows.append(row))
                row = None
        out.append((src, head, rows))
    return out


def _raw_cells(line):
    """Cells of a source line split at unescaped pipes (what a GFM renderer sees)."""
    return [c for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]


_NUM = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def _significant_digits(token):
    mant = re.split("[eE]", token)[0].lstrip("+-")
    digits = mant.replace(".", "").lstrip("0")
    return len(digits) if "." in mant else len(digits.rstrip("0"))


def _check_tables_and_numbers(text):
    tables = _tables(text)
    assert tables, "no table in the report"
    n_rows = 0
    for src, head, rows in tables:
        assert len(src) == len(rows) + 2, f"a table lost lines: {src[:3]}"  # header, delimiter, body rows
        for line in [src[0], *src[2:]]:
            assert len(_raw_cells(line)) == len(head), f"row with {len(_raw_cells(line))} cells under a header " \
                                                       f"of {len(head)}: {line}"
        assert all(len(r) == len(head) for r in rows)
        n_rows += len(rows)
    # every pipe-started line of the file is a row of some table (no table fell apart into paragraphs)
    piped = [ln for ln in text.splitlines() if ln.startswith("|")]
    assert len(piped) == sum(len(src) for src, _, _ in tables)
    prose = re.sub(r"!\[[^\]]*\]\([^)]*\)", "", text)
    long = [t for t in _NUM.findall(prose) if _significant_digits(t) > 6]
    assert not long, f"numbers with more than 6 significant digits: {long[:5]}"
    return tables


def _find_table(tables, first_header):
    found = [t for t in tables if t[1] and t[1][0] == first_header]
    assert found, f"no table headed {first_header!r}"
    return found[0]


# --- the user's plant ------------------------------------------------------------------------------
def test_user_plant_gets_report_html_and_json(user_design, user_report):
    ts, design, sims = user_design
    out, files = user_report
    for name in ("report.md", "report.html", "certificate.json", "response.png", "region_of_attraction.png",
                 "memberships.png"):
        assert files[name] == out / name and (out / name).stat().st_size > 0
    doc = json.loads((out / "certificate.json").read_text())
    assert doc["verified"] is True and doc["state_names"] == ["q", "w"]
    # the file's P and gains satisfy the vertex conditions computed here from the physics, not from the model
    P, K = np.array(doc["P"]), np.array(doc["gains"])
    A = [np.array([[0.0, 1.0], [-K1 / M, -C / M]]), np.array([[0.0, 1.0], [-(K1 + K3 * Q_MAX ** 2) / M, -C / M]])]
    B = np.array([[0.0], [1.0 / M]])
    assert np.linalg.eigvalsh(P).min() > 0
    alpha = doc["decay_rate"]
    for j in range(2):
        Acl = A[j] - B @ K[j]
        assert np.linalg.eigvalsh(Acl.T @ P + P @ Acl + 2 * alpha * P).max() < 0


def test_report_reads_verdict_first_with_tables_that_parse(user_design, user_report):
    ts, design, sims = user_design
    out, _ = user_report
    text = (out / "report.md").read_text()
    lines = [ln for ln in text.splitlines() if ln.strip()]
    assert lines[0] == "# Cubic-spring mass"
    assert lines[1] == "## Certificate: CERTIFIED"
    assert lines[2].startswith("**Verdict: certified.**") and lines[3].startswith("**Scope:** the plant")
    tables = _check_tables_and_numbers(text)
    # P as a 2 x 2 table with units in its headers; its numbers are the file's P to 4 significant digits
    src, head, rows = _find_table(tables, "P")
    assert head == ["P", "q [m]", "w [m/s]"] and [r[0] for r in rows] == ["q [m]", "w [m/s]"]
    P = np.array(json.loads((out / "certificate.json").read_text())["P"])
    np.testing.assert_allclose([[float(c) for c in r[1:]] for r in rows], P, rtol=5e-4)
    # the gains: one row per rule, one column per state, in N per state unit
    src, head, rows = _find_table(tables, "rule: input")
    assert head[1:] == ["q [N/m]", "w [N/(m/s)]"] and len(rows) == 2
    np.testing.assert_allclose([[float(c) for c in r[1:]] for r in rows], np.asarray(design.gains)[:, 0, :],
                               rtol=5e-4)
    # each rule as [A_j | B_j]: the second vertex is the stiffest spring, k1 + k3 q_max^2
    stiff = [t for t in tables if t[1][0] == "d/dt" and abs(float(t[2][1][1]) + (K1 + K3 * Q_MAX ** 2) / M) < 1e-9]
    assert len(stiff) == 1 and stiff[0][1] == ["d/dt", "q [m]", "w [m/s]", "f [N]"]
    # a pipe inside a cell is escaped and survives as text: "max |f| on the ellipsoid" is one cell
    src, head, rows = _find_table(tables, "item")
    cells = {r[0]: r[1] for r in rows}
    assert "max |f| on the ellipsoid" in cells and cells["max |f| on the ellipsoid"].endswith("N (asked <= 20 N)")
    # runs: the batch was split, four runs, each with its start and its peak force in newtons
    src, head, rows = _find_table(tables, "run")
    assert len(rows) == 4 and "peak |f| [N]" in head
    peaks = [float(np.max(np.abs(s.u))) for s in sims[:2]] + list(np.max(np.abs(sims[2].u), axis=(1, 2)))
    np.testing.assert_allclose([float(r[head.index("peak |f| [N]")]) for r in rows], peaks, rtol=5e-4)
    assert "does nothing useful" not in text


def test_html_is_the_markdown_rendered_with_figures_embedded(user_report):
    out, files = user_report
    page = (out / "report.html").read_text()
    text = (out / "report.md").read_text()
    assert "<pre" not in page and "```" not in text
    assert page.count("<table>") == len(_tables(text))
    assert "<h1>Cubic-spring mass</h1>" in page
    imgs = re.findall(r'<img src="data:image/png;base64,([^"]+)"', page)
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert len(imgs) == len(pngs) == 3
    assert sorted(base64.b64decode(b) for b in imgs) == sorted((out / n).read_bytes() for n in pngs)
    assert "data-images-total" in page  # the browser test's counter


def test_figures_have_legends_units_and_the_input_limit(user_design):
    from tsfuzzy.reports.figures import response_figure

    ts, design, _ = user_design
    plant, pdc = _plant(), tsf.PDC(ts, design.gains)
    sims = [tsf.simulate(plant, pdc, 3.0, x0=[1.4, 0.0], u_max=2.0), tsf.simulate(plant, pdc, 3.0, x0=[0.0, 1.0])]
    fig = response_figure(sims, ["a", "b"], units=UNITS, input_names=("f",), u_limit=[2.0])
    q_ax, w_ax, f_ax = fig.axes
    assert [ax.get_ylabel() for ax in fig.axes] == ["q [m]", "w [m/s]", "f [N]"]
    shown = {}  # legend text -> colour of its handle, over every panel
    for ax in fig.axes:
        if ax.get_legend() is not None:
            for h, t in zip(ax.get_legend().legend_handles, ax.get_legend().get_texts()):
                shown[t.get_text()] = h.get_color()
    assert {"a", "b", "actuator limit +-2 N"} <= set(shown)
    for ax in fig.axes:  # every curve is named by a legend, with its colour
        constants = {float(ln.get_ydata()[0]): ln for ln in ax.lines if np.ptp(np.asarray(ln.get_ydata())) == 0}
        for ln in ax.lines:
            label = ln.get_label()
            if label.startswith("_"):  # only the mirror -c of a named limit line +c may go unnamed
                c = float(ln.get_ydata()[0])
                assert np.ptp(np.asarray(ln.get_ydata())) == 0 and constants[-c].get_label() in shown
            else:
                assert label in shown and shown[label] == ln.get_color()
    flat = sorted(float(ln.get_ydata()[0]) for ln in f_ax.lines
                  if np.ptp(np.asarray(ln.get_ydata(), dtype=float)) == 0)
    assert flat == [-2.0, 2.0]  # the actuator's limit, both signs
    assert max(np.max(np.abs(s.u)) for s in sims[:1]) <= 2.0 + 1e-12


def test_controller_that_does_nothing_is_named(tmp_path, user_design):
    """A gain a million times too small: asked to move to q = 0.5, the mass never leaves 0."""
    ts, design, _ = user_design
    plant = _plant()
    lazy = 1e-6 * np.asarray(design.gains)

    def law(t, x, r):  # u = -K (x - (r, 0))
        ref = np.stack([r + 0 * x[..., 0], 0 * x[..., 1]], axis=-1)
        return -(x - ref) @ lazy[0].T

    sims = [tsf.simulate(plant, law, 4.0, reference=0.5)]
    cert = tsf.certify(ts, lazy)
    files = tsf.write_report(tsf.Design(gains=lazy, certificate=cert, ts=ts), tmp_path, simulations=sims,
                             units=UNITS)
    text = files["report.md"].read_text()
    _check_tables_and_numbers(text)
    assert "**The controller does nothing useful in run 1** (of 1 runs)" in text
    peak = float(np.max(np.abs(sims[0].u)))
    assert peak < 1e-5 and f"largest |f| is {peak:.4g} N" in text


def test_certificate_alone_and_not_certified_has_no_phase_plane(tmp_path, user_design):
    ts, design, _ = user_design
    bad = tsf.certify(ts, -np.asarray(design.gains))  # positive feedback: no certificate
    assert not bad.verified
    files = tsf.write_report(bad, tmp_path)
    assert "region_of_attraction.png" not in files and "response.png" not in files
    text = files["report.md"].read_text()
    assert text.splitlines()[2] == "## Certificate: NOT CERTIFIED"
    _check_tables_and_numbers(text)
    assert json.loads(files["certificate.json"].read_text())["verified"] is False


def test_bad_arguments_are_refused_by_name(tmp_path, user_design):
    ts, design, sims = user_design
    with pytest.raises(tsf.ArgumentTypeError, match="Design .* or a Certificate"):
        tsf.write_report(42, tmp_path)
    with pytest.raises(tsf.ArgumentTypeError, match=r"simulations\[1\] must be a Simulation"):
        tsf.write_report(design, tmp_path, simulations=[sims[0], "run"])
    with pytest.raises(TypeError, match="out_dir"):
        tsf.write_report(design, 3.0)
    with pytest.raises(TypeError, match="title"):
        tsf.write_report(design, tmp_path, title=5)


def test_certificate_markdown_and_html_are_one_source(user_design):
    ts, design, _ = user_design
    cert = design.certificate
    md, page = cert.to_markdown(), cert.to_html()
    assert md.startswith("## Certificate: CERTIFIED") and page.startswith("<section class='certificate'><h2")
    assert "<pre" not in page and page.count("<table>") == len(_tables(md))
    _check_tables_and_numbers(md)
    # a reason with pipes and markup stays text in both
    odd = replace(cert, verified=False, status="not certified", reasons=("|u| <b>too</b> large | by 3.14159265",))
    assert "<b>" not in odd.to_html() and "&lt;b&gt;" in odd.to_html()
    assert "3.142" in odd.to_markdown() and "3.14159265" not in odd.to_markdown()
    assert odd._repr_html_()  # Jupyter display still works


def test_seed_tslqr_report_says_the_servo_never_moves(tmp_path, capsys):
    """The seed's TS-LQR (designs/lugre_tslqr_seed.toml): moves of 10 and 100 mm asked, x stays at 0."""
    from pathlib import Path

    design = Path(__file__).resolve().parents[1] / "designs" / "lugre_tslqr_seed.toml"
    assert main(["design", str(design), "--out", str(tmp_path)]) == 1
    text = (tmp_path / "report.md").read_text()
    assert "**The controller does nothing useful in runs 1 and 2** (of 4 runs): the output x never leaves" in text
    _check_tables_and_numbers(text)
    page = (tmp_path / "report.html").read_text()
    assert "<pre" not in page and page.count("<img src=\"data:image/png;base64,") == len(list(tmp_path.glob("*.png")))
    doc = json.loads((tmp_path / "certificate.json").read_text())
    runs = doc["validation"]["runs"][:2]
    # the v = 0 rule has no LQR gain; its stand-in (the controllable part's LQR) sees x + z only, so from rest it
    # asks u = K_x r, about 3.5 r V: far below the 55 V (Fs Ra / Km = 15 * 4.58 / 1.25) that breaks stiction
    assert [r["setpoint"] for r in runs] == [0.01, 0.1] and max(r["peak_u"] for r in runs) < 1.0
    assert "has no LQR gain" in text and "controllable part" in text
