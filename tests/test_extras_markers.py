"""A base install (`pip install .` plus pytest, no extras) skips what needs an extra, with the
install command as the reason; it neither fails those tests nor waits on them.

The suite is run again in a child pytest whose interpreter cannot import the extras: a
`sitecustomize` on PYTHONPATH sets their names to None in sys.modules, so `import pymeshlab`
raises ImportError and `importlib.util.find_spec("pymeshlab")` is None, in the child and in every
`meshcheck` process it starts (they inherit PYTHONPATH). That is what a base install looks like
to the tests and to the product, in the venv that has every extra.
"""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

from tests.conftest import EXTRAS, ROOT

HIDDEN = ("pymeshlab", "manifold3d", "DracoPy")
SHIM = (
    "import os, sys\n"
    "for name in os.environ.get('MESHCHECK_TEST_HIDE', '').split(','):\n"
    "    if name:\n"
    "        sys.modules[name] = None  # import fails as if it were not installed\n"
)
REPAIR = EXTRAS["requires_repair"][1]
DRACO = EXTRAS["requires_draco"][1]

#: node id -> (outcome, skip reason or None): one test of each way a mark is given.
EXPECTED = {
    # a decorator
    "tests/repair/test_repair.py::test_dry_run_writes_nothing": ("skipped", REPAIR),
    # a decorator on a test that starts `meshcheck fix` in a subprocess (it waited 60 s for an
    # engine child that a base install never starts: fix exits 2 at once, asking for the extra)
    "tests/batch/test_lifetime.py::test_sigterm_of_fix_stops_the_engine_and_writes_nothing": (
        "skipped",
        REPAIR,
    ),
    # given by conftest: parametrized by a Draco-compressed fixture
    "tests/checks/test_fixtures_expected.py::test_stats_match_construction[draco_assembly.glb]": (
        "skipped",
        DRACO,
    ),
    "tests/checks/test_golden.py::test_report_matches_golden[draco_assembly.glb.json]": (
        "skipped",
        DRACO,
    ),
    # and what needs no extra still runs, in the same child
    "tests/repair/test_repair.py::test_fix_without_the_repair_extra_says_how_to_install_it": (
        "passed",
        None,
    ),
    "tests/checks/test_fixtures_expected.py::test_stats_match_construction[assembly.glb]": (
        "passed",
        None,
    ),
}
MODULE_MARKED = "tests/repair/test_fix_3mf.py"  # `pytestmark` for the whole module


def outcomes(junit: Path) -> dict[str, tuple[str, str | None]]:
    """node id -> (outcome, skip reason) from a JUnit XML report (module-level tests only: the
    class name is the module's dotted path)."""
    found = {}
    for case in ET.parse(junit).getroot().iter("testcase"):
        node = case.attrib["classname"].replace(".", "/") + ".py::" + case.attrib["name"]
        skipped = case.find("skipped")
        if skipped is not None:
            found[node] = ("skipped", skipped.attrib["message"])
        elif case.find("failure") is not None or case.find("error") is not None:
            found[node] = ("failed", None)
        else:
            found[node] = ("passed", None)
    return found


def test_without_the_extras_the_tests_that_need_them_are_skipped_with_the_reason(
    tmp_path: Path,
) -> None:
    shim = tmp_path / "shim"
    shim.mkdir()
    (shim / "sitecustomize.py").write_text(SHIM)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(shim), env.get("PYTHONPATH", "")) if p)
    env["MESHCHECK_TEST_HIDE"] = ",".join(HIDDEN)
    for name in HIDDEN:  # the shim works: each hidden extra is missing in the child
        probe = subprocess.run(
            [sys.executable, "-c", f"import {name}"], env=env, capture_output=True, text=True
        )
        said = f"ModuleNotFoundError: import of {name} halted; None in sys.modules"
        assert probe.returncode == 1 and probe.stderr.splitlines()[-1] == said, probe.stderr
    junit = tmp_path / "junit.xml"
    child = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            f"--junitxml={junit}",
            *EXPECTED,
            MODULE_MARKED,
        ],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert junit.is_file(), child.stdout + child.stderr
    got = outcomes(junit)
    assert {node: got.get(node) for node in EXPECTED} == EXPECTED, child.stdout
    module = {node: result for node, result in got.items() if node.startswith(MODULE_MARKED)}
    assert len(module) >= 8 and set(module.values()) == {("skipped", REPAIR)}, child.stdout
    assert child.returncode == 0, child.stdout + child.stderr
