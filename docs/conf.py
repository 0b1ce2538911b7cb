"""Sphinx configuration of the infilljoint manual (built by tools/docs.sh).

The pages stay Markdown (MyST); the Python reference is autodoc of the
installed package with numpydoc docstrings; the C ABI page is written from
the comments of cpp/include/infilljoint.h.
"""
import ast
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
# the signatures show argument names and defaults; the types are in each
# docstring's Parameters section (pybind11's annotations read SupportsFloat | SupportsIndex)
autodoc_typehints = "none"
autoclass_content = "both"  # a compiled class's signature is on its __init__'s first docstring line
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

html_theme = "alabaster"
html_title = f"infilljoint {release}"


def _plain_signature(_app, _what, _name, _obj, _options, signature, _return_annotation):
    """A signature without its annotations and `self`: pybind11 writes both
    into the docstring's first line, which autodoc_typehints does not touch."""
    if not signature:
        return None
    try:
        fn = ast.parse(f"def f{signature}: ...").body[0]
    except SyntaxError:  # not Python syntax: leave it as it is
        return None
    a = fn.args
    if a.args and a.args[0].arg == "self":  # pybind11 names the instance; Python methods' signatures do not
        a.args.pop(0)
    for arg in a.posonlyargs + a.args + a.kwonlyargs + [a.vararg, a.kwarg]:
        if arg is not None:
            arg.annotation = None
    return f"({ast.unparse(a)})", None


def setup(app):
    app.connect("autodoc-process-signature", _plain_signature)
