"""Python keyword arguments as a ``gcs`` sub-command's flags: ``sea_state=5`` is
``--sea-state 5``, parsed by that command's own argparse parser (the same defaults, choices,
types and checks as the command line), so the API and the CLI cannot drift apart.

A bad keyword is a :class:`TypeError` naming it (with the closest flag); a bad value a
:class:`ValueError` naming the keyword (argparse's own message, whose ``--flag`` is written
as the keyword); neither exits the interpreter.
"""

from __future__ import annotations

import argparse
import difflib
from collections.abc import Iterable, Mapping
from functools import cache
from pathlib import Path
from typing import Any, NoReturn

from gcs_tools.commands import campaign as campaign_cmd
from gcs_tools.commands import fly as fly_cmd
from gcs_tools.commands import sim as sim_cmd
from sitl_plant.honest import resolve_encounter


class _RaisingParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise ValueError instead of exiting (argparse's
    ``exit_on_error=False`` does not cover every error, e.g. a missing value)."""

    def error(self, message: str) -> NoReturn:
        raise ValueError(message)


@cache
def parser(command: str) -> argparse.ArgumentParser:
    """The ``gcs COMMAND`` parser (``fly``, ``sim``, ``campaign``), raising on errors."""
    root = _RaisingParser(prog="gcs")
    sub = root.add_subparsers(dest="command")  # sub-parsers take the root's class
    {"fly": fly_cmd, "sim": sim_cmd, "campaign": campaign_cmd}[command].register(sub)
    p = sub.choices[command]
    assert isinstance(p, argparse.ArgumentParser)
    return p


@cache
def keywords(command: str) -> dict[str, argparse.Action]:
    """The keyword arguments ``gcs COMMAND`` takes: each long flag with ``-`` as ``_``
    (``--sea-state`` is ``sea_state``, ``--wind-mps`` ``wind_mps``, ``--fault`` ``fault``)
    and the positionals by name, without ``help``; see :func:`aliases` for the others."""
    names: dict[str, argparse.Action] = {}
    for a in parser(command)._actions:
        if a.dest in ("help", argparse.SUPPRESS):
            continue
        longs = [o for o in a.option_strings if o.startswith("--")]
        for name in [o[2:].replace("-", "_") for o in longs] or [a.dest]:
            names[name] = a
    return names


@cache
def aliases(command: str) -> dict[str, argparse.Action]:
    """Flags' ``dest`` names where they differ from the flag (``faults`` for ``--fault``,
    ``wind_u19_5_m_s`` for ``--wind-mps``): accepted too."""
    known = keywords(command)
    return {a.dest: a for a in known.values() if a.dest not in known}


def parse(command: str, caller: str, kwargs: Mapping[str, Any]) -> argparse.Namespace:
    """``kwargs`` parsed as ``gcs COMMAND``'s flags (None: the flag's default).

    Raises TypeError for an unknown keyword or a value of the wrong kind for its flag,
    ValueError for a value the command line refuses (out of range, not a choice)."""
    known = keywords(command)
    accepted = known | aliases(command)
    argv: list[str] = []
    positionals: list[str] = []
    seen: dict[int, str] = {}
    for name, value in kwargs.items():
        action = accepted.get(name)
        if action is not None and seen.setdefault(id(action), name) != name:
            raise TypeError(f"{caller}(): {name} and {seen[id(action)]} are the same flag")
        if action is None:
            near = difflib.get_close_matches(name, known, n=1)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise TypeError(f"{caller}() got an unexpected keyword argument {name!r}{hint} "
                            f"(it takes the flags of gcs {command}: "
                            f"{', '.join(sorted(known))})")
        if value is None:
            continue
        words = _words(caller, name, action, value)
        if action.option_strings:
            argv += words
        else:
            positionals += words
    try:
        args = parser(command).parse_args([*positionals, *argv])
        resolve_encounter(args)
        return args
    except ValueError as e:
        message = str(e)
        for name, action in known.items():
            if action.option_strings:
                message = message.replace(f"argument {'/'.join(action.option_strings)}:",
                                          f"{name}:")
        raise ValueError(f"{caller}(): {message}") from None


def _words(caller: str, name: str, action: argparse.Action, value: Any) -> list[str]:
    """The command-line words of one keyword."""
    flag = action.option_strings[0] if action.option_strings else None
    if isinstance(action, argparse._StoreTrueAction | argparse._StoreFalseAction):
        if not isinstance(value, bool):
            raise TypeError(f"{caller}(): {name} takes True or False, got {value!r}")
        on = value if isinstance(action, argparse._StoreTrueAction) else not value
        return [flag] if on and flag else []
    if isinstance(action, argparse._AppendAction):  # repeatable: --param, --fault
        if isinstance(value, Mapping):  # param={"NDO_L0": 2.5}
            items: Iterable[Any] = (f"{k}={_text(v)}" for k, v in value.items())
        elif isinstance(value, str | Path) or not isinstance(value, Iterable):
            items = [value]
        else:
            items = value
        return [w for item in items for w in (flag or "", _text(item))]
    many = action.nargs in ("+", "*") or isinstance(action.nargs, int) and action.nargs > 1
    if many:
        seq = ([value] if isinstance(value, str | Path) or not isinstance(value, Iterable)
               else list(value))
        if not seq:
            raise ValueError(f"{caller}(): {name} needs at least one value")
        words = [_text(v) for v in seq]
    else:
        if isinstance(value, Iterable) and not isinstance(value, str | Path):
            raise TypeError(f"{caller}(): {name} takes one value, got {value!r}")
        words = [_text(value)]
    return [flag, *words] if flag else words


def _text(value: Any) -> str:
    """A value as its command-line word (floats exactly: ``repr``)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return repr(value)
    return str(value)
