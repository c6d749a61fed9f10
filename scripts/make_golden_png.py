"""Regenerate the golden PNG pictures in fixtures/golden_png/ and the README pictures in
docs/images/ (`python scripts/make_golden_png.py`).

Run after a deliberate change of the pictures (the rasterizer, the palette, the view), look at
the new files, then commit them: tests/report/test_raster.py compares every golden picture's
decoded pixels exactly with a fresh render.
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from meshcheck.options import CheckOptions  # noqa: E402
from meshcheck.report.raster import render_png  # noqa: E402
from meshcheck.report.view import defect_view  # noqa: E402

#: fixture → (width, height, view): one of each defect class, and several shells
GOLDEN: dict[str, tuple[int, int, str]] = {
    "open_box.obj": (400, 300, "iso"),
    "fin.obj": (400, 300, "iso"),
    "bowtie.obj": (400, 300, "top"),
    "flipped_face.obj": (400, 300, "iso"),
    "interpenetrating_tetrahedra.obj": (400, 300, "iso"),
    "mirrored_parts.3mf": (400, 300, "iso"),
    "cube.off": (320, 240, "front"),
}

#: pictures for the README: fixture → (file in docs/images, width, height, view)
DOCS: dict[str, tuple[str, int, int, str]] = {
    "open_box.obj": ("open_box.png", 640, 480, "iso"),
    "moebius.obj": ("moebius.png", 640, 480, "iso"),
}


def golden_name(fixture: str, view: str) -> str:
    return f"{fixture}.{view}.png"


def render_fixture(fixture: str, width: int, height: int, view: str) -> bytes:
    return render_png(
        defect_view(str(ROOT / "fixtures" / fixture), CheckOptions()), width, height, view
    )


def main() -> None:
    golden = ROOT / "fixtures" / "golden_png"
    golden.mkdir(exist_ok=True)
    for fixture, (width, height, view) in GOLDEN.items():
        (golden / golden_name(fixture, view)).write_bytes(
            render_fixture(fixture, width, height, view)
        )
    images = ROOT / "docs" / "images"
    images.mkdir(parents=True, exist_ok=True)
    for fixture, (name, width, height, view) in DOCS.items():
        (images / name).write_bytes(render_fixture(fixture, width, height, view))
    print(f"wrote {len(GOLDEN)} golden pictures and {len(DOCS)} README pictures")


if __name__ == "__main__":
    main()
