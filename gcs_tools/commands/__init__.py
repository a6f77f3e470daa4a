"""The ``gcs`` sub-commands: their argparse parsers, the glue that calls the packages doing
the work, and the exit codes (:class:`seaskim.outcomes.ExitCode`). Nothing imports this
package but ``gcs_tools.__main__`` and :mod:`gcs_tools.api`, which builds the ``fly``, ``sim``
and ``campaign`` parsers so that the Python API's keywords are these flags.

Each module registers its own sub-command: ``register(subparsers) -> None``, and sets
``func`` (args -> exit code) on its parser.
"""

from __future__ import annotations

import argparse
import importlib

_COMMAND_MODULES = ("sim", "vehicle", "fly", "reproduce", "campaign", "safe-height", "review",
                    "warm")


def build_parser() -> argparse.ArgumentParser:
    """The ``gcs`` parser with every sub-command."""
    parser = argparse.ArgumentParser(
        prog="gcs",
        description="seaskim ground tools: fly SITL flights, reproduce the paper's experiment, "
                    "command and watch the autopilot.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMAND_MODULES:
        importlib.import_module(f"gcs_tools.commands.{name.replace('-', '_')}").register(sub)
    return parser
