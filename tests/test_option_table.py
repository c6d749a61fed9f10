"""Every option is declared once, in `meshcheck.options.OPTION_TABLE` (issue 26 item 2), and the
places that spell options are held to it: CheckOptions' fields, `meshcheck check`'s flags, the
config's keys, the report's `options`, the cache key, the per-file precedence and every
check's `OPTIONS`."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from meshcheck.batch.config import ConfigError, load_config
from meshcheck.checks import ALL
from meshcheck.cli.check import _cli_fixed
from meshcheck.cli.check import check as check_command
from meshcheck.options import OPTION_BY_NAME, OPTION_TABLE, CheckOptions

#: a valid config value (as TOML) for each config key, and the value the config holds for it
VALID = {
    "weld-tolerance": ("1e-5", 1e-5),
    "select": ('["MC1"]', ("MC1",)),
    "ignore": ('"MC502"', ("MC502",)),
    "fail-on": ('"warning"', "warning"),
    "allow-open": ("true", True),
    "expect-genus": ("0", 0),
    "expect-components": ("1", 1),
    "crack-tolerance": ("1e-5", 1e-5),
    "high-degree": ("40", 40),
    "needle-ratio": ("1e-4", 1e-4),
    "self-intersections": ("false", False),
    "severity": ('{MC506 = "error"}', {"MC506": "error"}),
    "printer": ('"fdm-0.4"', "fdm-0.4"),
    "min-wall": ("0.8", 0.8),
    "unprintable-wall": ("0.4", 0.4),
    "max-overhang": ("45", 45.0),
    "build-volume": ('"250x210x220"', (250.0, 210.0, 220.0)),
    "trapped-cavities": ("true", True),
    "max-file-size": ('"2GiB"', 2 << 30),
    "max-faces": ("1000", 1000),
    "jobs": ("2", 2),
    "timeout": ("5", 5.0),
    "max-memory": ('"1GiB"', "1GiB"),
    "include": ('["*.stl"]', ("*.stl",)),
    "exclude": ('"*.obj"', ("*.obj",)),
}
#: the config keys that are tables of their own (validated by their structure)
TABLES = {"per-file-ignores", "expect"}
CONFIG_KEYS = sorted(o.name for o in OPTION_TABLE if o.config)


def test_every_field_of_check_options_is_one_option_of_the_table() -> None:
    declared = [o.field for o in OPTION_TABLE if o.field is not None]
    assert sorted(declared) == sorted(f.name for f in dataclasses.fields(CheckOptions))
    assert len(OPTION_BY_NAME) == len(OPTION_TABLE)  # each name once


def _flags() -> dict[str, str]:
    """`meshcheck check`'s flags, each mapped to the parameter it sets."""
    return {
        opt: str(param.name)
        for param in check_command.params
        for opt in (*param.opts, *param.secondary_opts)
    }


@pytest.mark.parametrize("name", [o.name for o in OPTION_TABLE if o.flag])
def test_each_option_with_a_flag_is_a_flag_of_check(name: str) -> None:
    option = OPTION_BY_NAME[name]
    flags = _flags()
    assert f"--{name}" in flags, f"the table says --{name} exists; `meshcheck check` lacks it"
    if option.field is not None and option.kind != "weld":  # the flag sets the field
        assert flags[f"--{name}"] == option.field


def test_each_flag_that_sets_an_option_is_in_the_table() -> None:
    fields = {f.name for f in dataclasses.fields(CheckOptions)}
    flagged = {o.name for o in OPTION_TABLE if o.flag}
    for opt, param in _flags().items():
        if param in fields and not opt.startswith("--no-"):
            assert opt[2:] in flagged, f"{opt} sets CheckOptions.{param} but is not in the table"


def test_the_valid_values_cover_every_config_key() -> None:
    assert sorted(VALID) == sorted(set(CONFIG_KEYS) - TABLES)


@pytest.mark.parametrize("name", sorted(VALID))
def test_each_config_key_takes_its_value_and_refuses_a_bad_one(name: str, tmp_path: Path) -> None:
    text, value = VALID[name]
    toml = tmp_path / "meshcheck.toml"
    toml.write_text(f"{name} = {text}\n")
    assert load_config(str(toml)).values == {name: value}
    toml.write_text(f"{name} = [[1]]\n")  # no option takes a list of lists
    with pytest.raises(ConfigError, match=name):
        load_config(str(toml))


def test_a_key_outside_the_table_is_refused(tmp_path: Path) -> None:
    toml = tmp_path / "meshcheck.toml"
    toml.write_text("zero-area-ratio = 1e-9\n")  # a field, but not a config key
    with pytest.raises(ConfigError, match="unknown key 'zero-area-ratio'"):
        load_config(str(toml))


def test_the_report_states_the_options_with_a_report_key_in_table_order() -> None:
    reported = CheckOptions(printer="fdm-0.4").as_report_dict()
    assert list(reported) == [o.report for o in OPTION_TABLE if o.report]
    assert reported["weld"] == {"mode": "exact", "tolerance": 0.0}
    assert reported["printer"]["min_wall"] == 0.8


def test_the_cache_key_holds_every_option_that_changes_a_report() -> None:
    base = CheckOptions()
    changed = {
        "weld": "none", "weld_tolerance": 1e-3, "select": ("MC1",), "ignore": ("MC5",),
        "fail_on": "info", "expect_genus": 1, "expect_components": 2, "allow_open": True,
        "crack_tolerance": 1e-3, "high_degree": 9, "needle_ratio": 0.5,
        "zero_area_ratio": 1e-9, "sample_size": 3, "max_file_size": 1 << 20, "max_faces": 5,
        "self_intersections": False, "printer": "resin", "min_wall": 1.0,
        "unprintable_wall": 0.5, "max_overhang": 30.0, "build_volume": (1.0, 2.0, 3.0),
        "trapped_cavities": True, "severity": (("MC506", "error"),),
    }  # fmt: skip
    cached = {o.field for o in OPTION_TABLE if o.field and o.cache}
    assert sorted(changed) == sorted(cached)
    for name, value in changed.items():
        other = dataclasses.replace(base, **{name: value}).cache_dict()
        assert other != base.cache_dict(), f"{name} changes a report but not the cache key"
    assert dataclasses.replace(base, timings=True).cache_dict() == base.cache_dict()


def test_a_per_file_option_given_on_the_command_line_is_fixed() -> None:
    per_file = [o for o in OPTION_TABLE if o.per_file]
    args = type("Args", (), {str(o.field): None for o in per_file})()
    assert _cli_fixed(args) == frozenset()  # type: ignore[arg-type]
    for option in per_file:
        setattr(args, str(option.field), 0 if option.kind == "whole" else True)
        assert str(option.field) in _cli_fixed(args)  # type: ignore[arg-type]


NAMED = sorted({(check.code, name) for check in ALL for name in check.options})


@pytest.mark.parametrize("code,name", NAMED, ids=[f"{c}-{n}" for c, n in NAMED])
def test_each_option_a_check_names_is_in_the_table(code: str, name: str) -> None:
    option = OPTION_BY_NAME.get(name)
    assert option is not None, f"{code} names {name!r}, which the option table lacks"
    assert option.flag and option.config, f"{code} names {name!r}, which a user cannot set"


def test_the_checks_own_options_of_the_table() -> None:
    """Each check value a user may tune is owned (named in `OPTIONS`) by a check, so that
    `explain` and the catalogue can say which checks an option changes."""
    owned = {name for _, name in NAMED}
    tunables = {o.name for o in OPTION_TABLE if o.tunable and o.flag and not o.own_flag}
    assert tunables <= owned, sorted(tunables - owned)
