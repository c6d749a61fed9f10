"""Every list of mesh formats derives from `meshcheck.io.registry.FORMATS` — and the files that
cannot import it (the pre-commit hook, the report schema) say the same."""

from __future__ import annotations

import json
import re

import pytest

from meshcheck.io import MESH_EXTENSIONS, format_of, reader_for
from meshcheck.io.registry import BY_NAME, EXTENSIONS, FORMATS, NAMES, WRITABLE, files_pattern
from meshcheck.model import MeshReadError
from meshcheck.repair import writers
from tests.conftest import ROOT


def test_every_format_module_has_a_reader_an_attribute_reader_and_a_writer() -> None:
    for fmt in FORMATS:
        module = fmt.module
        assert callable(getattr(module, fmt.reader)), fmt.name
        assert callable(module.read_attributes) and callable(module.write), fmt.name
        assert all(ext.startswith(".") and ext == ext.lower() for ext in fmt.extensions)


def test_derived_lists_agree_with_the_registry() -> None:
    assert MESH_EXTENSIONS == EXTENSIONS and {".stl", ".obj", ".ply", ".off"} <= set(EXTENSIONS)
    assert set(writers.FORMATS) == set(WRITABLE) <= set(EXTENSIONS)
    assert set(writers.EXTENSIONS) == {f.name for f in WRITABLE.values()}
    for ext in EXTENSIONS:
        assert format_of("part" + ext.upper()) == BY_NAME[format_of("x" + ext)].name
        assert reader_for("x" + ext) is not None
    with pytest.raises(MeshReadError) as refused:
        reader_for("x.3ds")
    assert refused.value.code == "MC007"


def test_pre_commit_hook_files_pattern_is_the_registrys() -> None:
    text = (ROOT / ".pre-commit-hooks.yaml").read_text()
    pattern = re.search(r"^\s*files:\s*(.+)$", text, re.M)
    assert pattern is not None and pattern.group(1).strip() == files_pattern()
    assert re.search(files_pattern(), "models/Part.STL") and not re.search(
        files_pattern(), "part.stl.orig"
    )


def test_report_schema_format_enum_is_the_registrys() -> None:
    schema = json.loads((ROOT / "meshcheck" / "report" / "report-v1.schema.json").read_text())
    found = []

    def walk(node: object) -> None:
        if isinstance(node, dict):
            if "format" in node and isinstance(node["format"], dict) and "enum" in node["format"]:
                found.append(node["format"]["enum"])
            for value in node.values():
                walk(value)
        elif isinstance(node, list):
            for value in node:
                walk(value)

    walk(schema)
    assert found and all(enum == [*NAMES, None] for enum in found)


def test_fuzz_harness_covers_every_registered_format() -> None:
    import importlib.util

    spec = importlib.util.spec_from_file_location("fuzz_readers", ROOT / "fuzz" / "fuzz_readers.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert tuple(module.FORMATS) == NAMES
