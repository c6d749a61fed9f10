"""Differential tests against pymeshlab and trimesh, and against the corpus consensus.

The peers are not ground truth; where they differ from meshcheck for a known reason the
exception is listed with that reason (see ../shared/corpus/README.md).
"""

from __future__ import annotations

import csv
import warnings

import pytest

import meshcheck
from tests.conftest import CORPUS, FIXTURES, corpus_available

# fixture -> why pymeshlab's answer differs, or cannot be had
PYMESHLAB_EXCEPTIONS = {
    "cube_binary_be.ply": "pymeshlab misreads PLY face lists with a ushort count",
    "wrapped_records.off": "pymeshlab cannot read OFF records that wrap lines",
    "cube_face_texcoords.ply": "pymeshlab refuses quads whose faces carry a texcoord list "
    "('Face with more than 3 vertices')",
    "valence2_quads.obj": "pymeshlab fans each quad from its corner 0, so the two quads at "
    "the valence-2 vertex give one triangle twice: it reports the non-manifold edge this "
    "fixture shows a fan invents",
    "cube_vendor_element_binary_be.ply": "pymeshlab (and trimesh) misread a binary element "
    "other than vertex/face whose lists vary in length ('Unexpected EOF')",
}
COMPARED = [
    p.name
    for p in sorted(FIXTURES.iterdir())
    if p.suffix in {".stl", ".obj", ".ply", ".off"} and p.name not in PYMESHLAB_EXCEPTIONS
]


@pytest.fixture(scope="module")
def pymeshlab():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pytest.importorskip("pymeshlab")


@pytest.mark.parametrize("name", COMPARED)
def test_counts_agree_with_pymeshlab(pymeshlab, name) -> None:
    ms = pymeshlab.MeshSet()
    ms.load_new_mesh(str(FIXTURES / name))
    ms.meshing_remove_duplicate_vertices()
    theirs = ms.get_topological_measures()
    ours = meshcheck.check_file(str(FIXTURES / name)).stats
    # vcg counts unreferenced vertices in its vertex number
    assert ours["vertices"] + ours["unreferenced_vertices"] == theirs["vertices_number"]
    # vcg counts the edges of its triangulation: each n-gon adds n − 3 diagonals (the fan
    # triangles less the polygons), which are not edges of the file
    assert ours["edges"] + ours["faces"] - ours["polygons"] == theirs["edges_number"]
    assert ours["boundary_edges"] == theirs["boundary_edges"]
    assert ours["components"] == theirs["connected_components_number"]
    # vcg counts the face-edge incidences on non-manifold edges, meshcheck the distinct edges
    assert (ours["non_manifold_edges"] == 0) == (theirs["non_two_manifold_edges"] == 0)
    assert ours["non_manifold_edges"] <= theirs["non_two_manifold_edges"]
    if ours["non_manifold_edges"] == 0:  # vcg counts pinch vertices only on edge-manifold meshes
        assert ours["non_manifold_vertices"] == theirs["non_two_manifold_vertices"]
    if ours["genus"] is not None and theirs["is_mesh_two_manifold"]:
        assert ours["genus"] == theirs["genus"]
    if not ours["orientable"]:  # vcg's genus has no orientation test: a Klein bottle is 1
        assert ours["genus"] is None


@pytest.mark.parametrize(
    "name", ["torus.obj", "double_torus.obj", "cube_ascii.stl", "open_box.obj", "klein_bottle.obj"]
)
def test_watertight_and_winding_agree_with_trimesh(name) -> None:
    trimesh = pytest.importorskip("trimesh")
    theirs = trimesh.load(str(FIXTURES / name), process=True, force="mesh")
    ours = meshcheck.check_file(str(FIXTURES / name)).stats
    assert ours["closed"] == theirs.is_watertight
    assert ours["winding_consistent"] == theirs.is_winding_consistent
    assert ours["euler_characteristic"] == theirs.euler_number


def test_trimesh_closes_the_hairline_crack_we_report() -> None:
    """trimesh's default processing merges within a tolerance; the exact weld does not."""
    trimesh = pytest.importorskip("trimesh")
    theirs = trimesh.load(str(FIXTURES / "hairline_crack.stl"), process=True)
    report = meshcheck.check_file(str(FIXTURES / "hairline_crack.stl"))
    assert theirs.is_watertight and not report.stats["closed"]
    assert "MC105" in {f.code for f in report.findings}


def _consensus_rows() -> list[dict]:
    if not corpus_available():
        return []
    with open(CORPUS / "CONSENSUS.tsv", newline="") as handle:
        rows = list(csv.DictReader(handle, delimiter="\t"))
    return rows  # every format in it is read now, glTF included


@pytest.mark.skipif(not corpus_available(), reason="../shared/corpus is not present")
@pytest.mark.parametrize("row", _consensus_rows(), ids=lambda r: r["path"])
def test_corpus_consensus(row) -> None:
    report = meshcheck.check_file(str(CORPUS / row["path"]))
    assert report.status == "ok", report.error
    s = report.stats
    solid = (
        s["closed"]
        and s["winding_consistent"]
        and s["orientable"]
        and not s["non_manifold_vertices"]
    )
    if row["class"] == "closed_oriented_2manifold":
        assert solid
        assert s["genus"] == int(row["total_genus"])
        assert s["components"] == int(row["components"])
    else:
        assert not solid
