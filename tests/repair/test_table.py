"""The repair steps are one table: names unique, every check's `fix` step is in it, and the
pipeline runs exactly the rows a run asks for, in table order."""

from __future__ import annotations

from meshcheck.checks import ALL
from meshcheck.repair.pipeline import FixOptions, repair
from meshcheck.repair.table import BY_NAME, STEPS


def test_names_are_unique_and_engine_steps_have_both_halves() -> None:
    assert len(BY_NAME) == len(STEPS)
    for step in STEPS:
        if step.engine == "pymeshlab":
            assert step.apply is not None and step.describe is not None and step.run is None
        else:
            assert step.run is not None and step.apply is None


def test_every_fixable_check_names_a_step() -> None:
    named = {c.fixable for c in ALL if c.fixable} - {"rewrite"}  # rewrite: the writer itself
    assert named and named <= set(BY_NAME)


def test_default_steps_are_meshchecks_own_and_run_in_table_order() -> None:
    defaults = [s.name for s in STEPS if s.params(FixOptions()) is not None]
    assert defaults == [s.name for s in STEPS if s.default]
    assert all(BY_NAME[name].engine == "meshcheck" for name in defaults)
    import numpy as np

    from meshcheck.core.attributed import Extras, MeshState

    faces = np.array([[0, 1, 2], [0, 2, 1], [0, 1, 3]], dtype=np.int64)
    state = MeshState(
        vertices=np.eye(4, 3),
        faces=faces,
        corners={},
        per_face={
            "polygon": np.arange(3),
            "fan": np.zeros(3, dtype=np.int64),
            "flipped": np.zeros(3, dtype=bool),
        },
        vertex_data=None,
        extras=Extras(source_format="obj", polygon_sizes=np.full(3, 3)),
    )
    records: list = []
    repair(state, FixOptions(), records)
    assert [r.name for r in records] == defaults
