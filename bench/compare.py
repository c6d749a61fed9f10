"""Check a tool's answers against what the construction guarantees.

The point of knowing the answer is to notice when a tool — ours or a peer — gets it wrong, so
speed is never reported without correctness beside it. Only facts a tool actually states are
compared; None means "this tool does not say", not "wrong".
"""

from __future__ import annotations

from typing import Any

from bench.meshes import Expected

VOLUME_RTOL = 1e-4  # float32 coordinates; tools sum in float32 or float64
FIELDS = ("closed", "euler", "components", "genus", "triangles", "volume")


def disagreements(answers: dict[str, Any], expected: Expected) -> list[tuple[str, Any, Any]]:
    """(field, got, expected) for every stated answer that contradicts the construction."""
    out: list[tuple[str, Any, Any]] = []
    for name in FIELDS:
        got = answers.get(name)
        want = getattr(expected, name)
        if got is None or want is None:
            continue
        if name == "volume":
            ok = abs(float(got) - want) <= VOLUME_RTOL * max(abs(want), 1e-12)
        elif name == "closed":
            ok = bool(got) == want
        else:
            ok = int(got) == want
        if not ok:
            out.append((name, got, want))
    return out


def summary(answers: dict[str, Any]) -> str:
    """'closed χ=0 c=1' style digest of the topology answers a tool gave."""
    parts = []
    closed = answers.get("closed")
    if closed is not None:
        parts.append("closed" if closed else "open")
    if answers.get("euler") is not None:
        parts.append(f"χ={answers['euler']}")
    if answers.get("components") is not None:
        parts.append(f"c={answers['components']}")
    if answers.get("volume") is not None:
        parts.append(f"vol={float(answers['volume']):.4f}")
    return " ".join(parts) or "—"
