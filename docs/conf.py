"""Sphinx configuration of the infilljoint manual (built by tools/docs.sh).

The pages stay Markdown (MyST); the Python reference is autodoc of the
installed package with numpydoc docstrings; the C ABI page is written from
the comments of cpp/include/infilljoint.h.
"""
import sys
from pathlib import Path

import infilljoint

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "infilljoint"
author = "the infilljoint developers"
copyright = "the infilljoint developers, MIT licence"
release = infilljoint.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "cabi",  # docs/_ext/cabi.py: the C ABI page from infilljoint.h
    "clihelp",  # docs/_ext/clihelp.py: the CLI page from each command's --help
    "paramtable",  # docs/_ext/paramtable.py: the parameter page from the core's table
]
source_suffix = {".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 4  # links such as block-code.md#abi-and-versions resolve

autosummary_generate = False  # the reference page lists every name itself (a test checks it)
autodoc_member_order = "bysource"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

html_theme = "alabaster"
html_title = f"infilljoint {release}"


_PROSE = set()  # the objects whose docstring has no numpydoc section


def _is_prose(lines) -> bool:
    """No "Parameters"-style section: a title line underlined with dashes."""
    return bool(lines) and not any(set(b.strip()) == {"-"} and a.strip() for a, b in zip(lines, lines[1:]))


def _note_prose(_app, _what, name, _obj, _options, lines):
    if _is_prose(lines):
        _PROSE.add(name)


def _verbatim_prose(_app, _what, name, _obj, _options, lines):
    """A docstring without numpydoc sections is plain prose (written for
    help()): show it verbatim rather than let reST read its |x| and * as
    markup. Runs after numpydoc, which leaves such a docstring's text as is."""
    if name in _PROSE and lines[:1] != ["::"]:  # (autodoc may pass a docstring twice)
        tag = [ln for ln in lines if "processed by numpydoc" in ln]  # numpydoc's marker: keep it, outside
        body = [ln for ln in lines if ln not in tag]
        while body and body[-1].strip() in ("", ".."):
            body.pop()
        lines[:] = ["::", ""] + ["   " + ln for ln in body] + [""] + ([".."] + tag if tag else [])


def setup(app):
    app.connect("autodoc-process-docstring", _note_prose, priority=400)  # before numpydoc (500)
    app.connect("autodoc-process-docstring", _verbatim_prose, priority=600)  # after it
