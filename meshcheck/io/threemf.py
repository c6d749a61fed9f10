"""3MF reader (Core specification, plus the Production extension's multi-part models that
slicers write): the build's objects, resolved through their components and transforms, merged
into one Mesh.

A 3MF file is an OPC zip: `_rels/.rels` names the model part, whose `<resources>` hold objects
(a `<mesh>` of `<vertices>`/`<triangles>`, or `<components>` placing other objects, possibly in
other parts via `p:path`), and whose `<build>` places objects with 3×4 transforms. Only build
items are geometry; objects of type `support` and `other` are left out (named in a note),
`model` and `solidsupport` objects are analysed. The model's `unit` is recorded (MC503 reads
it). The 3MF specification requires model objects to be closed, consistently oriented
2-manifolds — exactly what meshcheck checks.

Hardened: the zip's members are counted and each is read with a size cap (a zip bomb is MC008),
XML with a DOCTYPE (entity expansion) is refused, component cycles and depth are bounded, and
every index is checked. The big vertex and triangle lists are parsed whole-array (their
attribute values collected by one regular-expression pass per list, converted by numpy), never
one Python object per element.
"""

from __future__ import annotations

import io
import posixpath
import re
import zipfile
from dataclasses import dataclass, field
from typing import Any
from xml.etree import ElementTree

import numpy as np

from meshcheck.core.attributed import MeshState, with_changes
from meshcheck.core.mesh import Mesh, SourceFacts
from meshcheck.io.scene import MM_PER_UNIT as UNITS
from meshcheck.io.scene import Placement, affine, merge
from meshcheck.model import MeshReadError

CORE = "http://schemas.microsoft.com/3dmanufacturing/core/2015/02"
PRODUCTION = "http://schemas.microsoft.com/3dmanufacturing/production/2015/06"
MODEL_REL = "http://schemas.microsoft.com/3dmanufacturing/2013/01/3dmodel"
#: limits against hostile archives
MAX_MEMBERS = 10_000
MAX_RATIO = 400  # uncompressed bytes read per byte of the file
MAX_DEPTH = 32

_OPEN = re.compile(rb"<(?P<tag>(?:[\w.-]+:)?(?:vertices|triangles))\b[^>]*?(?P<empty>/?)>")
_NUMERIC = b"0123456789.+-eE"
#: every byte but those of a number becomes a space (for the fast path's whole-block parse)
_TO_SPACES = bytes(c if c in _NUMERIC else 32 for c in range(256))


def _attribute(name: bytes) -> re.Pattern[bytes]:
    return re.compile(rb"\s" + name + rb"\s*=\s*[\"']([^\"']*)[\"']")


_X, _Y, _Z = _attribute(b"x"), _attribute(b"y"), _attribute(b"z")
_V1, _V2, _V3 = _attribute(b"v1"), _attribute(b"v2"), _attribute(b"v3")
_VERTEX = re.compile(rb"<(?:[\w.-]+:)?vertex\b")
_TRIANGLE = re.compile(rb"<(?:[\w.-]+:)?triangle\b")


@dataclass
class _Part:
    """One parsed model part: its objects by id, its unit, its big lists."""

    path: str
    root: Any
    blocks: list[bytes]
    unit: str
    objects: dict[str, Any] = field(default_factory=dict)


def read_3mf(data: bytes, max_faces: int | None = None) -> Mesh:
    """Read a 3MF archive into a Mesh: every build item, placed and merged."""
    try:
        return _read_archive(data, max_faces)
    except (TypeError, ValueError, KeyError, AttributeError, IndexError, OverflowError) as error:
        raise MeshReadError("MC001", f"malformed 3MF: {type(error).__name__}: {error}") from None


