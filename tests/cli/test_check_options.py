"""Every option a check names in `OPTIONS` is something a user can set: a `meshcheck check`
flag and a config key of the same spelling, held to one rule (issue 23: MC502 advertised
`needle-ratio`, which neither the command line nor a config accepted)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from meshcheck.batch.config import ConfigError, load_config
from meshcheck.checks import ALL
from meshcheck.cli import main
from meshcheck.cli.check import check as check_command
from tests.conftest import FIXTURES, split_runner

#: for each option a check may name: a valid config value (as TOML) and the value it stands for
_VALID = {
    "timeout": ("5.0", 5.0),
    "max-memory": ('"1GiB"', "1GiB"),
    "allow-open": ("true", True),
    "self-intersections": ("false", False),
    "expect-genus": ("0", 0),
    "expect-components": ("1", 1),
    "crack-tolerance": ("1e-5", 1e-5),
    "high-degree": ("40", 40),
    "needle-ratio": ("1e-4", 1e-4),
    "max-file-size": ('"2GiB"', 2 << 30),
    "max-faces": ("1000", 1000),
    "printer": ('"fdm-0.4"', "fdm-0.4"),
    "min-wall": ("0.8", 0.8),
    "unprintable-wall": ("0.4", 0.4),
    "max-overhang": ("45", 45.0),
    "build-volume": ('"250x210x220"', (250.0, 210.0, 220.0)),
}

NAMED = sorted({(check.code, name) for check in ALL for name in check.options})


def _flags() -> set[str]:
    return {opt for param in check_command.params for opt in (*param.opts, *param.secondary_opts)}


@pytest.mark.parametrize("code,name", NAMED, ids=[f"{c}-{n}" for c, n in NAMED])
def test_each_option_a_check_names_is_a_check_flag(code: str, name: str) -> None:
    assert f"--{name}" in _flags(), f"{code} names {name!r}, which `meshcheck check` lacks"


@pytest.mark.parametrize("code,name", NAMED, ids=[f"{c}-{n}" for c, n in NAMED])
def test_each_option_a_check_names_is_a_config_key(code: str, name: str, tmp_path: Path) -> None:
    text, value = _VALID[name]
    (tmp_path / "meshcheck.toml").write_text(f"{name} = {text}\n")
    config = load_config(str(tmp_path / "meshcheck.toml"))
    assert config.values == {name: value}, f"{code} names {name!r}, which a config lacks"


def _needles(*args: str, cwd: Path) -> tuple[int, dict]:
    target = cwd / "needle_face.obj"
    target.write_bytes((FIXTURES / "needle_face.obj").read_bytes())
    result = split_runner().invoke(
        main, ["check", "--no-cache", "--format", "json", *args, str(target)]
    )
    if result.exit_code == 2:
        return 2, {"stderr": result.stderr}
    data = json.loads(result.output)
    findings = {f["code"]: f["count"] for f in data["files"][0]["findings"]}
    return result.exit_code, {
        "mc502": findings.get("MC502"),
        "ratio": data["options"]["needle_ratio"],
    }


def test_needle_ratio_flag_changes_what_mc502_reports(tmp_path: Path) -> None:
    assert _needles(cwd=tmp_path) == (0, {"mc502": 2, "ratio": 0.001})
    assert _needles("--needle-ratio", "1e-4", cwd=tmp_path) == (0, {"mc502": None, "ratio": 1e-4})
    assert _needles("--needle-ratio", "0.5", cwd=tmp_path) == (0, {"mc502": 2, "ratio": 0.5})


def test_needle_ratio_config_key_and_the_flag_over_it(tmp_path: Path) -> None:
    (tmp_path / "meshcheck.toml").write_text("needle-ratio = 1e-4\n")
    assert _needles(cwd=tmp_path) == (0, {"mc502": None, "ratio": 1e-4})
    assert _needles("--needle-ratio", "1e-3", cwd=tmp_path) == (0, {"mc502": 2, "ratio": 1e-3})


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "abc"])
def test_a_bad_needle_ratio_flag_is_a_usage_error(value: str, tmp_path: Path) -> None:
    code, out = _needles("--needle-ratio", value, cwd=tmp_path)
    assert code == 2
    assert (
        f"Invalid value for '--needle-ratio': {value!r} is not a finite number > 0"
        in (out["stderr"])
    )


@pytest.mark.parametrize(
    "text,shown", [("0", "0"), ("-0.5", "-0.5"), ('"small"', "'small'"), ("true", "True")]
)
def test_a_bad_needle_ratio_config_value_is_a_config_error(
    text: str, shown: str, tmp_path: Path
) -> None:
    path = tmp_path / "meshcheck.toml"
    path.write_text(f"needle-ratio = {text}\n")
    with pytest.raises(ConfigError) as error:
        load_config(str(path))
    assert str(error.value) == f"{path}: needle-ratio must be a finite number > 0, not {shown}"
    code, out = _needles(cwd=tmp_path)
    assert code == 2 and "needle-ratio must be a finite number > 0" in out["stderr"]


def test_the_library_refuses_a_bad_needle_ratio_too() -> None:
    import meshcheck

    with pytest.raises(ValueError, match=r"^needle-ratio must be a finite number > 0, not 0$"):
        meshcheck.check_file(str(FIXTURES / "needle_face.obj"), needle_ratio=0)
