"""The process exit codes, in one place (library code returns them, only the CLI exits)."""

from __future__ import annotations

from enum import IntEnum


class ExitCode(IntEnum):
    OK = 0  # nothing at or above --fail-on
    FINDINGS = 1  # such findings, or a file that could not be read
    USAGE = 2  # bad option, missing path, bad config
    INTERNAL = 3  # a bug in meshcheck
