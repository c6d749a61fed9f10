"""The check catalogue: one module per check, listed here once.

`ALL` is the registry the runner, `meshcheck rules` and `meshcheck explain` all read, so the
docs a user sees are the docs of the code that runs. Importing it does not import numpy.
"""

from __future__ import annotations

import difflib
import importlib

from meshcheck.checks.base import Check

#: the catalogue, in code order: adding a check is its module plus one line here
_MODULE_NAMES = (
    "mc001_unreadable_file",
    "mc002_empty_mesh",
    "mc003_index_out_of_range",
    "mc004_non_finite_coordinate",
    "mc005_count_mismatch",
    "mc006_unreferenced_vertex",
    "mc007_unsupported_format",
    "mc008_file_too_large",
    "mc009_not_a_regular_file",
    "mc010_timeout",
    "mc011_short_face",
    "mc012_text_encoding",
    "mc013_truncated_file",
    "mc014_worker_crashed",
    "mc015_external_reference",
    "mc016_trailing_data",
    "mc017_format_deviation",
    "mc018_extreme_coordinate",
    "mc019_beam_lattice",
    "mc020_engine_crashed",
    "mc021_repair_failed",
    "mc022_non_solid_object",
    "mc090_internal_error",
    "mc101_boundary_edge",
    "mc102_non_manifold_edge",
    "mc103_duplicate_face",
    "mc104_degenerate_face",
    "mc105_hairline_crack",
    "mc106_folded_polygon",
    "mc201_edge_face_identity",
    "mc202_heawood_bound",
    "mc203_unexpected_genus",
    "mc204_gauss_bonnet",
    "mc301_non_manifold_vertex",
    "mc302_high_degree_vertex",
    "mc401_non_orientable",
    "mc402_inconsistent_winding",
    "mc403_inverted_solid",
    "mc404_multiple_components",
    "mc405_unexpected_components",
    "mc406_stl_normal_mismatch",
    "mc407_nested_solid",
    "mc408_vertex_normal_mismatch",
    "mc501_zero_area_face",
    "mc502_needle_face",
    "mc503_suspicious_scale",
    "mc504_self_intersection",
    "mc505_triangulation_dependent_crossing",
    "mc506_objects_in_contact",
    "mc601_thin_wall",
    "mc602_overhang",
    "mc603_build_volume",
    "mc605_trapped_cavity",
)

ALL: tuple[Check, ...] = tuple(
    Check.from_module(importlib.import_module(f"meshcheck.checks.{name}")) for name in _MODULE_NAMES
)
BY_CODE: dict[str, Check] = {c.code: c for c in ALL}


def lookup(code_or_name: str) -> Check | None:
    """A check by code (case-insensitive) or kebab-case name."""
    key = code_or_name.strip()
    return BY_CODE.get(key.upper()) or next((c for c in ALL if c.name == key.lower()), None)


def nearest(code_or_name: str, n: int = 3) -> list[str]:
    """The codes closest to an unknown one, for "did you mean" messages."""
    keys = [c.code for c in ALL] + [c.name for c in ALL]
    close = difflib.get_close_matches(code_or_name.upper(), keys, n=n, cutoff=0.5)
    close += difflib.get_close_matches(code_or_name.lower(), keys, n=n, cutoff=0.5)
    codes = [check.code for check in (lookup(k) for k in close) if check is not None]
    prefix = [c.code for c in ALL if c.code.startswith(code_or_name.upper()[:4])]
    seen: list[str] = []
    for code in prefix + codes:
        if code not in seen:
            seen.append(code)
    return seen[:n]
