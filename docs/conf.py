"""Sphinx configuration of the coords documentation (``sphinx-build -W -b html docs OUT``)."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
# the checkout's coords first, then our extension
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(DOCS / "_ext"))
# one BLAS thread and no window: the gallery runs the examples while the docs build
for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(variable, "1")
os.environ["MPLBACKEND"] = "Agg"
# autosummary writes a stub per module into the git-ignored api/generated/ and never removes
# one: after a module is renamed its old stub fails the -W build, so every build starts afresh
shutil.rmtree(DOCS / "api" / "generated", ignore_errors=True)

project = "coords"
author = "the coords developers"
copyright = "2026, the coords developers"
release = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
    "myst_parser",
    "docstring_pipes", # docs/_ext/docstring_pipes.py: |x| in docstrings is the absolute value
    "sphinx_gallery.gen_gallery",
    "paper_results",   # docs/_ext/paper_results.py: the results pages from paper_figs/*.json
]

# show text as written (claims are compared with the JSON character for character)
smartquotes = False
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "examples/README.rst", "**/GALLERY_HEADER.rst"]
templates_path = ["_templates"]

myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3

autosummary_generate = True
autodoc_default_options = {"members": True, "inherited-members": False, "show-inheritance": True}
autodoc_typehints = "none"   # the numpydoc sections give the types and shapes
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

intersphinx_mapping = {
    "python": ("https://docs.python.org/3", None),
    "numpy": ("https://numpy.org/doc/stable", None),
}
# the build must not need the network: intersphinx only when asked for
if not os.environ.get("COORDS_DOCS_INTERSPHINX"):
    intersphinx_mapping = {}

sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": True,
    "show_memory": False,
}

html_theme = "pydata_sphinx_theme"
html_title = "coords"
html_theme_options = {
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path = []


def _skip_foreign(app, what, name, obj, skip, options):
    """Document each class and function where it is defined: a name a module imports from
    another library (scipy's cKDTree in coords.fem.mesh) is not part of its API."""
    module = getattr(obj, "__module__", None)
    if isinstance(obj, type) and module and not module.startswith("coords"):
        return True
    return None


def setup(app):
    app.connect("autodoc-skip-member", _skip_foreign)
