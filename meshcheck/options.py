"""CheckOptions: everything that changes what a check run computes or reports.

The CLI (and later the config file) builds one of these; the runner and the checks only read
it. `as_report_dict` is what the JSON report states under `options`, so a report says which
weld and which expectations produced it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from meshcheck.model import Severity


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

    @classmethod
    def from_kwargs(cls, **kwargs: Any) -> CheckOptions:
        """Build options from keyword arguments, refusing unknown names."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(kwargs) - known)
        if unknown:
            raise TypeError(f"unknown option(s): {', '.join(unknown)}")
        if "weld_tolerance" in kwargs and "weld" not in kwargs and kwargs["weld_tolerance"]:
            kwargs["weld"] = "tolerance"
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
        }
