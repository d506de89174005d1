"""Atomic file output for flightsw's ground-side writers (plots, reports, JSON).

Every writer goes to a temporary file in the *same directory* as the destination, is
flushed and fsync'ed, then renamed over it with :func:`os.replace` (atomic on POSIX and
Windows within one file system). A reader therefore sees the old file or the complete new
one, never a half-written file; on any error the temporary file is removed and the
destination is untouched. The new file gets the usual permissions (0666 minus the umask),
not ``mkstemp``'s 0600. Never used inside a flight step (it does file I/O).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: str | Path, writer: Callable[[IO], None], *, binary: bool = True) -> Path:
    """Call ``writer(file)`` on a temporary file next to ``path``, then ``os.replace`` it.

    The parent directory must exist (no directories are created here). Returns ``path``.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        mode = "wb" if binary else "w"
        kwargs: dict[str, Any] = {} if binary else {"encoding": "utf-8", "newline": ""}
        with os.fdopen(fd, mode, **kwargs) as f:
            writer(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically."""
    return atomic_write(path, lambda f: f.write(data), binary=True)


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write(path, lambda f: f.write(text), binary=False)


def savefig_atomic(fig: Any, path: str | Path, **savefig_kwargs: Any) -> Path:
    """``fig.savefig`` (matplotlib) to ``path`` atomically; the format is the suffix (png)."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return atomic_write(path, lambda f: fig.savefig(f, format=fmt, **savefig_kwargs), binary=True)
