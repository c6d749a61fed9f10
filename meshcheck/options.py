"""CheckOptions, and the one table that declares every option (issue 26 item 2).

The CLI and the config file build a CheckOptions; the runner and the checks only read it.
`as_report_dict` is what the JSON report states under `options`, so a report says which
weld and which expectations produced it; `cache_dict` is the options part of the result
cache's key.

`OPTION_TABLE` declares each option once: its kebab-case name is the `meshcheck check` flag
(`--needle-ratio`) and the config key (`needle-ratio`); it says which CheckOptions field it
sets (none for a run setting such as `jobs`), its kind and rule (the one validation the flag
and the key both apply), whether it is a flag and a config key, the key it has in the
report's `options`, whether it is part of the cache key, and whether a config's per-file
`[expect]` table may set it. The config's keys, the report's options, the cache key and the
command line's precedence are derived from it; `tests/test_option_table.py` holds the click
parameters, the config and every check's `OPTIONS` (which name the checks that own each
option) to it.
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


#: the kinds of value the table's `check` parses (the rest are validated by the config layer,
#: which knows the check codes: "codes", "severities", "globs", "table")
TUNABLE_KINDS = ("number", "whole", "size", "box", "printer")


@dataclass(frozen=True)
class Option:
    """One option, declared once (see the module docstring), settable as `--NAME` and as
    config key `NAME` where `flag` and `config` say so.

    `kind`: "number" (a finite real), "whole" (an integer), "size" (bytes: an integer or a
    string like 4GiB), "box" (three lengths, "250x210x220"), "printer" (a profile name of
    `meshcheck.printers.PROFILES`) — the tunables, parsed here — or "bool", "level" (error,
    warning or info), "memory" (a size, 0 or "auto"), "weld" (the weld mode), "codes",
    "severities", "globs", "table" (validated by the config and the CLI, which know the
    checks). `minimum` is the least value allowed (excluded when `above`), `maximum` the
    largest (included). `check` is the one validation of a tunable: the CLI and the config
    both call it on the parsed value.
    """

    name: str
    #: the CheckOptions field it sets; None for a run setting (jobs, timeout, …)
    field: str | None
    kind: str
    minimum: float = 0
    above: bool = False
    help: str = ""
    #: the largest value allowed (included), if any
    maximum: float | None = None
    #: `meshcheck check --NAME` exists (a `--NAME/--no-NAME` pair for a bool)
    flag: bool = True
    #: a config key of that name exists
    config: bool = True
    #: its key in the JSON report's `options` (None: not reported on its own)
    report: str | None = None
    #: part of the result cache's key (everything that changes a file's report)
    cache: bool = True
    #: a config's per-file `[expect]` table may set it, unless its flag was given
    per_file: bool = False
    #: the commands spell its flag themselves (`--weld-tolerance`, shared with `fix`)
    own_flag: bool = False
    #: a setting of the whole run: only the primary config (the first path's) sets it
    run_wide: bool = False

    @property
    def tunable(self) -> bool:
        """A check value with a flag and a config key parsed by `check` (`--needle-ratio`)."""
        return self.field is not None and self.kind in TUNABLE_KINDS

    @property
    def default(self) -> Any:
        """The value a run uses when neither the command line nor a config sets it (None for
        a run setting: its default is the run's to choose)."""
        if self.field is None:
            return None
        return CheckOptions.__dataclass_fields__[self.field].default

    @property
    def rule(self) -> str:
        """The allowed values in words, for error messages ("a finite number > 0")."""
        what = {"number": "a finite number", "whole": "a whole number", "size": "a size"}
        if self.kind not in TUNABLE_KINDS:
            return self.kind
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
        if value is None and self.default is None and self.field is not None:
            return None
        if self.kind not in TUNABLE_KINDS:
            raise TypeError(f"{self.name}: a {self.kind} option is validated by its layer")
        if self.kind == "box":
            from meshcheck.printers import parse_box

            box = parse_box(value)
            if box is None:
                raise ValueError(f"{self.name} must be {self.rule}, not {value!r}")
            return box
        if self.kind == "printer":
            from meshcheck.printers import PROFILES

            if not isinstance(value, str) or value not in PROFILES:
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


#: every option, declared once (see the module docstring); the report's `options` follow this
#: order
OPTION_TABLE: tuple[Option, ...] = (
    Option(
        "weld-tolerance", "weld_tolerance", "number", 0, True,
        "Merge vertices closer than this distance (instead of the exact weld).", report="weld",
        own_flag=True,
    ),
    Option(
        "no-weld", "weld", "weld", help="Analyse the authored indices, no weld.", config=False,
    ),
    Option("select", "select", "codes", help="Only these codes or prefixes.", report="select"),
    Option("ignore", "ignore", "codes", help="Skip these codes or prefixes.", report="ignore"),
    Option(
        "fail-on", "fail_on", "level", help="Lowest severity that makes the exit code 1.",
        report="fail_on", run_wide=True,
    ),
    Option(
        "allow-open", "allow_open", "bool", help="Open surfaces are intended: holes are info.",
        report="allow_open", per_file=True,
    ),
    Option(
        "expect-genus", "expect_genus", "whole", 0, False,
        "Every closed component should have this genus (MC203).", report="expect_genus",
        per_file=True,
    ),
    Option(
        "expect-components", "expect_components", "whole", 0, False,
        "The file should have this many components (MC405).", report="expect_components",
        per_file=True,
    ),
    Option(
        "crack-tolerance", "crack_tolerance", "number", 0, False,
        "Hairline-crack distance (MC105) as a fraction of the bounding-box diagonal.",
        report="crack_tolerance",
    ),
    Option(
        "high-degree", "high_degree", "whole", 3, False,
        "Vertex degree above which MC302 reports.", report="high_degree",
    ),
    Option(
        "needle-ratio", "needle_ratio", "number", 0, True,
        "Shortest/longest edge ratio below which a face is a needle (MC502).",
        report="needle_ratio",
    ),
    Option(
        "self-intersections", "self_intersections", "bool",
        help="Run or skip the face-crossing test (MC504).", report="self_intersections",
    ),
    Option(
        "severity", "severity", "severities",
        help="Report a code at another severity (CODE=LEVEL; config: a table).",
        report="severity",
    ),
    Option(
        "printer", "printer", "printer", 0, False,
        "Check print readiness for this printer profile (MC601-MC605; `meshcheck printers`).",
        report="printer",
    ),
    Option(
        "min-wall", "min_wall", "number", 0, True,
        "Walls thinner than this many mm are reported (MC601; turns print readiness on).",
    ),
    Option(
        "unprintable-wall", "unprintable_wall", "number", 0, True,
        "Walls thinner than this many mm cannot print at all (MC601 at error).",
    ),
    Option(
        "max-overhang", "max_overhang", "number", 0, False,
        "Overhangs past this many degrees from vertical need supports (MC602).", 90,
    ),
    Option(
        "build-volume", "build_volume", "box", 0, False,
        "The printer's build volume XxYxZ in mm (MC603).",
    ),
    Option(
        "trapped-cavities", "trapped_cavities", "bool",
        help="Report closed inner voids (MC605; config `[printer]` only).", flag=False,
    ),
    Option(
        "max-file-size", "max_file_size", "size", 0, False,
        "Larger files are refused unread (MC008), e.g. 4GiB.",
    ),
    Option(
        "max-faces", "max_faces", "whole", 1, False,
        "Files declaring more faces are refused (MC008).",
    ),
    Option("timings", "timings", "bool", help="Per-stage timings.", config=False, cache=False),
    # fixed by the analysis, not settable: in the table so that every field is declared
    Option(
        "zero-area-ratio", "zero_area_ratio", "number", help="2·area ≤ ratio · (longest edge)².",
        flag=False, config=False,
    ),
    Option(
        "sample-size", "sample_size", "whole", help="Face ids a finding lists at most.",
        flag=False, config=False,
    ),
    # run settings: how the files are run, not what a file's report says
    Option("jobs", None, "whole", 1, help="Worker processes."),
    Option("timeout", None, "number", 0, True, "Seconds per file before its worker stops."),
    Option("max-memory", None, "memory", help="Address-space limit per worker."),
    Option("include", None, "globs", help="Only files matching these globs."),
    Option("exclude", None, "globs", help="Skip files matching these globs."),
    Option("per-file-ignores", None, "table", help="glob = [codes]", flag=False),
    Option("expect", None, "table", help="glob = {closed, genus, …}", flag=False),
)  # fmt: skip

OPTION_BY_NAME: dict[str, Option] = {o.name: o for o in OPTION_TABLE}

#: the check tunables (each a flag and a config key parsed by `Option.check`), in table order
TUNABLES: tuple[Option, ...] = tuple(
    o for o in OPTION_TABLE if o.tunable and o.flag and not o.own_flag
)

TUNABLE_BY_NAME: dict[str, Option] = {t.name: t for t in TUNABLES}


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
            tunable.check(getattr(self, str(tunable.field)))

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
        """Everything that changes a file's report (the cache key's options part): the
        fields of the table's options that are part of the cache key."""
        data = asdict(self)
        return {o.field: data[o.field] for o in OPTION_TABLE if o.field and o.cache}

    def as_report_dict(self) -> dict:
        """The report's `options`: each option of the table with a report key, in table
        order."""
        return {o.report: self._reported(o) for o in OPTION_TABLE if o.report}

    def _reported(self, option: Option) -> Any:
        """One option's value as the report states it."""
        if option.report == "weld":
            return {"mode": self.weld, "tolerance": self.weld_tolerance}
        if option.report == "printer":
            return _profile_dict(self.print_profile)
        value = getattr(self, str(option.field))
        if option.kind == "codes":
            return list(value)
        if option.kind == "severities":
            return dict(value)
        return value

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
