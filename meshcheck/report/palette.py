"""The one colour code of every picture (HTML viewer, PNG), with a shape for each class so the
legend reads without colour too.

Boundary loops are the only saturated red (R ≥ 170, G ≤ 100, B ≤ 100 even after shading, the
contract a test harness reads); every other colour stays outside that range: shell colours are
muted with G close to R, so shading that brings R under 170 brings G down with it. The defect
colours follow the Okabe–Ito set where they can (distinct under the common colour-vision types),
and each class also has its own mark: solid thick lines, dashed lines, diamonds, hatching (the
faces a repair changed, shown by `fix --format html`, are hatched the other way, in sky blue),
dots, and for print readiness vertical stripes (thin walls) and horizontal bands (overhangs).
"""

from __future__ import annotations

#: overlay class → (RGB, mark, legend label)
OVERLAY_STYLE: dict[str, tuple[tuple[int, int, int], str, str]] = {
    "boundary": ((220, 20, 20), "solid line", "hole boundary (MC101)"),
    "nonmanifold": ((230, 159, 0), "dashed line", "non-manifold edge (MC102)"),
    "pinch": ((0, 114, 178), "diamond", "pinch vertex (MC301)"),
    "flip": ((204, 121, 167), "hatched face", "face to flip (MC401/402/403)"),
    "crossing": ((240, 228, 66), "dotted face", "self-intersecting face (MC504)"),
    "thin": ((0, 158, 115), "striped face", "wall thinner than the minimum (MC601)"),
    "overhang": ((117, 112, 179), "banded face", "overhang that needs supports (MC602)"),
    "changed": ((86, 180, 233), "hatched face", "face changed by the repair (fix)"),
}

#: muted shell colours, cycled by shell number (G ≥ 0.8 R: no shade of them reads as red)
SHELL_COLOURS: tuple[tuple[int, int, int], ...] = (
    (178, 190, 200),
    (196, 188, 164),
    (170, 192, 172),
    (200, 184, 196),
    (180, 182, 208),
    (206, 198, 170),
)

#: page and picture background
BACKGROUND = (250, 250, 250)


def shell_colour(shell: int) -> tuple[int, int, int]:
    return SHELL_COLOURS[shell % len(SHELL_COLOURS)]


def hex_colour(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)
