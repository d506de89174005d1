"""Atomic report output (design.md: outputs written atomically).

Thin ground-side wrappers over :mod:`flightsw.io_atomic` (the one implementation:
temporary file in the target directory, fsync, ``os.replace``) that also create missing
parent directories, as a report directory usually is new.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from flightsw.io_atomic import atomic_write, atomic_write_text, savefig_atomic


def _parent(path: str | Path) -> Path:
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    return p


def write_atomic(path: str | Path, writer: Callable[[IO], None], *, binary: bool = False) -> Path:
    """Call ``writer(file)`` on a temporary file next to ``path`` and rename it into place."""
    return atomic_write(_parent(path), writer, binary=binary)


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` atomically."""
    return atomic_write_text(_parent(path), text)


def write_json_atomic(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON (NaN refused) atomically."""
    return write_text_atomic(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def save_figure_atomic(fig: Any, path: str | Path, **kwargs: Any) -> Path:
    """``fig.savefig`` atomically (format from the suffix)."""
    return savefig_atomic(fig, _parent(path), **kwargs)
