"""The package's layering, read from the source: every import of every module, lazy ones included.

The stages, lowest first (docs/design.md, "Layout"), each importing only from
the stages below it and from the shared utilities:

    shared utilities   _version, _validation, _stability, _display, _backend, _lazy, _figures, _markdown,
                       _sweep, _blas, exceptions, seed
    friction           friction models (physics)
    plants             plants (physics)
    controllers        control laws on plant states
    simulation         simulate a plant with a controller
    lmi                LMI toolbox: relaxations, scalings, solvers (knows no TS model)
    ts                 quasi-LPV forms, TS models, sector/local construction
    models             plant -> TS builders (servo, bounded friction, pendulum)
    interop            python-control conversions
    gains              rule-wise LQR
    parallel           executors and sweeps
    certificates       LMIs, synthesis, the numpy re-check, Certificate
    plotting           figures of simulations and certificates
    design             design files and the pipeline
    reports            Markdown, HTML, JSON reports
    cli                the command line
    __main__           ``python -m tsfuzzy`` (the command line again)

The imports are found with ``ast`` (``import``/``from`` statements anywhere in
a module: at the top, inside functions, under ``if TYPE_CHECKING``), so the
test sees the dependencies that lazy imports hide. It checks (a) no cycle
between stages, (b) no import upward against the order, (c) no import of an
underscore-private name (module or object) of another stage. Violations in
modules other helpers own are listed in ``KNOWN`` with their owner; the test
fails on any new one, and on a listed one that has gone (so the list shrinks).
"""

from __future__ import annotations

import ast
from functools import lru_cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "tsfuzzy"

SHARED = {"_version", "_validation", "_stability", "_display", "_backend", "_lazy", "_figures", "_markdown",
          "exceptions", "seed", "_sweep", "_blas"}
ORDER = ["friction", "plants", "controllers", "simulation", "lmi", "ts", "models", "interop", "gains", "parallel",
         "certificates", "plotting", "design", "reports", "cli", "__main__"]
RANK = {name: k for k, name in enumerate(ORDER)}

#: Violations in modules owned elsewhere, to be fixed there: (kind, importing module, imported module).
KNOWN: set[tuple[str, str, str]] = set()


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[str, tuple[str, ...]]]:
    """(absolute module, names imported from it) for every import statement in the file."""
    mod = _module_name(path)
    package = mod if path.name == "__init__.py" else mod.rsplit(".", 1)[0]
    out: list[tuple[str, tuple[str, ...]]] = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(a.name, ()) for a in node.names if a.name.split(".")[0] == "tsfuzzy"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] == "tsfuzzy":
                out.append((target, tuple(a.name for a in node.names)))
    return out


def _stage(module: str) -> str | None:
    """The stage of a tsfuzzy module (its first component below tsfuzzy); None for the package itself."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


@lru_cache(maxsize=1)
def _edges() -> tuple[tuple[str, str, tuple[str, ...]], ...]:
    """(importing module, imported module, names) for every import between modules of tsfuzzy."""
    edges = []
    for path in sorted(ROOT.rglob("*.py")):
        mod = _module_name(path)
        for target, names in _imports(path):
            if target == "tsfuzzy":  # "from tsfuzzy import x" / "from .. import x": x is a module or a name
                for n in names:
                    edges.append((mod, f"tsfuzzy.{n}", ()))
            else:
                edges.append((mod, target, names))
    return tuple(edges)


def _violations() -> set[tuple[str, str, str]]:
    found = set()
    for mod, target, names in _edges():
        src, dst = _stage(mod), _stage(target)
        if src is None or dst is None or src == dst or dst in SHARED:
            continue  # the package's __init__, the package itself, within a stage, or a shared utility
        if src in SHARED:
            found.add(("upward", mod, target))  # a shared utility must import no stage
            continue
        if src not in RANK or dst not in RANK:
            found.add(("unplaced", mod, target))
        elif RANK[dst] > RANK[src]:
            found.add(("upward", mod, target))
        private = [p for p in target.split(".")[2:] + list(names) if p.startswith("_") and not p.startswith("__")]
        if private:
            found.add(("private", mod, target + ":" + ",".join(private)))
    return found


def test_every_module_is_in_a_stage():
    stages = {_stage(_module_name(p)) for p in ROOT.rglob("*.py")} - {None}
    assert stages <= set(ORDER) | SHARED, f"place these in ORDER (and docs/design.md): {stages - set(ORDER) - SHARED}"


def test_no_cycle_between_stages():
    graph: dict[str, set[str]] = {}
    for mod, target, _ in _edges():
        src, dst = _stage(mod), _stage(target)
        if src and dst and src != dst:
            graph.setdefault(src, set()).add(dst)
    known = {(_stage(m), _stage(t)) for kind, m, t in KNOWN if kind == "upward"}
    cycle = _cycle({s: {d for d in ds if (s, d) not in known} for s, ds in graph.items()})
    assert cycle is None, "import cycle: " + " -> ".join(cycle or ())


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of the directed graph (its nodes in order, the first repeated last), or None (depth-first)."""
    state: dict[str, int] = {}

    def visit(node, trail):
        state[node] = 1
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return trail + [node, nxt]
            if nxt not in state:
                found = visit(nxt, trail + [node])
                if found:
                    return found
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node, [])
            if found:
                return found
    return None


