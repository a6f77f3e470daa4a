"""Command-line helpers shared by the processes: addresses, TOML defaults."""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path
from typing import Any


def parse_addr(text: str, default_host: str = "127.0.0.1") -> tuple[str, int]:
    """'HOST:PORT' or 'PORT' -> (host, port); raises argparse.ArgumentTypeError."""
    host, _, port = text.rpartition(":")
    try:
        p = int(port)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT or PORT, got {text!r}") from None
    if not 0 <= p <= 65535:
        raise argparse.ArgumentTypeError(f"port {p} out of range 0-65535")
    return (host or default_host, p)


def apply_toml_defaults(parser: argparse.ArgumentParser, argv: list[str] | None,
                        section: str) -> None:
    """If ``--config FILE`` is given, use its ``[section]`` table as defaults for the flags.

    Keys are the flags' destinations (``sea_state``, ``link_loss``, ...); unknown keys are an
    error naming the key, so a typo does not pass silently.
    """
    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--config", type=Path)
    known, _ = pre.parse_known_args(argv)
    if known.config is None:
        return
    try:
        data: dict[str, Any] = tomllib.loads(known.config.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        parser.error(f"--config {known.config}: {e}")
    table = data.get(section, {})
    dests = {a.dest for a in parser._actions}
    unknown = sorted(set(table) - dests)
    if unknown:
        parser.error(f"--config {known.config}: unknown key(s) in [{section}]: "
                     f"{', '.join(unknown)}")
    parser.set_defaults(**table)