def _read_archive(data: bytes, max_faces: int | None) -> Mesh:
    archive = _Archive(data)
    start = archive.model_path()
    root_part = archive.part(start)
    build = root_part.root.find(f"{{{CORE}}}build")
    if build is None:
        raise MeshReadError("MC001", f"3MF model part {start} has no <build>")
    notes: list[str] = []
    placements: list[Placement] = []
    left_out: dict[str, int] = {}
    found = _Found(placements, left_out, max_faces)
    for number, item in enumerate(build.findall(f"{{{CORE}}}item")):
        part = archive.part(_part_path(item, start)) if _has_path(item) else root_part
        transform = _transform(item.get("transform"), f"build item {number + 1}")
        trail = (("", f"build item {number + 1}"),)
        _place(archive, part, item.get("objectid"), transform, found, 0, trail)
    if left_out:
        kinds = ", ".join(f"{n} {kind}" for kind, n in sorted(left_out.items()))
        notes.append(f"objects left out of the analysis (not solids to print): {kinds}")
    unit = root_part.unit
    if unit != "millimeter":
        notes.append(f"model unit: {unit} (1 unit = {UNITS[unit]:g} mm)")
    notes.append(f"{len(placements)} object placement(s) in the build")
    facts = SourceFacts(format="3mf", encoding="zip", float_precision="float64", unit=unit)
    return merge(placements, facts, max_faces, notes)


class _Archive:
    """The zip, read member by member under caps."""

    def __init__(self, data: bytes) -> None:
        try:
            self.zip = zipfile.ZipFile(io.BytesIO(data))
            names = self.zip.namelist()
        except (zipfile.BadZipFile, ValueError, OSError) as error:
            raise MeshReadError("MC001", f"not a readable 3MF (zip) archive: {error}") from None
        if len(names) > MAX_MEMBERS:
            raise MeshReadError(
                "MC008", f"the archive has {len(names)} members (limit {MAX_MEMBERS})"
            )
        self.names = {name.lstrip("/").lower(): name for name in names}
        self.budget = max(len(data), 64 << 10) * MAX_RATIO
        self.parts: dict[str, _Part] = {}

    def member(self, path: str) -> bytes:
        name = self.names.get(path.lstrip("/").lower())
        if name is None:
            raise MeshReadError("MC001", f"3MF part {path} is missing from the archive")
        try:
            with self.zip.open(name) as handle:
                data = handle.read(self.budget + 1)
        except (zipfile.BadZipFile, OSError, RuntimeError, NotImplementedError) as error:
            raise MeshReadError("MC001", f"3MF part {path} cannot be read: {error}") from None
        if len(data) > self.budget:
            raise MeshReadError(
                "MC008", f"3MF part {path} expands beyond {MAX_RATIO}× the file's size (zip bomb?)"
            )
        self.budget -= len(data)
        return data

    def model_path(self) -> str:
        """The model part `_rels/.rels` names (the usual /3D/3dmodel.model without one)."""
        if "_rels/.rels" not in self.names:
            return "/3D/3dmodel.model"
        rels = _parse(self.member("_rels/.rels"), "_rels/.rels")
        for rel in rels.iter():
            if rel.tag.endswith("Relationship") and rel.get("Type") == MODEL_REL:
                target = rel.get("Target") or ""
                return target if target.startswith("/") else "/" + target
        return "/3D/3dmodel.model"

    def part(self, path: str) -> _Part:
        key = path.lower()
        if key not in self.parts:
            text = self.member(path)
            hollowed, blocks = _hollow(text, path)
            root = _parse(hollowed, path)
            if root.tag != f"{{{CORE}}}model":
                raise MeshReadError(
                    "MC001", f"3MF part {path} is not a 3MF <model> (root {root.tag})"
                )
            unit = root.get("unit", "millimeter")
            if unit not in UNITS:
                raise MeshReadError(
                    "MC001", f"3MF unit {unit!r} is not one the specification names"
                )
            part = _Part(path, root, blocks, unit)
            resources = root.find(f"{{{CORE}}}resources")
            for obj in resources.findall(f"{{{CORE}}}object") if resources is not None else []:
                part.objects[obj.get("id", "")] = obj
            self.parts[key] = part
        return self.parts[key]


