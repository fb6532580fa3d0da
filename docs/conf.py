"""Sphinx configuration of the geardyn documentation site.

Build with ``scripts/build_docs`` (``sphinx-build -W --keep-going docs build/docs``). The pages
are the Markdown files of this folder (read by myst-parser, so they stay readable on GitHub
too); the API reference is generated from the docstrings (autodoc + napoleon, numpy style);
the gallery is built by sphinx-gallery from the scripts in ``examples/gallery/``, which it runs;
the command pages show each command's ``--help`` and the files it writes, generated at build
time by ``_ext/geardyn_docs.py`` (nothing generated is committed). The site loads nothing from
the network: MathJax comes from the ``sphinx-mathjax-offline`` package (the ``docs`` extra) into
``_static/mathjax``, and ``scripts/build_docs`` fails on any remote script, style sheet, font or
image in the built pages (``scripts/check_docs_offline.py``).
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(HERE / "_ext"))


def _source_key(root: Path) -> str:
    """The numba cache folder's name that tests/conftest.py gives the package sources under
    ``root`` (a hash of the path and content of every ``.py`` file): with the same
    ``$NUMBA_CACHE_DIR`` the docs build reuses the kernels the test run compiled (``.ci/run``),
    and never loads kernels compiled from other sources."""
    h = hashlib.sha256()
    for f in sorted(Path(root).rglob("*.py")):
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return f"sources-{h.hexdigest()[:16]}"


if "numba" not in sys.modules:  # before numba and geardyn are imported
    _key = _source_key(ROOT / "src" / "geardyn")
    _base = Path(os.environ.get("NUMBA_CACHE_DIR") or ROOT / ".numba_cache")
    os.environ["NUMBA_CACHE_DIR"] = str(_base if _base.name == _key else _base / _key)
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ["COLUMNS"] = "100"  # the width of the generated --help texts

import geardyn  # noqa: E402

project = "geardyn"
author = "the geardyn developers"
copyright = "the geardyn developers, BSD-3-Clause"
release = geardyn.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax 3 served from _static/mathjax: maths render offline
    "sphinx_gallery.gen_gallery",
    "geardyn_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", ".gitignore", "auto_examples/*.ipynb", "auto_examples/*.py",
                    "auto_examples/*.zip", "auto_examples/*.md5", "auto_examples/*.json",
                    "_generated/commands/**"]
myst_enable_extensions = ["dollarmath", "amsmath"]
myst_heading_anchors = 3
# prose words in the docstrings' type fields ("tuple of (order, amplitude, phase)") are looked up
# as Python names; several classes have a field "phase", "name" or "b": not an error
suppress_warnings = ["ref.python"]

# ---- API reference -----------------------------------------------------------------------------
autodoc_member_order = "bysource"
autodoc_typehints = "none"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": False}
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False
napoleon_use_ivar = True  # attributes as fields of their class: each documented once
napoleon_custom_sections = [("Sources", "notes_style")]

# ---- gallery -----------------------------------------------------------------------------------
from geardyn_docs import FigureScraper  # noqa: E402

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples" / "gallery"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",          # run every plot_*.py
    "image_scrapers": ("matplotlib", FigureScraper()),
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "reset_modules": ("matplotlib",),
    "min_reported_time": 1,
    "write_computation_times": False,
    "show_memory": False,
    "within_subsection_order": "FileNameSortKey",
}

# ---- HTML --------------------------------------------------------------------------------------
html_theme = "alabaster"
html_title = f"geardyn {release}"
html_static_path: list[str] = []
html_theme_options = {"description": "Nonlinear dynamics of spur gear pairs and gear trains",
                      "page_width": "1100px", "sidebar_width": "240px"}
