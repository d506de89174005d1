"""Command-line commands owned by ``codegen`` (registered into ``pinpoint``)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Register the codegen commands (none yet)."""
    return None