def _hollow(text: bytes, path: str) -> tuple[bytes, list[bytes]]:
    """The model XML with every <vertices>/<triangles> list replaced by an empty element that
    names its block, and the blocks: the structure is then a small DOM, the lists stay bytes.
    One step per list (per object), never per element."""
    pieces: list[bytes] = []
    blocks: list[bytes] = []
    at = 0
    for match in _OPEN.finditer(text):
        if match.start() < at:  # inside a block already taken
            continue
        tag = match.group("tag")
        if match.group("empty"):
            body, end = b"", match.end()
        else:
            close = re.compile(rb"</" + re.escape(tag) + rb"\s*>").search(text, match.end())
            if close is None:
                raise MeshReadError("MC013", f"3MF part {path}: <{tag.decode()}> is never closed")
            body, end = text[match.end() : close.start()], close.end()
        pieces += [text[at : match.start()], b"<%s meshcheck-block='%d'/>" % (tag, len(blocks))]
        blocks.append(body)
        at = end
    pieces.append(text[at:])
    return b"".join(pieces), blocks


def _fast_numbers(
    block: bytes, element: bytes, names: tuple[bytes, ...], n: int, dtype: Any
) -> Any:
    """The attribute values of `n` elements written the common way — each element exactly
    `<element a="…" b="…" c="…"/>` in that order, nothing else — as an (n, 3) array, parsed
    in C; None when the block is written any other way (the general path reads it then).

    Exact: the block minus its numbers and whitespace must equal that element's skeleton
    repeated n times, so every value is where the parse takes it from."""
    import warnings

    marked = block
    for k, name in enumerate(names):
        marked = marked.replace(b" " + name + b"=", b" " + b"ABC"[k : k + 1] + b"=")
    skeleton = marked.translate(None, delete=_NUMERIC + b" \t\r\n")
    tag = element.translate(None, delete=_NUMERIC)
    if skeleton != (b"<" + tag + b'A=""B=""C=""/>') * n:
        return None
    text = marked.replace(b"<" + element, b" ").translate(_TO_SPACES)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            values = np.fromstring(text, dtype=dtype, sep=" ")  # text mode: C parsing
    except (ValueError, DeprecationWarning):
        return None
    return values.reshape(-1, 3) if values.size == 3 * n else None


def _parse(data: bytes, path: str) -> Any:
    if re.search(rb"<!DOCTYPE|<!ENTITY", data[:4096] + data[-4096:], re.I) or b"<!ENTITY" in data:
        raise MeshReadError("MC001", f"3MF part {path} declares a DOCTYPE or entities (refused)")
    try:
        return ElementTree.fromstring(data)
    except ElementTree.ParseError as error:
        raise MeshReadError("MC001", f"3MF part {path} is not well-formed XML: {error}") from None


def _has_path(element: Any) -> bool:
    return element.get(f"{{{PRODUCTION}}}path") is not None


def _part_path(element: Any, current: str) -> str:
    target = element.get(f"{{{PRODUCTION}}}path") or current
    resolved = posixpath.normpath(posixpath.join(posixpath.dirname(current), target))
    return resolved if resolved.startswith("/") else "/" + resolved


def _transform(text: str | None, where: str) -> np.ndarray:
    if not text:
        return np.eye(4)
    try:
        values = [float(v) for v in text.split()]
    except ValueError:
        values = []
    if len(values) != 12 or not np.all(np.isfinite(values)):
        raise MeshReadError(
            "MC001", f"3MF {where}: transform {text[:60]!r} is not 12 finite numbers"
        )
    return affine(values)


@dataclass
class _Found:
    """What resolving the build collects."""

    placements: list[Placement]
    left_out: dict[str, int]
    max_faces: int | None


