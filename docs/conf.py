"""Sphinx configuration of flexarm's documentation site.

Build (from the repository root, after ``pip install '.[docs]'``)::

    python3 -m sphinx -W --keep-going -b html docs docs/_build/html

The stack is the scientific Python one (NumPy, SciPy, xarray, python-control use it): pydata-sphinx-theme,
MyST (the guide's Markdown pages are these sources, not copies), myst-nb (the examples are MyST-Markdown
text notebooks on short horizons, executed at a build unless this tree's code and the notebook ran before), numpydoc and autodoc (the API reference, from
``flexarm.__all__``).  Generated at build time from the code (``_ext/flexarm_docs.py``): the command-line
reference (every command's ``--help``, walked from flexarm's own argparse parser) and the parameter table
of ``parameters.md`` (from the parameter specs).
``-W`` makes every warning an error, broken internal links included (``nitpicky``, MyST's cross-references).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SOURCE = HERE.parent / "src"
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(SOURCE))  # a source checkout builds the docs of its own code
# ... and its notebooks run it too: their kernels are other processes, which read PYTHONPATH, not this sys.path
os.environ["PYTHONPATH"] = os.pathsep.join([str(SOURCE), *filter(None, [os.environ.get("PYTHONPATH")])])

import flexarm  # noqa: E402

project = "flexarm"
author = "the flexarm developers"
copyright = "flexarm developers, MIT licence"
release = version = flexarm.__version__

extensions = [
    "myst_nb",  # MyST Markdown pages and text notebooks (registers the MyST parser itself)
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "numpydoc",
    "sphinx.ext.mathjax",
    "flexarm_docs",  # the parameter table from the specs, the API list from flexarm.__all__
]

root_doc = "index"
exclude_patterns = ["_build", "**/.ipynb_checkpoints", "validation/*.png"]
source_suffix = {".rst": "restructuredtext", ".md": "myst-nb"}

# --- internal links: every reference must resolve (-W turns these warnings into errors)
nitpicky = True
# targets outside flexarm have no inventory here (no network at build time): their names are not links
nitpick_ignore_regex = [
    (r"py:.*", r"(?!flexarm\b).*"),
]

# --- MyST
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3  # links to "page.md#a-section" resolve
suppress_warnings = ["myst.header"]  # the guide's pages may start at ## after a table; not a broken link

# --- notebooks (myst-nb): executed at every build, on short horizons; an error fails the build
nb_execution_mode = "cache"
# myst-nb's cache keys a notebook on its own text only, and its default folder is the output folder's parent
# (shared by every build into /tmp/NAME): a notebook whose text did not change would show outputs, and pass
# assertions, of other code.  The cache's folder is therefore named by a digest of the code the notebooks run
# (flexarm's source and the examples), so a changed tree executes them again and a rebuild of the same one reuses them.
_RUN_CODE = sorted([*(SOURCE / "flexarm").rglob("*.py"), *(HERE.parent / "examples").rglob("*.py")])
_CODE_DIGEST = hashlib.sha256(b"".join(p.relative_to(HERE.parent).as_posix().encode() + b"\0" + p.read_bytes()
                                       for p in _RUN_CODE)).hexdigest()[:16]
nb_execution_cache_path = str(HERE / "_build" / ".jupyter_cache" / _CODE_DIGEST)
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

# --- API reference
autodoc_typehints = "none"  # numpydoc's Parameters sections say the types and units
autodoc_default_options: dict = {}  # the flexarm-api directive asks for :members: itself
numpydoc_show_class_members = False
numpydoc_xref_param_type = False

# --- HTML
html_theme = "pydata_sphinx_theme"
html_title = f"flexarm {release}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 8,
}
html_static_path: list = []
