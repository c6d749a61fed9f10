"""Engine job targets for tests (run in the engine child, by "module:function" name)."""

from __future__ import annotations

import time
from typing import Any


def sleep_job(payload: dict[str, Any]) -> None:
    """An engine that never answers: the child just sleeps (a stand-in for a stuck engine)."""
    time.sleep(300)