def _place(
    archive: _Archive,
    part: _Part,
    object_id: str | None,
    transform: np.ndarray,
    found: _Found,
    depth: int,
    trail: tuple[tuple[str, str], ...],
) -> None:
    """Append the placements of object `object_id` of `part` under `transform`."""
    if depth > MAX_DEPTH:
        raise MeshReadError("MC001", f"3MF components nest deeper than {MAX_DEPTH} (a cycle?)")
    obj = part.objects.get(object_id or "")
    if obj is None:
        raise MeshReadError("MC003", f"3MF {part.path}: no object with id {object_id!r}")
    kind = obj.get("type", "model")
    if kind not in ("model", "solidsupport"):
        found.left_out[kind] = found.left_out.get(kind, 0) + 1
        return
    name = obj.get("name") or f"object {object_id}"
    trail = (*trail, (name, f"object {object_id}"))
    mesh = obj.find(f"{{{CORE}}}mesh")
    if mesh is not None:
        vertices, triangles = _mesh_arrays(part, mesh, name, found.max_faces)
        names = " › ".join(dict.fromkeys(n for n, _ in trail if n))
        ident = " › ".join(i for _, i in trail)
        found.placements.append(Placement(names, ident, vertices, triangles, transform))
        return
    components = obj.find(f"{{{CORE}}}components")
    for component in components.findall(f"{{{CORE}}}component") if components is not None else []:
        target = archive.part(_part_path(component, part.path)) if _has_path(component) else part
        placed = transform @ _transform(component.get("transform"), f"component of {name}")
        _place(archive, target, component.get("objectid"), placed, found, depth + 1, trail)


def _block(part: _Part, element: Any, what: str) -> bytes:
    if element is None:
        return b""
    index = element.get("meshcheck-block")
    if index is None:
        raise MeshReadError("MC001", f"3MF {part.path}: unreadable <{what}>")
    return part.blocks[int(index)]


def _mesh_arrays(
    part: _Part, mesh: Any, name: str, max_faces: int | None
) -> tuple[np.ndarray, np.ndarray]:
    vertex_text = _block(part, mesh.find(f"{{{CORE}}}vertices"), "vertices")
    triangle_text = _block(part, mesh.find(f"{{{CORE}}}triangles"), "triangles")
    n_vertices = len(_VERTEX.findall(vertex_text))
    n_triangles = len(_TRIANGLE.findall(triangle_text))
    if max_faces is not None and n_triangles > max_faces:
        raise MeshReadError(
            "MC008", f"{name}: {n_triangles} triangles, above --max-faces {max_faces}"
        )
    vertices = _fast_numbers(vertex_text, b"vertex", (b"x", b"y", b"z"), n_vertices, np.float64)
    triangles = _fast_numbers(
        triangle_text, b"triangle", (b"v1", b"v2", b"v3"), n_triangles, np.int64
    )
    try:
        if vertices is None:  # any other layout: each attribute found by name
            columns = [pattern.findall(vertex_text) for pattern in (_X, _Y, _Z)]
            if any(len(c) != n_vertices for c in columns):
                raise MeshReadError("MC001", f"3MF {name}: a <vertex> lacks one of x, y, z")
            vertices = np.array(columns, dtype=np.bytes_).astype(np.float64).T.reshape(-1, 3)
        if triangles is None:
            corners = [pattern.findall(triangle_text) for pattern in (_V1, _V2, _V3)]
            if any(len(c) != n_triangles for c in corners):
                raise MeshReadError("MC001", f"3MF {name}: a <triangle> lacks one of v1, v2, v3")
            triangles = np.array(corners, dtype=np.bytes_).astype(np.int64).T.reshape(-1, 3)
    except (ValueError, OverflowError):
        raise MeshReadError("MC001", f"3MF {name}: a coordinate or index is not a number") from None
    if triangles.size and (triangles.min() < 0 or triangles.max() >= n_vertices):
        bad = int(np.flatnonzero((triangles < 0) | (triangles >= n_vertices))[0] // 3)
        raise MeshReadError(
            "MC003", f"3MF {name}: triangle {bad} names a vertex outside 0..{n_vertices - 1}"
        )
    return vertices, triangles


def read_attributes(state: MeshState, mesh: Mesh, data: bytes) -> MeshState:
    """A repair writes the build merged into one mesh: say what of the container is lost."""
    dropped = (
        (
            "3MF build structure (object names, components, build transforms, materials, "
            "slicer settings)",
            "the repaired mesh is written merged, in the build's coordinates",
        ),
    )
    return with_changes(state, extras={"dropped": dropped})


def write(state: MeshState, sizes: Any, flat: Any, carry: bool) -> tuple[bytes, list[str]]:
    raise NotImplementedError("meshcheck fix does not write 3MF yet")
