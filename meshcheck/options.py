"""CheckOptions: everything that changes what a check run computes or reports.

The CLI and the config file build one of these; the runner and the checks only read it.
`as_report_dict` is what the JSON report states under `options`, so a report says which
weld and which expectations produced it.

`TUNABLES` declares, once, each value a check reads that a user may set: its kebab-case name
is both the `meshcheck check` flag (`--needle-ratio`) and the config key (`needle-ratio`),
and its rule is the one validation both apply — so a check's `OPTIONS` can only name
something a user can actually set, and the two spellings cannot drift apart.
"""

from __future__ import annotations

import math
import re
from dataclasses import asdict, dataclass, fields
from typing import Any

from meshcheck.model import Severity

_SIZE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([KMGT]i?B?|B)?\s*$", re.IGNORECASE)
_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def parse_size(value: str | int) -> int | None:
    """Bytes in a size like 4GiB, 500M, 1024; None when it is not a size."""
    if isinstance(value, bool):
        return None
    if isinstance(value, int):
        return value if value >= 0 else None
    if not isinstance(value, str):
        return None
    match = _SIZE.match(value)
    if not match:
        return None
    return int(float(match.group(1)) * _UNITS[(match.group(2) or "").upper()[:1]])


@dataclass(frozen=True)
class Tunable:
    """One value a check reads, settable as `--NAME` and as config key `NAME`.

    `kind` is "number" (a finite real), "whole" (an integer), "size" (bytes: an integer or
    a string like 4GiB), "box" (three lengths, "250x210x220") or "printer" (a profile name of
    `meshcheck.printers.PROFILES`); `minimum` is the least value allowed (excluded when
    `above`), `maximum` the largest (included).
    `check` is the one validation: the CLI and the config both call it on the parsed value.
    """

    name: str
    field: str
    kind: str
    minimum: float
    above: bool
    help: str
    #: the largest value allowed (included), if any
    maximum: float | None = None

    @property
    def default(self) -> Any:
        """The value a run uses when neither the command line nor a config sets it."""
        return CheckOptions.__dataclass_fields__[self.field].default

    @property
    def rule(self) -> str:
        """The allowed values in words, for error messages ("a finite number > 0")."""
        what = {"number": "a finite number", "whole": "a whole number", "size": "a size"}
        bound = f"{'>' if self.above else '≥'} {self.minimum:g}"
        if self.maximum is not None:
            bound += f" and ≤ {self.maximum:g}"
        if self.kind == "size":
            return "a size like 4GiB, 500M or 1024 (bytes)"
        if self.kind == "box":
            return "three lengths in millimetres like 250x210x220"
        if self.kind == "printer":
            from meshcheck.printers import PROFILES

            return "a printer profile: " + ", ".join(PROFILES)
        return f"{what[self.kind]} {bound}"

    def check(self, value: Any) -> Any:
        """`value` as this option holds it; ValueError (saying the rule) when it is not one.
        None stays None for an option whose default is None (an expectation not set)."""
        if value is None and self.default is None:
            return None
        if self.kind == "box":
            from meshcheck.printers import parse_box

            box = parse_box(value)
            if box is None:
                raise ValueError(f"{self.name} must be {self.rule}, not {value!r}")
            return box
        if self.kind == "printer":
            from meshcheck.printers import PROFILES

            if value not in PROFILES:
                raise ValueError(f"{self.name} must be {self.rule}, not {value!r}")
            return value
        if self.kind == "size":
            size = parse_size(value)
            if size is None or not (size > self.minimum if self.above else size >= self.minimum):
                raise ValueError(f"{self.name} must be {self.rule}, not {value!r}")
            return size
        number_types: tuple[type, ...] = (int, float) if self.kind == "number" else (int,)
        ok = isinstance(value, number_types) and not isinstance(value, bool)
        if ok and self.kind == "number":
            ok = math.isfinite(value)
        if ok:
            ok = value > self.minimum if self.above else value >= self.minimum
        if ok and self.maximum is not None:
            ok = value <= self.maximum
        if not ok:
            raise ValueError(f"{self.name} must be {self.rule}, not {value!r}")
        return float(value) if self.kind == "number" else value


#: the check tunables, each spelled once (flag = config key); see the module docstring
TUNABLES: tuple[Tunable, ...] = (
    Tunable(
        "crack-tolerance", "crack_tolerance", "number", 0, False,
        "Hairline-crack distance (MC105) as a fraction of the bounding-box diagonal.",
    ),
    Tunable(
        "high-degree", "high_degree", "whole", 3, False,
        "Vertex degree above which MC302 reports.",
    ),
    Tunable(
        "needle-ratio", "needle_ratio", "number", 0, True,
        "Shortest/longest edge ratio below which a face is a needle (MC502).",
    ),
    Tunable(
        "expect-genus", "expect_genus", "whole", 0, False,
        "Every closed component should have this genus (MC203).",
    ),
    Tunable(
        "expect-components", "expect_components", "whole", 0, False,
        "The file should have this many components (MC405).",
    ),
    Tunable(
        "max-file-size", "max_file_size", "size", 0, False,
        "Larger files are refused unread (MC008), e.g. 4GiB.",
    ),
    Tunable(
        "max-faces", "max_faces", "whole", 1, False,
        "Files declaring more faces are refused (MC008).",
    ),
    Tunable(
        "printer", "printer", "printer", 0, False,
        "Check print readiness for this printer profile (MC601-MC605; `meshcheck printers`).",
    ),
    Tunable(
        "min-wall", "min_wall", "number", 0, True,
        "Walls thinner than this many mm are reported (MC601; turns print readiness on).",
    ),
    Tunable(
        "unprintable-wall", "unprintable_wall", "number", 0, True,
        "Walls thinner than this many mm cannot print at all (MC601 at error).",
    ),
    Tunable(
        "max-overhang", "max_overhang", "number", 0, False,
        "Overhangs past this many degrees from vertical need supports (MC602).", 90,
    ),
    Tunable(
        "build-volume", "build_volume", "box", 0, False,
        "The printer's build volume XxYxZ in mm (MC603).",
    ),
)  # fmt: skip

