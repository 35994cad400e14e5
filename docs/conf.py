"""Sphinx configuration of the rewardlearn documentation.

Build with ``python -m sphinx -W -b html docs docs/_build/html`` (the ``docs`` extra): the
user guide is MyST Markdown whose ``{plot}`` blocks run when the site is built, the
tutorials are scripts that sphinx-gallery runs, and the API reference is generated from
every subpackage's ``__all__`` (``docs/api_pages.py``), so that a new public name appears
without a hand-written entry. Nothing is fetched from the network while building.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
os.environ.setdefault("MPLBACKEND", "Agg")
os.environ.setdefault("HF_HUB_OFFLINE", "1")

import api_pages  # noqa: E402

import rewardlearn  # noqa: E402

project = "rewardlearn"
author = "rewardlearn developers"
copyright = "2026, rewardlearn developers"
release = version = rewardlearn.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "matplotlib.sphinxext.plot_directive",
    "sphinx_gallery.gen_gallery",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "tutorials/*.py", "tutorials/README.txt", "**.ipynb_checkpoints"]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3

autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_attr_annotations = True
napoleon_use_ivar = True  # "Attributes:" as fields: dataclass fields are not described twice

plot_include_source = True
plot_html_show_source_link = False
plot_html_show_formats = False
plot_formats = [("png", 90)]
plot_rcparams = {"figure.figsize": (6.4, 3.6)}

sphinx_gallery_conf = {
    "examples_dirs": "tutorials",
    "gallery_dirs": "auto_tutorials",
    "filename_pattern": r"/tutorial_",
    "abort_on_example_error": True,
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
}

html_theme = "furo"
html_static_path = ["_static"]
# MathJax 3.2.2 (Apache-2.0, from its npm package, one self-contained file) is shipped with the
# site, so that the maths renders with no network when the pages are read offline
mathjax_path = "mathjax/tex-svg-full.js"
html_title = f"rewardlearn {release}"
nitpicky = False
suppress_warnings = ["config.cache"]


def setup(app) -> None:
    """Write the API pages from ``__all__`` before the sources are read."""
    app.connect("builder-inited", lambda _app: api_pages.write_pages(HERE / "api"))
