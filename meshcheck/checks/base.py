"""What a check is (its spec, read from its module) and what it reads (the Context).

A check module's docstring is its user documentation, in the headed sections that
`REQUIRED_SECTIONS` lists; its constants `CODE`, `NAME`, `SEVERITY`, `SUMMARY` (and
optionally `OPTIONS`, `FIXABLE`) identify it, and `run(ctx)` yields Diagnostics. This module
stays free of numpy so the catalogue can be listed without loading the analysis stack.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from types import ModuleType
from typing import TYPE_CHECKING, Any

from meshcheck.model import Diagnostic, Severity

if TYPE_CHECKING:
    import numpy as np

    from meshcheck.core.crossings import Crossings
    from meshcheck.core.geometry import Geometry
    from meshcheck.core.mesh import Mesh
    from meshcheck.core.polygons import PolygonTopology
    from meshcheck.core.topology import Topology
    from meshcheck.core.weld import Weld
    from meshcheck.options import CheckOptions

REQUIRED_SECTIONS = ("What it detects", "Why it matters", "Example", "How to fix", "Options")
CODE_PATTERN = re.compile(r"^MC\d{3}$")
NAME_PATTERN = re.compile(r"^[a-z0-9]+(-[a-z0-9]+)*$")


@dataclass(frozen=True)
class Check:
    """The identity and documentation of one check, and its run function."""

    code: str
    name: str
    severity: Severity
    summary: str
    doc: str
    options: tuple[str, ...]
    fixable: str  # which `meshcheck fix` step repairs it, or "" when none does
    run: Callable[[Context], Iterator[Diagnostic]] | None  # None: raised by a reader/runner
    #: the check's own severity rule (e.g. MC101 under --allow-open); None: always `severity`
    severity_rule: Callable[[CheckOptions], str] | None = None

    def severity_under(self, options: CheckOptions) -> Severity:
        """The severity this check's findings get under `options`: the user's override for
        this code (`--severity`, config `[severity]`), else the check's own rule."""
        override = dict(options.severity).get(self.code)
        if override is not None:
            return Severity.parse(override)
        if self.severity_rule is None:
            return self.severity
        return Severity.parse(self.severity_rule(options))

    @classmethod
    def from_module(cls, module: ModuleType) -> Check:
        return cls(
            code=module.CODE,
            name=module.NAME,
            severity=Severity.parse(module.SEVERITY),
            summary=module.SUMMARY,
            doc=(module.__doc__ or "").strip(),
            options=tuple(getattr(module, "OPTIONS", ())),
            fixable=getattr(module, "FIXABLE", ""),
            run=getattr(module, "run", None),
            severity_rule=getattr(module, "severity", None),
        )

    def sections(self) -> dict[str, str]:
        """The doc's headed sections ("Heading:" on its own line, then text)."""
        found: dict[str, str] = {}
        current = None
        for line in self.doc.splitlines():
            heading = line.strip().rstrip(":")
            if line.strip().endswith(":") and heading in REQUIRED_SECTIONS:
                current = heading
                found[current] = ""
            elif current:
                found[current] += line.strip() + "\n"
        return {k: v.strip() for k, v in found.items()}


@dataclass
class Context:
    """Everything a check may read for one file; built once by the runner."""

    path: str
    mesh: Mesh
    weld: Weld
    topo: Topology
    geom: Geometry
    options: CheckOptions
    stats: dict[str, Any]
    analysed_faces: np.ndarray  # (F_t,) triangle index (in mesh.faces) of each analysed face
    degenerate_faces: np.ndarray  # triangle indices repeating a vertex after the weld
    duplicate_faces: np.ndarray  # analysed-face ids repeating an earlier face's vertex set
    zero_area: np.ndarray  # (F_t,) bool over analysed faces
    file_vertex: np.ndarray  # (V_welded,) first file vertex id of each welded vertex
    cache: dict[str, Any] = field(default_factory=dict)
    # A polygon mesh's topology holds virtual vertices (ids from n_real on, see
    # meshcheck.core.polygons) and its geometry is measured on the fan triangles, another face
    # list; for a triangle mesh these default to the topology's own.
    geometry_faces: np.ndarray | None = None  # (F_g,) triangle index (in mesh.faces) of each
    # measured face
    geometry_component: np.ndarray | None = None  # (F_g,) component of each measured face
    points: np.ndarray | None = None  # (V_topo, 3) positions of the topology's vertices
    n_real: int | None = None  # welded vertices (the rest are virtual)
    polygon_shape: PolygonTopology | None = None  # of a polygon mesh
    polygon_of_geometry: np.ndarray | None = None  # (F_g,) polygon of each measured triangle
    #: `meshcheck.core.crossings.Crossings` in measured-face ids (a polygon is named by its
    #: first fan triangle); None when the self-intersection test did not run
    crossings: Crossings | None = None

    @property
    def real_vertices(self) -> int:
        """How many topology vertices are the file's (welded) vertices."""
        return self.topo.n_vertices if self.n_real is None else self.n_real

    def positions(self) -> np.ndarray:
        """Positions of the topology's vertex ids (virtual ones included)."""
        return self.points if self.points is not None else self.mesh.vertices[self.file_vertex]

    def polygon_sides(self) -> np.ndarray:
        """Which topology edges are polygon sides (computed once per file; every edge of a
        triangle mesh is a side)."""
        if "sides" not in self.cache:
            if self.polygon_shape is None:
                import numpy as np

                self.cache["sides"] = np.ones(self.topo.edges.shape[0], dtype=bool)
            else:
                self.cache["sides"] = self.polygon_shape.side_mask(self.topo.edges)
        return self.cache["sides"]

    def measured_component(self) -> np.ndarray:
        """The component of each measured (geometry) face."""
        if self.geometry_component is not None:
            return self.geometry_component
        return self.topo.face_component

    def geometry_sample(self, geometry_ids: np.ndarray) -> tuple[int, ...]:
        """File face numbers for measured-face ids (geometry arrays), sorted and capped."""
        faces = self.analysed_faces if self.geometry_faces is None else self.geometry_faces
        return self.triangle_sample(faces[geometry_ids])

    def face_sample(self, analysed_ids: np.ndarray) -> tuple[int, ...]:
        """File face numbers (polygon records) for analysed-face ids, sorted and capped."""
        triangles = self.analysed_faces[analysed_ids]
        return self.triangle_sample(triangles)

    def triangle_sample(self, triangle_ids: np.ndarray) -> tuple[int, ...]:
        import numpy as np

        ids = np.asarray(triangle_ids, dtype=np.int64)
        if self.mesh.face_source is not None:
            ids = self.mesh.face_source[ids]
        return tuple(int(i) for i in np.unique(ids)[: self.options.sample_size])

    def vertex_sample(self, welded_ids: np.ndarray) -> tuple[int, ...]:
        """File vertex numbers for welded vertex ids, sorted and capped."""
        import numpy as np

        ids = self.file_vertex[np.asarray(welded_ids, dtype=np.int64)]
        return tuple(int(i) for i in np.unique(ids)[: self.options.sample_size])


def plural(count: int, word: str, many: str | None = None) -> str:
    """'1 hole', '3 holes' — for messages."""
    return f"{count} {word if count == 1 else (many or word + 's')}"
