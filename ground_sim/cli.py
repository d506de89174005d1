"""Command-line commands owned by ``ground_sim`` (registered into ``pinpoint``)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    """Register the ground_sim commands (none yet)."""
    return None
