"""Sphinx configuration of the tsfuzzy documentation site.

Built by ``sphinx-build -W -b html docs <out>`` (tests/test_docs.py does so with
warnings as errors). Nothing is fetched from the network at build time and the
notebooks are rendered from their stored outputs, never executed.
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))  # the checkout's tsfuzzy, when it is not installed

import tsfuzzy  # noqa: E402

project = "tsfuzzy"
author = "the tsfuzzy developers"
copyright = "the tsfuzzy developers"
version = release = tsfuzzy.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_nb",
    "tsfuzzy_docs",  # docs/_ext: the design-file reference, the CLI help and the API pages, generated at build time
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "**.ipynb_checkpoints", "Thumbs.db", ".DS_Store",
                    "notebooks/*/**", "notebooks/*.md"]  # only the notebooks themselves, not what a run wrote beside them
root_doc = "index"

# notebooks: rendered from the outputs stored in notebooks/*.ipynb, never executed
nb_execution_mode = "off"
nb_merge_streams = True
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3

# autodoc / autosummary / numpydoc: the API pages come from tsfuzzy.__all__ (docs/_ext/tsfuzzy_docs.py)
autosummary_generate = False  # no stub files written into docs/
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # numpydoc's Parameters sections give the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "alabaster"
html_title = f"tsfuzzy {release}"
html_static_path: list[str] = []
# MathJax is loaded by the browser when a page with math is read; the build itself needs no network
