"""The benchmark's verdicts against the performance issue's targets (bench/targets.py)."""

from __future__ import annotations

from bench import targets


def _m(case: str, fmt: str, tool: str, best: float, rss_mib: float = 10.0) -> dict:
    return {
        "case": case,
        "format": fmt,
        "tool": tool,
        "best_s": best,
        "ok": True,
        "peak_rss_mib": rss_mib,
    }


def test_met_and_missed_targets_with_their_reasons() -> None:
    raw = {
        "single": [
            _m("torus 1M", "stl", "meshcheck", 2.0, 500),
            _m("torus 1M", "stl", "admesh", 4.0),
            _m("torus 1M", "stl", "trimesh", 4.0),
            _m("torus 4M", "stl", "meshcheck", 8.0, 4e6 * 410 / 2**20),
            _m("torus 4M", "stl", "trimesh", 40.0),
        ],
        "stage_profiles": {"stl torus 1M": {"weld": 0.5, "topology": 1.0, "_wall": 2.0}},
        "batch": [
            {"tool": "meshcheck -j1", "best_s": 6.0, "files": 2000, "ok": True},
            {"tool": "meshcheck -j2", "best_s": 4.0, "files": 2000, "ok": True},
        ],
    }
    rows = {line.split(" | ")[0][2:]: line for line in targets.target_lines(raw) if "|" in line}
    assert rows["STL 1M: time vs ADMesh --exact"].endswith("| 0.500× | met |")
    assert rows["STL 1M: time vs trimesh"].endswith("| 0.500× | missed (topology 67%, weld 33%) |")
    assert rows["STL 4M: time vs trimesh"].endswith("| 0.200× | met |")
    assert rows["STL 4M: peak RSS per triangle"].endswith("| 410 B | missed |")
    assert rows["batch: time per small file, -j1"].endswith("| 3.00 ms | met |")
    assert rows["batch: -j2 speed-up over -j1"].endswith("| 1.50× | missed |")
    assert "STL 4M: time vs ADMesh --exact" not in rows  # no ADMesh run: no verdict


def test_the_section_is_replaced_not_repeated() -> None:
    doc = "# B\n\n## Results\n\n### Wall time\n\nx\n"
    once = targets.replace_section(doc, [targets.HEADING, "", "first", ""])
    twice = targets.replace_section(once, [targets.HEADING, "", "second", ""])
    assert twice.count(targets.HEADING) == 1 and "second" in twice and "first" not in twice
    assert "### Wall time" in twice
