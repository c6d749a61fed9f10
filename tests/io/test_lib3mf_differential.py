"""3MF read against lib3mf, the 3MF Consortium's reference implementation: the same build (the
same placed triangles, the same vertices, the same placed box) on our fixtures, on 3MF files we
generate with components and mirrors, and on the corpus's 3MF files when the corpus is present.

lib3mf keeps coordinates in float32, so boxes agree to float32 rounding (relative 2^-23), never
exactly; counts agree exactly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import meshcheck
from tests.conftest import FIXTURES

lib3mf = pytest.importorskip("lib3mf")

CORPUS = Path(__file__).resolve().parents[2].parent / "shared" / "corpus"
#: 3MF object types meshcheck analyses (lib3mf's ObjectType: 1 model, 4 solid support)
ANALYSED = (1, 4)


def _rows(transform) -> np.ndarray:
    """lib3mf's 4×3 transform (row vectors, translation last) as a 4×4 row-vector matrix."""
    out = np.eye(4)
    out[:, :3] = np.array([list(row) for row in transform.Fields], dtype=np.float64)
    return out


def lib3mf_build(path: Path) -> tuple[int, np.ndarray]:
    """(placed triangles, placed vertices) of the build of `path`, as lib3mf reads it."""
    model = lib3mf.get_wrapper().CreateModel()
    model.QueryReader("3mf").ReadFromFile(str(path))
    triangles = 0
    placed: list[np.ndarray] = []

    def place(obj, matrix: np.ndarray) -> None:
        nonlocal triangles
        if obj.IsMeshObject():
            mesh = model.GetMeshObjectByID(obj.GetResourceID())
            if mesh.GetType() not in ANALYSED:
                return
            points = np.array([p.Coordinates[0:3] for p in mesh.GetVertices()], dtype=np.float64)
            points = points.reshape(-1, 3)
            placed.append(points @ matrix[:3, :3] + matrix[3, :3])
            triangles += mesh.GetTriangleCount()
            return
        components = model.GetComponentsObjectByID(obj.GetResourceID())
        for k in range(components.GetComponentCount()):
            component = components.GetComponent(k)
            inner = _rows(component.GetTransform()) if component.HasTransform() else np.eye(4)
            place(component.GetObjectResource(), inner @ matrix)

    items = model.GetBuildItems()
    while items.MoveNext():
        item = items.GetCurrent()
        matrix = _rows(item.GetObjectTransform()) if item.HasObjectTransform() else np.eye(4)
        place(item.GetObjectResource(), matrix)
    return triangles, (np.concatenate(placed) if placed else np.zeros((0, 3)))


def _files() -> list[Path]:
    found = sorted(FIXTURES.glob("*.3mf"))
    if CORPUS.is_dir():
        found += sorted(p for p in CORPUS.rglob("*") if p.suffix.lower() == ".3mf")
    return found


@pytest.mark.parametrize("path", _files(), ids=lambda p: p.name)
def test_the_build_is_the_one_lib3mf_reads(path: Path) -> None:
    triangles, points = lib3mf_build(path)
    report = meshcheck.check_file(str(path))
    assert report.status == "ok", report.error
    assert report.stats["faces"] == triangles
    assert report.source["file_vertices"] == points.shape[0]
    low, high = np.array(report.stats["bbox"][0]), np.array(report.stats["bbox"][1])
    scale = max(1.0, float(np.abs(points).max()))
    assert np.allclose(low, points.min(axis=0), rtol=0, atol=scale * 2.0**-22)
    assert np.allclose(high, points.max(axis=0), rtol=0, atol=scale * 2.0**-22)


def test_a_generated_assembly_is_the_one_lib3mf_reads(tmp_path: Path) -> None:
    from scripts.make_fixtures import CUBE_T, CUBE_V, threemf_bytes, threemf_mesh

    ns = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
    cube = [(3 * x, 5 * y, 7 * z) for x, y, z in CUBE_V]
    text = (
        f'<?xml version="1.0"?>\n<model unit="millimeter" xmlns="{ns}"><resources>'
        f'<object id="1" type="model">{threemf_mesh(cube, CUBE_T)}</object>'
        '<object id="2" type="model"><components>'
        '<component objectid="1" transform="0 1 0 -1 0 0 0 0 1 10 0 0"/>'
        '<component objectid="1" transform="1 0 0 0 1 0 0 0 -1 0 20 0"/>'
        "</components></object>"
        '<object id="3" type="model"><components><component objectid="2" '
        'transform="2 0 0 0 2 0 0 0 2 1 2 3"/></components></object>'
        '</resources><build><item objectid="3" transform="1 0 0 0 0 1 0 -1 0 5 5 5"/>'
        '<item objectid="1"/></build></model>\n'
    )
    path = tmp_path / "assembly.3mf"
    path.write_bytes(threemf_bytes(text))
    test_the_build_is_the_one_lib3mf_reads(path)
