"""The one exception type readers raise for input they cannot analyse.

It carries a stable check code from the 0xx family, so a bad file becomes an error record
with a code and a reason, never a traceback.
"""

from __future__ import annotations


class MeshReadError(Exception):
    """A file that cannot be read or analysed; `code` is an MC0xx catalogue code."""

    def __init__(self, code: str, message: str) -> None:
        super().__init__(message)
        self.code = code
        self.message = message
