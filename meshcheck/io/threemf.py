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

import contextlib
import io
import posixpath
import re
import zipfile
from collections.abc import Iterator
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


@dataclass(frozen=True)
class Span:
    """Where one <vertices>/<triangles> list sits in its part's bytes: the whole element
    `text[start:end]`, its contents `text[body_start:body_end]` (empty for `<tag/>`)."""

    start: int
    end: int
    body_start: int
    body_end: int
    tag: bytes  # as written, with its prefix: b"vertices", b"m:triangles"
    empty: bool  # written as an empty element `<tag .../>`


@dataclass
class _Part:
    """One parsed model part: its objects by id, its unit, its big lists (and where they are)."""

    path: str
    root: Any
    blocks: list[bytes]
    unit: str
    objects: dict[str, Any] = field(default_factory=dict)
    text: bytes = b""
    spans: list[Span] = field(default_factory=list)


@contextlib.contextmanager
def _malformed_is_mc001() -> Iterator[None]:
    """Any structural surprise in a hostile archive is MC001 naming it, never a traceback."""
    try:
        yield
    except (TypeError, ValueError, KeyError, AttributeError, IndexError, OverflowError) as error:
        raise MeshReadError("MC001", f"malformed 3MF: {type(error).__name__}: {error}") from None


def read_3mf(data: bytes, max_faces: int | None = None) -> Mesh:
    """Read a 3MF archive into a Mesh: every build item, placed and merged."""
    with _malformed_is_mc001():
        return _read_archive(data, max_faces)


def _read_archive(data: bytes, max_faces: int | None) -> Mesh:
    _, root_part, found = _walk(data, max_faces)
    notes: list[str] = []
    if found.left_out:
        kinds = ", ".join(f"{n} {kind}" for kind, n in sorted(found.left_out.items()))
        notes.append(f"objects left out of the analysis (not solids to print): {kinds}")
    unit = root_part.unit
    if unit != "millimeter":
        notes.append(f"model unit: {unit} (1 unit = {UNITS[unit]:g} mm)")
    notes.append(f"{len(found.placements)} object placement(s) in the build")
    facts = SourceFacts(format="3mf", encoding="zip", float_precision="float64", unit=unit)
    return merge(found.placements, facts, max_faces, notes)


def _walk(data: bytes, max_faces: int | None) -> tuple[_Archive, _Part, _Found]:
    """The archive, its root model part, and every placement its build makes."""
    archive = _Archive(data)
    start = archive.model_path()
    root_part = archive.part(start)
    build = root_part.root.find(f"{{{CORE}}}build")
    if build is None:
        raise MeshReadError("MC001", f"3MF model part {start} has no <build>")
    found = _Found([], {}, max_faces)
    for number, item in enumerate(build.findall(f"{{{CORE}}}item")):
        part = archive.part(_part_path(item, start)) if _has_path(item) else root_part
        transform = _transform(item.get("transform"), f"build item {number + 1}")
        trail = (("", f"build item {number + 1}"),)
        _place(archive, part, item.get("objectid"), transform, found, 0, trail)
    return archive, root_part, found


@dataclass(frozen=True)
class MeshObject:
    """One `<object>` holding a `<mesh>` that the build places — once, however many build
    items or components place it (they share its mesh) — in its own object coordinates."""

    part: str  # the model part it lives in, as named ("/3D/Objects/object_1.model")
    object_id: str
    name: str  # its `name`, or "" when it has none
    placements: int  # how many times the build places it
    vertices: np.ndarray  # (V, 3) float64, object coordinates, as written
    triangles: np.ndarray  # (F, 3) int64, as written
    vertex_span: Span | None  # where its <vertices> list is in the part (None: no list)
    triangle_span: Span | None
    other_children: tuple[str, ...]  # other elements inside its <mesh> (local names)


@dataclass(frozen=True)
class Container:
    """A 3MF archive opened for a repair: its mesh objects and the parts that hold them."""

    root: str  # the root model part's path
    objects: tuple[MeshObject, ...]
    parts: dict[str, bytes]  # model part path (as named) -> its bytes
    archive: Any  # the capped reader of the zip (`member(name)` reads one member)


