"""Errors raised at build time for bad configuration (never during a flight step)."""

from __future__ import annotations


class ConfigError(ValueError):
    """Bad configuration: names the file, the key path and what is allowed.

    The CLI prints ``str(error)`` and exits with status 2, without a traceback.
    """

    def __init__(self, message: str, *, file: str | None = None, key: str | None = None) -> None:
        self.file = file
        self.key = key
        self.message = message
        where = ""
        if file:
            where += f"{file}: "
        if key:
            where += f"{key}: "
        super().__init__(where + message)
