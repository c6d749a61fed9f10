"""PLY reader: ascii and binary (both byte orders), any scalar types, any list count type.

Declared element counts are bounded by what the body can hold before anything is allocated.
Binary elements of fixed-size records are one `np.frombuffer`; a face element whose lists all
have the same length is one structured read too. Mixed polygon sizes in a binary file need
one sequential walk over the record offsets (the only per-record loop, and only then).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from meshcheck.errors import MeshReadError
from meshcheck.io.text import (
    fan_triangulate,
    normalise_text,
    polygon_size_counts,
    to_float,
    to_int,
    tokenize,
)
from meshcheck.mesh import Mesh, SourceFacts

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip
_FORMATS = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}
_INDEX_NAMES = ("vertex_indices", "vertex_index")
_PLURAL = {"vertex": "vertices", "face": "faces"}


@dataclass(frozen=True)
class _Property:
    name: str
    type: str  # numpy type code without byte order
    count_type: str | None = None  # set for list properties


@dataclass(frozen=True)
class _Element:
    name: str
    count: int
    properties: tuple[_Property, ...]


def read_ply(data: bytes) -> Mesh:
    """Read PLY bytes into a Mesh."""
    encoding, elements, body_offset = _parse_header(data)
    order = _FORMATS[encoding]
    body = memoryview(data)[body_offset:]
    arrays = _read_binary(body, elements, order) if order else _read_ascii(bytes(body), elements)
    vertex_el = _find(elements, "vertex")
    vertices = arrays.get("vertex", np.zeros((0, 3)))
    sizes, flat = arrays.get("face", (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)))
    n_vertices = vertices.shape[0]
    if flat.size:
        bad = (flat < 0) | (flat >= n_vertices)
        if bad.any():
            k = int(np.argmax(bad))
            record = int(np.searchsorted(np.cumsum(sizes), k, side="right"))
            raise MeshReadError(
                "MC003",
                f"face {record}: vertex index {int(flat[k])} is out of range "
                f"(the file has {n_vertices} vertices)",
            )
    faces, face_source = fan_triangulate(sizes, flat)
    short = np.flatnonzero(sizes < 3)
    x_type = next(p.type for p in vertex_el.properties if p.name == "x") if vertex_el else "f4"
    source = SourceFacts(
        format="ply",
        encoding="ascii" if not order else encoding,
        float_precision={"f4": "float32", "f8": "float64"}.get(x_type, x_type),
        polygons=int(sizes.size),
        polygon_sizes=polygon_size_counts(sizes[sizes >= 3]),
        declared={_PLURAL[e.name]: e.count for e in elements if e.name in _PLURAL},
        found={"vertices": n_vertices, "faces": int(sizes.size)},
        short_faces=int(short.size),
        short_face_records=tuple(int(i) for i in short[:20]),
    )
    return Mesh(vertices=vertices, faces=faces, source=source, face_source=face_source)


def _find(elements: tuple[_Element, ...], name: str) -> _Element | None:
    return next((e for e in elements if e.name == name), None)


def _parse_header(data: bytes) -> tuple[str, tuple[_Element, ...], int]:
    if not data.startswith(b"ply"):
        raise MeshReadError("MC001", "not a PLY file: it does not start with 'ply'")
    end = -1
    for marker in (b"end_header\n", b"end_header\r\n", b"end_header\r", b"end_header"):
        end = data.find(marker, 0, 1 << 20)
        if end >= 0:
            body_offset = end + len(marker)
            break
    if end < 0:
        raise MeshReadError("MC013", "PLY header has no 'end_header' line")
    header, _ = normalise_text(data[:end], "ply")
    encoding = ""
    elements: list[_Element] = []
    current: list[_Property] | None = None
    for number, line in enumerate(header.decode("latin-1").split("\n")[1:], start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        key = words[0]
        if key == "format":
            if len(words) < 2 or words[1] not in _FORMATS:
                raise MeshReadError("MC007", f"PLY header line {number}: unknown format {line!r}")
            encoding = words[1]
        elif key == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise MeshReadError("MC001", f"PLY header line {number}: bad element {line!r}")
            current = []
            elements.append(_Element(words[1], int(words[2]), ()))
        elif key == "property":
            if current is None:
                raise MeshReadError("MC001", f"PLY header line {number}: property before element")
            current.append(_parse_property(words, number, line))
            elements[-1] = _Element(elements[-1].name, elements[-1].count, tuple(current))
        else:
            raise MeshReadError("MC001", f"PLY header line {number}: unknown keyword {key!r}")
    if not encoding:
        raise MeshReadError("MC001", "PLY header has no 'format' line")
    _check_elements(elements)
    return encoding, tuple(elements), body_offset


def _parse_property(words: list[str], number: int, line: str) -> _Property:
    if len(words) == 5 and words[1] == "list":
        count_type, item_type = _TYPES.get(words[2]), _TYPES.get(words[3])
        if count_type is None or item_type is None or count_type[0] == "f":
            raise MeshReadError("MC007", f"PLY header line {number}: bad list types {line!r}")
        return _Property(words[4], item_type, count_type)
    if len(words) == 3 and words[1] in _TYPES:
        return _Property(words[2], _TYPES[words[1]])
    raise MeshReadError("MC007", f"PLY header line {number}: unknown property type {line!r}")


def _check_elements(elements: list[_Element]) -> None:
    vertex = next((e for e in elements if e.name == "vertex"), None)
    if vertex is None:
        raise MeshReadError("MC001", "PLY header declares no 'vertex' element")
    names = [p.name for p in vertex.properties]
    if not all(axis in names for axis in "xyz"):
        raise MeshReadError("MC001", "PLY vertex element lacks x, y and z properties")
    face = next((e for e in elements if e.name == "face"), None)
    if face is not None and not any(
        p.count_type and p.name in _INDEX_NAMES for p in face.properties
    ):
        raise MeshReadError("MC001", "PLY face element has no vertex_indices list")


def _scalar_dtype(element: _Element, order: str) -> np.dtype:
    return np.dtype([(p.name or f"_{i}", order + p.type) for i, p in enumerate(element.properties)])


def _read_binary(body: memoryview, elements: tuple[_Element, ...], order: str) -> dict:
    out: dict = {}
    offset = 0
    for element in elements:
        if element.name not in ("vertex", "face") and "face" in out and "vertex" in out:
            break  # nothing after the geometry is needed
        remaining = len(body) - offset
        if all(p.count_type is None for p in element.properties):
            dtype = _scalar_dtype(element, order)
            need = element.count * dtype.itemsize
            if need > remaining:
                raise MeshReadError(
                    "MC013",
                    f"truncated: element '{element.name}' declares {element.count} records "
                    f"({need} bytes) but {remaining} bytes remain",
                )
            records = np.frombuffer(body, dtype=dtype, count=element.count, offset=offset)
            offset += need
            if element.name == "vertex":
                out["vertex"] = _xyz(records)
        else:
            sizes, flat, used = _binary_lists(body, offset, element, order)
            offset += used
            if element.name == "face":
                out["face"] = (sizes, flat)
    return out


def _xyz(records: np.ndarray) -> np.ndarray:
    vertices = np.empty((records.shape[0], 3), dtype=np.float64)
    for axis, name in enumerate("xyz"):
        vertices[:, axis] = records[name]
    return vertices


def _binary_lists(
    body: memoryview, offset: int, element: _Element, order: str
) -> tuple[np.ndarray, np.ndarray, int]:
    """Read an element with list properties; return (sizes, flat indices, bytes used)."""
    props = element.properties
    remaining = len(body) - offset
    smallest = sum(np.dtype(p.count_type or p.type).itemsize for p in props)
    if element.count * smallest > remaining:
        raise MeshReadError(
            "MC013",
            f"truncated: element '{element.name}' declares {element.count} records, "
            f"at least {element.count * smallest} bytes, but {remaining} bytes remain",
        )
    if element.count == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), 0
    first_counts = _peek_counts(body, offset, props, order)
    uniform = _uniform_dtype(props, first_counts, order)
    if uniform is not None and element.count * uniform.itemsize <= remaining:
        records = np.frombuffer(body, dtype=uniform, count=element.count, offset=offset)
        same = all(
            bool((records[f"n_{i}"] == first_counts[i]).all())
            for i, p in enumerate(props)
            if p.count_type
        )
        if same:
            index_prop = _index_position(props)
            flat = records[f"l_{index_prop}"].astype(np.int64).reshape(-1)
            sizes = np.full(element.count, first_counts[index_prop], dtype=np.int64)
            return sizes, flat, element.count * uniform.itemsize
    return _walk_lists(body, offset, element, order)


def _index_position(props: tuple[_Property, ...]) -> int:
    return next(i for i, p in enumerate(props) if p.count_type and p.name in _INDEX_NAMES)


def _peek_counts(body: memoryview, offset: int, props: tuple[_Property, ...], order: str) -> dict:
    counts: dict[int, int] = {}
    for i, p in enumerate(props):
        if p.count_type:
            ctype = np.dtype(order + p.count_type)
            if offset + ctype.itemsize > len(body):
                raise MeshReadError("MC013", "truncated inside a list record")
            n = int(np.frombuffer(body, dtype=ctype, count=1, offset=offset)[0])
            counts[i] = n
            offset += ctype.itemsize + n * np.dtype(p.type).itemsize
        else:
            offset += np.dtype(p.type).itemsize
    return counts


def _uniform_dtype(props: tuple[_Property, ...], counts: dict, order: str) -> np.dtype | None:
    fields = []
    for i, p in enumerate(props):
        if p.count_type:
            fields.append((f"n_{i}", order + p.count_type))
            if counts[i] > 0:
                fields.append((f"l_{i}", order + p.type, (counts[i],)))
            elif p.name in _INDEX_NAMES:
                return None
        else:
            fields.append((f"s_{i}", order + p.type))
    return np.dtype(fields)


def _walk_lists(
    body: memoryview, offset: int, element: _Element, order: str
) -> tuple[np.ndarray, np.ndarray, int]:
    """Sequential walk for lists of varying length: offsets first, then one vectorised gather."""
    props = element.properties
    index_prop = _index_position(props)
    raw = bytes(body[offset:])
    buf = np.frombuffer(raw, dtype=np.uint8)
    layout = [
        (np.dtype(order + (p.count_type or p.type)), np.dtype(p.type).itemsize, p.count_type)
        for p in props
    ]
    starts = np.empty(element.count, dtype=np.int64)
    counts = np.empty(element.count, dtype=np.int64)
    position = 0
    size = len(raw)
    for record in range(element.count):
        for i, (head, item_size, is_list) in enumerate(layout):
            if is_list:
                if position + head.itemsize > size:
                    raise MeshReadError(
                        "MC013", f"truncated: face {record} of {element.count} is cut short"
                    )
                n = int.from_bytes(
                    raw[position : position + head.itemsize],
                    "little" if order == "<" else "big",
                    signed=head.kind == "i",
                )
                if n < 0:
                    raise MeshReadError("MC001", f"face {record}: negative list length {n}")
                if i == index_prop:
                    starts[record] = position + head.itemsize
                    counts[record] = n
                position += head.itemsize + n * item_size
            else:
                position += head.itemsize
    if position > size:
        raise MeshReadError("MC013", f"truncated: the last of {element.count} faces is cut short")
    item = np.dtype(order + props[index_prop].type)
    total = int(counts.sum())
    record_of = np.repeat(np.arange(element.count), counts)
    within = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
    byte_at = starts[record_of] + within * item.itemsize
    gathered = buf[byte_at[:, None] + np.arange(item.itemsize)].reshape(-1).tobytes()
    flat = np.frombuffer(gathered, dtype=item).astype(np.int64)
    return counts, flat, position


def _read_ascii(body: bytes, elements: tuple[_Element, ...]) -> dict:
    text, _ = normalise_text(body, "ply")
    tokens = tokenize(text)
    per_line = np.bincount(tokens.line, minlength=tokens.n_lines)
    record_lines = np.flatnonzero(per_line)
    record_first = np.concatenate(([0], np.cumsum(per_line[record_lines])[:-1]))
    record_len = per_line[record_lines]
    words = tokens.words
    out: dict = {}
    cursor = 0
    for element in elements:
        if "face" in out and "vertex" in out:
            break
        if cursor + element.count > record_lines.size:
            raise MeshReadError(
                "MC013",
                f"truncated: element '{element.name}' declares {element.count} records but "
                f"only {record_lines.size - cursor} lines remain",
            )
        first = record_first[cursor : cursor + element.count]
        length = record_len[cursor : cursor + element.count]
        cursor += element.count
        if element.name == "vertex":
            out["vertex"] = _ascii_vertices(words, first, length, element)
        elif element.name == "face":
            out["face"] = _ascii_faces(words, first, length, element)
    return out


def _ascii_vertices(words: list, first: np.ndarray, length: np.ndarray, element: _Element):
    names = [p.name for p in element.properties]
    if any(p.count_type for p in element.properties):
        raise MeshReadError("MC007", "PLY vertex element with list properties is not supported")
    if length.size and (length != len(names)).any():
        k = int(np.argmax(length != len(names)))
        raise MeshReadError(
            "MC001", f"vertex {k}: {int(length[k])} values, the header declares {len(names)}"
        )
    columns = [names.index(axis) for axis in "xyz"]
    take = (first[:, None] + np.array(columns)).ravel()
    return to_float([words[i] for i in take.tolist()], "PLY vertex").reshape(-1, 3)


def _ascii_faces(words: list, first: np.ndarray, length: np.ndarray, element: _Element):
    """Walk the properties in order with one cursor per record (vectorised over records)."""
    n = first.size
    cursor = first.copy()
    sizes = flat = None
    end = first + length
    for prop in element.properties:
        if prop.count_type is None:
            cursor = cursor + 1
            continue
        counts = to_int([words[i] for i in np.minimum(cursor, len(words) - 1).tolist()], "list")
        if (counts < 0).any() or (cursor + 1 + counts > end).any():
            k = int(np.argmax((counts < 0) | (cursor + 1 + counts > end)))
            raise MeshReadError("MC001", f"face {k}: list length does not match its line")
        if prop.name in _INDEX_NAMES:
            total = int(counts.sum())
            record_of = np.repeat(np.arange(n), counts)
            within = np.arange(total) - np.repeat(np.cumsum(counts) - counts, counts)
            at = cursor[record_of] + 1 + within
            flat = to_int([words[i] for i in at.tolist()], "PLY face index")
            sizes = counts
        cursor = cursor + 1 + counts
    if sizes is None or flat is None:  # excluded by _check_elements; kept for type narrowing
        raise MeshReadError("MC001", "PLY face element has no vertex_indices list")
    return sizes, flat
