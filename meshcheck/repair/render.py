"""Text and JSON renderings of a FixReport (rendering only: every number is already computed).

The text form reads top to bottom as the story of the repair: the verdict, each step with its
engine and what it changed, for a container repaired object by object (3MF into 3MF) one line
per object saying what changed in it, the proof per check code with counts before → after, the
independent opinions of manifold3d and pymeshlab on the written bytes, and the attributes kept
or dropped. The JSON form (`"schema": "meshcheck/fix/v1"`) holds the same, for CI.
"""

from __future__ import annotations

import json
from typing import Any

from meshcheck.model import Severity
from meshcheck.repair.pipeline import FixReport


def to_json(report: FixReport) -> str:
    return json.dumps(report.to_dict(), indent=2, ensure_ascii=False, default=_plain) + "\n"


def _plain(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    return str(value)


def _stats_line(stats: dict[str, Any] | None) -> str:
    if not stats:
        return "—"
    volume = stats.get("volume")
    vol = "—" if volume is None else f"{volume:.6g}"
    return (
        f"V={stats['vertices']} E={stats['edges']} F={stats['faces']} "
        f"holes={stats['boundary_loops']} nm-edges={stats['non_manifold_edges']} "
        f"components={stats['components']} genus={_dash(stats['genus'])} volume={vol}"
    )


def _dash(value: Any) -> str:
    return "—" if value is None else str(value)


def to_text(report: FixReport) -> str:
    arrow = f" → {report.output}" if report.output else ""
    lines = [f"{report.input}{arrow}: {report.verdict}"]
    if report.error:
        lines.append(f"  error  {report.error['code']}: {report.error['message']}")
    if report.steps:
        lines.append("  steps")
        width = max(len(s.name) for s in report.steps)
        for step in report.steps:
            lines.append(
                f"    {step.name:<{width}}  {step.engine:<21}  {step.status:<9}  {step.message}"
            )
    if report.objects:
        lines.append("  objects (each repaired once, in its own coordinates)")
        for obj in report.objects:
            placed = f" (placed {obj.placements}×)" if obj.placements > 1 else ""
            lines.append(f"    {obj.label}{placed}: {obj.summary}")
    proof = report.proof
    if proof:
        lines.append("  proof (every check, on the input and on the written bytes)")
        if not proof.codes:
            lines.append("    no findings before or after")
        threshold = Severity.parse(report.options.get("fail_on", "error"))
        for code in proof.codes:
            status = code.status
            if status == "still failing" and Severity.parse(code.severity) < threshold:
                status = "still present"  # below --fail-on: reported, not failing
            lines.append(
                f"    {status:<16}  {code.code} {code.name:<24} {code.severity:<7} "
                f"{code.before} → {code.after}"
                + (" (more than before)" if code.before and code.after > code.before else "")
            )
        lines.append(f"    before  {_stats_line(proof.before.stats)}")
        lines.append(f"    after   {_stats_line(proof.after.stats)}")
    if report.verifier:
        lines.append("  second opinions on the written bytes")
        lines.extend(f"    {line}" for line in _opinions(report.verifier))
    if report.kept or report.dropped:
        lines.append("  attributes")
        for item in report.kept:
            lines.append(f"    kept     {item}")
        for item, why in report.dropped:
            lines.append(f"    dropped  {item}: {why}")
    if report.backup:
        lines.append(f"  backup  {report.backup}")
    return "\n".join(lines) + "\n"


def _opinions(verifier: dict[str, Any]) -> list[str]:
    out = []
    failed = verifier.get("error")
    if failed:
        out.append(f"verifier    no opinion ({failed['code']}): {failed['message']}")
    m = verifier.get("manifold3d")
    if m:
        if m["status"] == "NoError":
            out.append(
                f"manifold3d  NoError: an oriented 2-manifold, genus {m['genus']} (its "
                f"convention: 1 − χ/2 over all shells), volume {m['volume']:.6g}, "
                f"{m['triangles']} triangles"
            )
        else:
            out.append(f"manifold3d  {m['status']}: not accepted as an oriented 2-manifold")
    p = verifier.get("pymeshlab")
    if p and "error" in p:
        out.append(f"pymeshlab   no opinion: {p['error']}")
    elif p:
        out.append(
            f"pymeshlab   two-manifold={p['is_mesh_two_manifold']}  V={p['vertices_number']} "
            f"E={p['edges_number']} F={p['faces_number']} holes={p['number_holes']} "
            f"boundary-edges={p['boundary_edges']} components={p['connected_components_number']} "
            f"genus={p['genus']}"
        )
    return out