def test_no_upward_or_private_import():
    found = _violations()
    new = sorted(found - KNOWN)
    assert not new, "imports against the layering (docs/design.md, Layout):\n" + "\n".join(map(str, new))


def test_known_violations_are_still_there():
    """A known violation that has been fixed must leave KNOWN, so the list only shrinks."""
    gone = sorted(KNOWN - _violations())
    assert not gone, "fixed: remove from KNOWN:\n" + "\n".join(map(str, gone))


def test_the_checker_sees_lazy_and_type_only_imports(tmp_path):
    """The walker on a file written here: a lazy import inside a function and one under TYPE_CHECKING."""
    pkg = tmp_path / "tsfuzzy" / "plants"
    pkg.mkdir(parents=True)
    f = pkg / "fake.py"
    f.write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..ts.model import TSModel\n"
                 "def g():\n    from ..certificates._x import _y\n")
    global ROOT
    saved, ROOT = ROOT, tmp_path / "tsfuzzy"
    try:
        found = _imports(f)
    finally:
        ROOT = saved
    assert ("tsfuzzy.ts.model", ("TSModel",)) in found and ("tsfuzzy.certificates._x", ("_y",)) in found


def test_physics_knows_no_ts_and_ts_knows_no_plant():
    """Issue 8's cycle: plants/ and friction/ import nothing of ts/ or models/; ts/ nothing of plants/ or models/."""
    for mod, target, _ in _edges():
        src, dst = _stage(mod), _stage(target)
        if src in ("plants", "friction"):
            assert dst not in ("ts", "models"), (mod, target)
        if src == "ts":
            assert dst not in ("plants", "models"), (mod, target)


# --- inside certificates/: the families and their core (issue 21) ------------------------------------------
CERT = "tsfuzzy.certificates"
#: the modules that read the family registry (FAMILIES, by_name, family_of): the entries only
REGISTRY_READERS = {f"{CERT}.entry", f"{CERT}.recheck", f"{CERT}.families"}


def _cert_module_edges() -> dict[str, set[str]]:
    """Module -> the modules of certificates/ it imports (an imported name that is a module counts as it)."""
    modules = {_module_name(p) for p in (ROOT / "certificates").rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in modules}
    for mod, target, names in _edges():
        if mod not in modules:
            continue
        for t in [target] + [f"{target}.{n}" for n in names]:
            if t in modules and t != mod:
                graph[mod].add(t)
    return graph


def _place(module: str) -> str:
    """"core", "families.<name>", "families" (the registry) or "entry" (the modules at the folder's top)."""
    parts = module.split(".")[2:]
    if parts[:1] == ["core"]:
        return "core"
    if parts[:1] == ["families"]:
        return "families" if len(parts) == 1 else f"families.{parts[1]}"
    return "entry"


def test_no_import_cycle_inside_certificates():
    """Between the modules of certificates/ (lazy imports count): no cycle, and so no workaround for one."""
    cycle = _cycle(_cert_module_edges())
    assert cycle is None, "import cycle in certificates/: " + " -> ".join(cycle or ())


def test_a_family_imports_core_and_lmi_only():
    """A family's modules import certificates/core (and the stages below certificates), never another family
    or an entry; core imports no family."""
    bad = []
    for mod, targets in _cert_module_edges().items():
        src = _place(mod)
        for t in targets:
            dst = _place(t)
            if src.startswith("families.") and dst not in ("core", src):
                bad.append((mod, t))
            if src == "core" and dst != "core":
                bad.append((mod, t))
    assert not bad, "imports across families (or from core into a family / an entry):\n" + "\n".join(map(str, bad))
    below = set(ORDER[:ORDER.index("certificates")]) | SHARED
    outside = [(m, t) for m, t, _ in _edges() if _place(m) != "entry" and m.startswith(CERT + ".")
               and _stage(t) not in below | {"certificates"}]
    assert not outside, f"certificates/core and the families import only stages below them: {outside}"


def test_only_the_entries_read_the_registry():
    readers = {m for m, t, names in _edges() if t == f"{CERT}.families" and m != f"{CERT}.families"}
    assert readers and readers <= REGISTRY_READERS, f"only the entries read FAMILIES: {sorted(readers)}"


def test_every_family_is_registered_once():
    from tsfuzzy.certificates.core.family import FAMILY_NAMES
    from tsfuzzy.certificates.families import FAMILIES

    folders = sorted(p.parent.name for p in (ROOT / "certificates" / "families").glob("*/family.py"))
    assert sorted(f.name.replace("-", "_") for f in FAMILIES) == folders
    assert tuple(f.name for f in FAMILIES) == FAMILY_NAMES
    from tsfuzzy.certificates.core.certificate_schema import CERTIFICATE_FIELDS

    assert set(CERTIFICATE_FIELDS["family"]["enum"]) == set(FAMILY_NAMES)
