"""An option a check names in `OPTIONS` changes what it reports, from the flag and from the
config key (issue 23: MC502 advertised `needle-ratio`, which neither accepted). That each is
a flag and a config key of the option table is `tests/test_option_table.py`'s."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from meshcheck.batch.config import ConfigError, load_config
from meshcheck.cli import main
from tests.conftest import FIXTURES, split_runner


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
