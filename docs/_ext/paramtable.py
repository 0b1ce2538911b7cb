"""Sphinx directive ``parameter-table``: the table of the relation's
parameters, read at build time from the installed package's core
(``infilljoint.paramtable.markdown()``), so that the manual's table is the
core's. Usage (MyST)::

    ```{parameter-table}
    ```
"""
from __future__ import annotations

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective

from infilljoint import paramtable


class ParameterTableDirective(SphinxDirective):
    """``parameter-table``: one row per parameter of the core's table."""

    def run(self):
        holder = nodes.container()
        self.state.nested_parse(StringList(paramtable.markdown().splitlines(), source="parameter_table"), 0, holder)
        return holder.children


def setup(app):
    app.add_directive("parameter-table", ParameterTableDirective)
    return {"parallel_read_safe": True, "version": "1"}
