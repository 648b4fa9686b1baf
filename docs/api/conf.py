"""Sphinx configuration of the quadsmc Python API reference (``make docs``).

Built from the package's docstrings (autodoc, napoleon for the Google-style sections) with
warnings as errors; the package is imported from ``python/``, so the native extension must be
built first (``make develop``, which ``make docs`` runs).
"""

from __future__ import annotations

import os
import sys

sys.path.insert(0, os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "python")))

import quadsmc  # noqa: E402

project = "quadsmc"
author = "quadsmc authors"
release = quadsmc.__version__
version = release

extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.viewcode"]
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
# Inherited members of gymnasium / stable-baselines3 base classes document those libraries.
autodoc_inherit_docstrings = False
napoleon_google_docstring = True
# QuadSMCEnv's docstring has gymnasium's env sections as numpy-style headings (underlined).
napoleon_numpy_docstring = True
napoleon_custom_sections = [
    "Description",
    "Action Space",
    "Observation Space",
    "Rewards",
    "Starting State",
    "Episode End",
    "Info",
    "Arguments",
    "Version History",
]
nitpicky = False
html_theme = "alabaster"
html_title = f"quadsmc {release}"
exclude_patterns = ["_build"]
