"""Printer profiles: what print readiness (MC601–MC605) holds a part to.

Why a table: the thresholds belong to a process and a machine, not to a mesh, and users think
in printers ("will it print on my 0.4 mm FDM printer"), so a profile names one set of values
and the options (`--min-wall`, `--max-overhang`, `--build-volume`, config `[printer]`) change
single values of it. Print readiness is off unless a profile or one of those values is given.
This module is free of numpy so `meshcheck printers` lists the table without the analysis.

Where the values come from (typical published values; a user's own printer may differ, which
is what the overrides are for):
- FDM: a wall needs at least two extrusion lines, each about one nozzle width wide, to be
  printed as a wall (slicers' "thin walls" setting drops thinner ones without a word:
  PrusaSlicer #2684, #7447); thinner than one nozzle width it cannot be laid down at all.
  45° from the vertical is the usual limit of unsupported overhangs. The build volume is a
  common bed-slinger class (Prusa MK3S/MK4: 250 × 210 × 220 mm).
- Resin (SLA/MSLA): Formlabs' design guide gives 0.4 mm for unsupported walls and 0.2 mm
  for supported ones; faces less than about 19° from horizontal need supports (so 71° from
  the vertical); the build volume of a Form 3 is 145 × 145 × 185 mm. A closed hollow traps
  uncured resin (and suction during peeling): drain holes are needed.
- SLS (powder bed): the powder supports the part, so overhangs are not judged; walls of at
  least 0.7 mm (0.3 mm cannot be sintered to a wall), a Formlabs Fuse 1 volume of 165 × 165 ×
  300 mm; a closed hollow traps unsintered powder, like resin.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any


@dataclass(frozen=True)
class PrinterProfile:
    """The values print readiness holds a part to; lengths in millimetres, angles in degrees.
    None switches that check off (an SLS profile has no overhang limit)."""

    name: str
    process: str
    summary: str
    #: walls thinner than this are reported (MC601, warning)
    min_wall: float | None
    #: walls thinner than this cannot be printed at all (MC601 at error)
    unprintable_wall: float | None
    #: overhangs past this angle from the vertical need supports (MC602)
    max_overhang: float | None
    #: the build volume, x × y × z (MC603)
    build_volume: tuple[float, float, float] | None
    #: closed inner voids are reported (MC605: resin or powder cannot drain from them)
    trapped_cavities: bool


PROFILES: dict[str, PrinterProfile] = {
    p.name: p
    for p in (
        PrinterProfile(
            "fdm-0.4", "FDM", "0.4 mm nozzle FDM (Prusa MK3S/MK4-class bed)",
            0.8, 0.4, 45.0, (250.0, 210.0, 220.0), False,
        ),
        PrinterProfile(
            "fdm-0.6", "FDM", "0.6 mm nozzle FDM (Prusa MK3S/MK4-class bed)",
            1.2, 0.6, 45.0, (250.0, 210.0, 220.0), False,
        ),
        PrinterProfile(
            "resin", "SLA/MSLA", "resin printer (Formlabs Form 3-class)",
            0.4, 0.2, 71.0, (145.0, 145.0, 185.0), True,
        ),
        PrinterProfile(
            "sls", "SLS", "powder-bed nylon (Formlabs Fuse 1-class)",
            0.7, 0.3, None, (165.0, 165.0, 300.0), True,
        ),
    )
}  # fmt: skip

#: a profile made only of explicit values (`--min-wall 1` without `--printer`)
CUSTOM = PrinterProfile("custom", "any", "the values given", None, None, None, None, False)


def profile_for(
    printer: str | None,
    min_wall: float | None = None,
    unprintable_wall: float | None = None,
    max_overhang: float | None = None,
    build_volume: tuple[float, float, float] | None = None,
    trapped_cavities: bool | None = None,
) -> PrinterProfile | None:
    """The profile a run holds parts to: the named one (or `CUSTOM`), each explicit value
    replacing the profile's; None when print readiness is off (nothing was given)."""
    given: dict[str, Any] = {
        key: value
        for key, value in (
            ("min_wall", min_wall),
            ("unprintable_wall", unprintable_wall),
            ("max_overhang", max_overhang),
            ("build_volume", build_volume),
            ("trapped_cavities", trapped_cavities),
        )
        if value is not None
    }
    if printer is None and not given:
        return None
    base = PROFILES[printer] if printer is not None else CUSTOM
    return replace(base, **given)


def parse_box(value: object) -> tuple[float, float, float] | None:
    """(x, y, z) millimetres of a build volume written "250x210x220" (or a list of three
    numbers, as a config may hold it); None when it is not three positive finite numbers."""
    import math

    parts: list[Any]
    if isinstance(value, str):
        parts = value.lower().replace("×", "x").split("x")
    elif isinstance(value, list | tuple):
        parts = list(value)
    else:
        return None
    if len(parts) != 3:
        return None
    numbers = []
    for part in parts:
        if isinstance(part, bool):
            return None
        try:
            number = float(part)
        except (TypeError, ValueError):
            return None
        if not (math.isfinite(number) and number > 0):
            return None
        numbers.append(number)
    return (numbers[0], numbers[1], numbers[2])