def mesh_objects(data: bytes, max_faces: int | None = None) -> Container:
    """The mesh objects the build of a 3MF places, each once, with where their lists are."""
    with _malformed_is_mc001():
        return _mesh_objects(data, max_faces)


def _mesh_objects(data: bytes, max_faces: int | None) -> Container:
    archive, root_part, found = _walk(data, max_faces)
    counts: dict[tuple[str, str], int] = {}
    first: dict[tuple[str, str], tuple[_Part, Any, Any]] = {}
    for part, object_id, obj in found.uses:
        key = (part.path.lower(), object_id)
        counts[key] = counts.get(key, 0) + 1
        first.setdefault(key, (part, object_id, obj))
    objects = []
    for key, (part, object_id, obj) in first.items():
        mesh = obj.find(f"{{{CORE}}}mesh")
        name = obj.get("name") or ""
        vertices, triangles = _mesh_arrays(part, mesh, name or f"object {object_id}", max_faces)
        vertex_span, triangle_span = (_span(part, mesh, what) for what in ("vertices", "triangles"))
        lists = {f"{{{CORE}}}vertices", f"{{{CORE}}}triangles"}
        others = tuple(child.tag.rsplit("}", 1)[-1] for child in mesh if child.tag not in lists)
        objects.append(
            MeshObject(
                part.path,
                object_id,
                name,
                counts[key],
                vertices,
                triangles,
                vertex_span,
                triangle_span,
                others,
            )
        )
    parts = {part.path: part.text for part in archive.parts.values()}
    return Container(root_part.path, tuple(objects), parts, archive)


def _span(part: _Part, mesh: Any, what: str) -> Span | None:
    element = mesh.find(f"{{{CORE}}}{what}")
    index = element.get("meshcheck-block") if element is not None else None
    return part.spans[int(index)] if index is not None else None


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
            hollowed, blocks, spans = _hollow(text, path)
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
            part = _Part(path, root, blocks, unit, text=text, spans=spans)
            resources = root.find(f"{{{CORE}}}resources")
            for obj in resources.findall(f"{{{CORE}}}object") if resources is not None else []:
                part.objects[obj.get("id", "")] = obj
            self.parts[key] = part
        return self.parts[key]


def _closing(text: bytes, tag: bytes, start: int) -> re.Match[bytes] | None:
    """The `</tag>` closing the list opened before `start` (found by a byte search, which
    runs at memory speed over a list's megabytes, then matched exactly)."""
    pattern = re.compile(rb"</" + re.escape(tag) + rb"\s*>")
    at = text.find(b"</" + tag, start)
    while at >= 0:
        found = pattern.match(text, at)
        if found is not None:
            return found
        at = text.find(b"</" + tag, at + 1)
    return None


def _hollow(text: bytes, path: str) -> tuple[bytes, list[bytes], list[Span]]:
    """The model XML with every <vertices>/<triangles> list replaced by an empty element that
    names its block, the blocks, and where each was: the structure is then a small DOM, the
    lists stay bytes (and a writer can splice new ones in at the same places). One step per
    list (per object), never per element."""
    pieces: list[bytes] = []
    blocks: list[bytes] = []
    spans: list[Span] = []
    at = 0
    while (match := _OPEN.search(text, at)) is not None:  # the search resumes after a block
        tag = match.group("tag")
        if match.group("empty"):
            body, end = b"", match.end()
            body_start = body_end = match.end()
        else:
            close = _closing(text, tag, match.end())
            if close is None:
                raise MeshReadError("MC013", f"3MF part {path}: <{tag.decode()}> is never closed")
            body, end = text[match.end() : close.start()], close.end()
            body_start, body_end = match.end(), close.start()
        pieces += [text[at : match.start()], b"<%s meshcheck-block='%d'/>" % (tag, len(blocks))]
        blocks.append(body)
        spans.append(
            Span(match.start(), end, body_start, body_end, tag, bool(match.group("empty")))
        )
        at = end
    pieces.append(text[at:])
    return b"".join(pieces), blocks, spans


