"""Sphinx directive ``cli-help``: a command's ``--help`` text, run at build
time from the installed package, so the CLI reference cannot drift from the
parser. Usage (MyST)::

    ```{cli-help} infilljoint paper
    ```
"""
from __future__ import annotations

import os
import subprocess
import sys

from docutils import nodes
from sphinx.errors import ExtensionError
from sphinx.util.docutils import SphinxDirective


class CliHelpDirective(SphinxDirective):
    """``cli-help infilljoint [SUBCOMMAND ...]``: the output of ``--help``."""

    required_arguments = 1
    final_argument_whitespace = True

    def run(self):
        words = self.arguments[0].split()
        if words[0] != "infilljoint":
            raise ExtensionError(f"cli-help: only infilljoint's commands, not {words[0]!r}")
        env = dict(os.environ, COLUMNS="100")  # argparse wraps at COLUMNS
        r = subprocess.run([sys.executable, "-m", "infilljoint.cli", *words[1:], "--help"],
                           capture_output=True, text=True, env=env, timeout=60, check=False)
        if r.returncode != 0:
            raise ExtensionError(f"cli-help: `{' '.join(words)} --help` exited {r.returncode}: {r.stderr[-300:]}")
        return [nodes.literal_block(r.stdout, r.stdout)]


def setup(app):
    app.add_directive("cli-help", CliHelpDirective)
    return {"parallel_read_safe": True, "version": "1"}
