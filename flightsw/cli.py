"""The ``pinpoint`` console script: one dispatcher, each package owns its commands.

Every package ships a thin ``cli`` module with ``register(subparsers)``; the packages are
found through the ``pinpoint.commands`` entry-point group, so this module never imports
``ground_sim`` or ``codegen`` (design.md, one-way arrows).

Exit codes: 0 success, 2 bad input or configuration (message names the key), 3 infeasible
guidance problem, 1 anything else.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from importlib.metadata import entry_points

from flightsw.errors import ConfigError

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_BAD_INPUT = 2
EXIT_INFEASIBLE = 3


def register(subparsers: argparse._SubParsersAction) -> None:
    """Register the flight-software commands: ``vehicle``, ``scenario``, ``guidance``, ``bench``."""
    from flightsw import commands

    commands.register(subparsers)


def command_group(
    sub: argparse._SubParsersAction, name: str, help_text: str
) -> argparse._SubParsersAction:
    """The sub-command group ``pinpoint NAME ...``, created once and shared: several
    packages add actions to one group (``bench guidance``, ``bench truth``, ...)."""
    parser = sub.choices.get(name)
    if parser is None:
        parser = sub.add_parser(name, help=help_text)
        inner = parser.add_subparsers(dest=f"{name}_command", metavar="ACTION")
        inner.required = True
        return inner
    for action in parser._actions:  # argparse has no public accessor
        if isinstance(action, argparse._SubParsersAction):
            return action
    raise RuntimeError(f"command {name!r} exists without sub-commands")


def _load_registrars() -> list[Callable[[argparse._SubParsersAction], None]]:
    registrars: list[Callable[[argparse._SubParsersAction], None]] = []
    seen: set[str] = set()
    for ep in sorted(entry_points(group="pinpoint.commands"), key=lambda e: e.name):
        if ep.name in seen:
            continue
        seen.add(ep.name)
        try:
            registrars.append(ep.load())
        except ImportError as exc:  # an optional package whose extras are not installed
            print(f"pinpoint: commands of '{ep.name}' unavailable ({exc})", file=sys.stderr)
    if "flightsw" not in seen:  # running from a source tree without an installed dist
        registrars.insert(0, register)
    return registrars


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every package's commands."""
    parser = argparse.ArgumentParser(
        prog="pinpoint",
        description="Convex guidance, navigation and control of a pin-point lunar landing.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for reg in _load_registrars():
        reg(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``pinpoint`` console script; returns the process exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code = args.func(args)
    except ConfigError as exc:
        print(f"pinpoint: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("pinpoint: interrupted", file=sys.stderr)
        return 130
    return EXIT_OK if code is None else int(code)


if __name__ == "__main__":
    sys.exit(main())
