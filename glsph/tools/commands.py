"""What the command-line tools share with the `glsph` command.

glsph/cli.py assembles the subcommands; a tool with an entry point of its own
(scripts/bench.py) builds its parser from here, so no tool imports the CLI.
"""
from __future__ import annotations

import argparse


class Parser(argparse.ArgumentParser):
    """argparse with the one-line error format of the rest of the tool."""

    def error(self, message):
        self.exit(2, f"glsph: error: {message} (see `{self.prog} --help`)\n")