TUNABLE_BY_NAME: dict[str, Tunable] = {t.name: t for t in TUNABLES}


#: a check code, as `--severity` and config `[severity]` name one
_CODE = re.compile(r"MC\d{3}")


@dataclass(frozen=True)
class CheckOptions:
    weld: str = "exact"  # "exact", "tolerance" or "none"
    weld_tolerance: float = 0.0
    select: tuple[str, ...] = ()  # codes or prefixes; empty = all
    ignore: tuple[str, ...] = ()
    fail_on: str = "error"
    expect_genus: int | None = None
    expect_components: int | None = None
    allow_open: bool = False
    crack_tolerance: float = 1e-6  # relative to the bounding-box diagonal
    high_degree: int = 32
    needle_ratio: float = 1e-3
    zero_area_ratio: float = 1e-12  # 2·area ≤ ratio · (longest edge)²
    sample_size: int = 10
    max_file_size: int = 4 << 30
    max_faces: int = 200_000_000
    timings: bool = False
    self_intersections: bool = True  # test faces for crossings (False: the stat is null)
    #: print readiness (issue 27; `meshcheck.printers`): off while all of these are None
    printer: str | None = None
    min_wall: float | None = None  # millimetres
    unprintable_wall: float | None = None  # millimetres
    max_overhang: float | None = None  # degrees from the vertical
    build_volume: tuple[float, float, float] | None = None  # millimetres, x × y × z
    trapped_cavities: bool | None = None  # config `[printer]` only
    #: (code, severity) pairs that replace a check's severity (`--severity MC506=warning`,
    #: config `[severity]`), sorted by code; a check's own severity rule applies otherwise
    severity: tuple[tuple[str, str], ...] = ()

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> CheckOptions:
        """Build options from keyword arguments, refusing unknown names."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise TypeError(f"unknown option(s): {', '.join(unknown)}")
        if "weld_tolerance" in kwargs and "weld" not in kwargs and kwargs["weld_tolerance"]:
            kwargs["weld"] = "tolerance"
        if isinstance(kwargs.get("severity"), dict):
            kwargs["severity"] = tuple(sorted(kwargs["severity"].items()))
        elif "severity" in kwargs:
            kwargs["severity"] = tuple(sorted(tuple(p) for p in kwargs["severity"]))
        if kwargs.get("build_volume") is not None:
            kwargs["build_volume"] = TUNABLE_BY_NAME["build-volume"].check(kwargs["build_volume"])
        for name in ("select", "ignore"):
            if isinstance(kwargs.get(name), str):
                kwargs[name] = (kwargs[name],)
            elif name in kwargs:
                kwargs[name] = tuple(kwargs[name])
        options = cls(**kwargs)
        options.validate()
        return options

    def validate(self) -> None:
        if self.weld not in ("exact", "tolerance", "none"):
            raise ValueError(f"weld must be exact, tolerance or none, not {self.weld!r}")
        if self.weld == "tolerance" and not self.weld_tolerance > 0:
            raise ValueError("a tolerance weld needs weld_tolerance > 0")
        Severity.parse(self.fail_on)
        for code, level in self.severity:
            if not _CODE.fullmatch(code):
                raise ValueError(f"severity: {code!r} is not a check code like MC506")
            Severity.parse(level)
        for tunable in TUNABLES:
            tunable.check(getattr(self, tunable.field))

    @property
    def fail_severity(self) -> Severity:
        return Severity.parse(self.fail_on)

    def is_selected(self, code: str) -> bool:
        """ruff-style selection: the longest matching prefix of select/ignore wins."""
        chosen = max((len(p) for p in self.select if code.startswith(p)), default=-1)
        if not self.select:
            chosen = 0
        dropped = max((len(p) for p in self.ignore if code.startswith(p)), default=-1)
        return chosen >= 0 and chosen > dropped

    def cache_dict(self) -> dict:
        """Everything that changes a file's report (the cache key's options part)."""
        data = asdict(self)
        data.pop("timings")
        return data

    def as_report_dict(self) -> dict:
        data = asdict(self)
        return {
            "weld": {"mode": self.weld, "tolerance": self.weld_tolerance},
            "select": list(self.select),
            "ignore": list(self.ignore),
            "fail_on": self.fail_on,
            "allow_open": self.allow_open,
            "expect_genus": self.expect_genus,
            "expect_components": self.expect_components,
            "crack_tolerance": data["crack_tolerance"],
            "high_degree": self.high_degree,
            "needle_ratio": self.needle_ratio,
            "self_intersections": self.self_intersections,
            "severity": dict(self.severity),
            "printer": _profile_dict(self.print_profile),
        }

    @property
    def print_profile(self) -> Any:
        """The `meshcheck.printers.PrinterProfile` parts are held to, None when off."""
        from meshcheck.printers import profile_for

        return profile_for(
            self.printer,
            self.min_wall,
            self.unprintable_wall,
            self.max_overhang,
            self.build_volume,
            self.trapped_cavities,
        )


def _profile_dict(profile: Any) -> dict[str, Any] | None:
    """A profile as the report's `options.printer` records it."""
    if profile is None:
        return None
    data = asdict(profile)
    data.pop("summary")
    if data["build_volume"] is not None:
        data["build_volume"] = list(data["build_volume"])
    return data
