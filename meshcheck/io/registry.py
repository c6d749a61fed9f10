"""The one list of mesh formats meshcheck reads and writes; every other list derives from it.

A format's code lives in one module, `meshcheck.io.<name>`, which defines its reader (named by
`reader`), `read_attributes(state, mesh, data)` (what a repair must carry: texture coordinates,
groups, vertex properties…) and `write(state, sizes, flat, carry)` (the bytes `meshcheck fix`
writes). Modules are imported on first use, so this table costs `--version` nothing. The CLI's
choices, the folder walk, the repair command, the pre-commit hook's `files` pattern and the
report schema's `format` enum are all derived from `FORMATS` (tests/io/test_registry.py holds
the last two to it).
"""

from __future__ import annotations

import importlib
import os
from dataclasses import dataclass
from types import ModuleType
from typing import Any


@dataclass(frozen=True)
class Format:
    """One mesh file format: its name, extensions, and the module that reads and writes it."""

    name: str
    extensions: tuple[str, ...]  # lower case, with the dot
    title: str  # for messages: "binary or ASCII STL"
    reader: str  # the read function's name in the module
    polygons: bool  # whether the format holds polygons (STL holds triangles only)
    #: a regular expression the file's first bytes match unambiguously (None: no signature);
    #: a file with this signature under another format's extension is reported as misnamed
    magic: bytes | None = None
    module_name: str | None = None  # the module in meshcheck.io, when not the format's name
    writable: bool = True  # whether `meshcheck fix` writes it
    wants_path: bool = False  # the reader takes `path=` (to find files beside it)

    @property
    def module(self) -> ModuleType:
        return importlib.import_module(f"meshcheck.io.{self.module_name or self.name}")

    def read(self, data: bytes, max_faces: int | None = None, path: str | None = None) -> Any:
        """The file's Mesh (raises MeshReadError with a code for what it cannot read)."""
        reader = getattr(self.module, self.reader)
        if self.wants_path:
            return reader(data, max_faces=max_faces, path=path)
        return reader(data, max_faces=max_faces)

    def read_attributes(self, state: Any, mesh: Any, data: bytes) -> Any:
        """`state` with the attributes of `data` that a repair carries."""
        return self.module.read_attributes(state, mesh, data)

    def write(self, state: Any, sizes: Any, flat: Any, carry: bool) -> tuple[bytes, list[str]]:
        """The bytes of `state` (records `sizes`/`flat`), and notes on what writing changed."""
        return self.module.write(state, sizes, flat, carry)  # type: ignore[no-any-return]


FORMATS: tuple[Format, ...] = (
    Format("stl", (".stl",), "binary or ASCII STL", "read_stl", polygons=False),
    Format("obj", (".obj",), "Wavefront OBJ", "read_obj", polygons=True),
    Format("ply", (".ply",), "PLY (ASCII or binary)", "read_ply", True, rb"ply[ \t]*[\r\n]"),
    Format(
        "off",
        (".off",),
        "OFF (and COFF/NOFF/STOFF)",
        "read_off",
        True,
        rb"(ST)?C?N?4?n?OFF[ \t\r\n]",
    ),
    Format(
        "3mf",
        (".3mf",),
        "3MF print job (zip)",
        "read_3mf",
        False,
        rb"PK\x03\x04",
        module_name="threemf",
    ),
    Format(
        "glb",
        (".glb",),
        "binary glTF 2.0",
        "read_glb",
        False,
        rb"glTF",
        module_name="gltf",
        writable=False,
        wants_path=True,
    ),
    Format(
        "gltf",
        (".gltf",),
        "glTF 2.0 (JSON)",
        "read_gltf",
        False,
        module_name="gltf",
        writable=False,
        wants_path=True,
    ),
)

BY_NAME: dict[str, Format] = {f.name: f for f in FORMATS}
BY_EXTENSION: dict[str, Format] = {ext: f for f in FORMATS for ext in f.extensions}
EXTENSIONS: tuple[str, ...] = tuple(BY_EXTENSION)
#: the formats `meshcheck fix` writes
WRITABLE: dict[str, Format] = {ext: f for ext, f in BY_EXTENSION.items() if f.writable}
NAMES: tuple[str, ...] = tuple(BY_NAME)


def format_for(path: str) -> Format | None:
    """The format a path's extension names (case-insensitive), or None."""
    return BY_EXTENSION.get(os.path.splitext(path)[1].lower())


def files_pattern() -> str:
    """The regular expression of mesh file names (the pre-commit hook's `files`)."""
    names = "|".join(ext.lstrip(".") for ext in EXTENSIONS)
    return rf"(?i)\.({names})$"