def _count(block: bytes, element: bytes, pattern: re.Pattern[bytes]) -> int:
    """How many `<element` start tags `block` holds: a byte count when every one is written
    `<element ` without a prefix (what writers do; ~10× faster than the regular expression),
    else the expression's count."""
    plain = block.count(b"<" + element)
    if plain == block.count(b"<" + element + b" ") and b":" + element not in block:
        return plain
    return len(pattern.findall(block))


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
    if any(c in _NUMERIC for name in names for c in name):  # v1 v2 v3: mark them first
        for k, name in enumerate(names):
            marked = marked.replace(b" " + name + b"=", b" " + b"ABC"[k : k + 1] + b"=")
        names = (b"A", b"B", b"C")
    skeleton = marked.translate(None, delete=_NUMERIC + b" \t\r\n")
    tag = element.translate(None, delete=_NUMERIC)
    if skeleton != (b"<" + tag + b"".join(name + b'=""' for name in names) + b"/>") * n:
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
    uses: list[tuple[_Part, str, Any]] = field(default_factory=list)  # (part, id, <object>)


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
        key = f"{part.path} › object {object_id}"  # one object placed twice: its instances
        found.placements.append(
            Placement(names, ident, vertices, triangles, transform, mesh_key=key)
        )
        found.uses.append((part, object_id or "", obj))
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
    n_vertices = _count(vertex_text, b"vertex", _VERTEX)
    n_triangles = _count(triangle_text, b"triangle", _TRIANGLE)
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
    """A repair into another format writes the build merged into one mesh: say what of the
    container is lost (a repair into 3MF keeps it: `meshcheck.repair.container`)."""
    dropped = (
        (
            "3MF build structure (object names, components, build transforms, materials, "
            "slicer settings)",
            "the repaired mesh is written merged, in the build's coordinates (write .3mf to "
            "keep the container)",
        ),
    )
    return with_changes(state, extras={"dropped": dropped})


_TYPES = (
    '<?xml version="1.0" encoding="UTF-8"?>\n<Types xmlns="http://schemas.openxmlformats.org/'
    'package/2006/content-types"><Default Extension="rels" ContentType="application/'
    'vnd.openxmlformats-package.relationships+xml"/><Default Extension="model" ContentType='
    '"application/vnd.ms-package.3dmanufacturing-3dmodel+xml"/></Types>\n'
)
_RELS = (
    '<?xml version="1.0" encoding="UTF-8"?>\n<Relationships xmlns="http://schemas.'
    'openxmlformats.org/package/2006/relationships"><Relationship Target="/3D/3dmodel.model" '
    f'Id="rel0" Type="{MODEL_REL}"/></Relationships>\n'
)


def write(state: MeshState, sizes: Any, flat: Any, carry: bool) -> tuple[bytes, list[str]]:
    """A new 3MF package holding the mesh as one object placed once (a 3MF input repaired
    into 3MF does not come here: its own archive is rewritten, see `threemf_write`)."""
    from meshcheck.io.threemf_write import triangles_list, vertices_list

    model = (
        b'<?xml version="1.0" encoding="UTF-8"?>\n<model unit="millimeter" xml:lang="en-US" '
        b'xmlns="' + CORE.encode() + b'"><resources><object id="1" type="model"><mesh>'
        b"<vertices>" + vertices_list(state.vertices, None, b"") + b"</vertices>"
        b"<triangles>" + triangles_list(state.faces, None, None, b"") + b"</triangles>"
        b'</mesh></object></resources><build><item objectid="1"/></build></model>\n'
    )
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data in (
            ("[Content_Types].xml", _TYPES.encode()),
            ("_rels/.rels", _RELS.encode()),
            ("3D/3dmodel.model", model),
        ):
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.compress_type = zipfile.ZIP_DEFLATED
            archive.writestr(info, data)
    return buffer.getvalue(), ["one 3MF object in millimetres, placed once"]
