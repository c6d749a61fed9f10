"""The repository's config: `[tool.meshcheck]` in pyproject.toml, or meshcheck.toml.

Each file is governed by the config nearest to it, found from the file's folder upward
(meshcheck.toml wins over pyproject.toml in the same folder), never by the folder meshcheck
runs in; `--config FILE` names one for every file; command-line flags override it. Validation
is strict: an unknown key or a bad value is a ConfigError naming the key and the file, which
the CLI turns into exit code 2.
"""

from __future__ import annotations

import os
import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

from meshcheck.options import OPTION_BY_NAME, OPTION_TABLE, TUNABLE_KINDS, CheckOptions, parse_size

#: the keys a config may hold: the options of `meshcheck.options.OPTION_TABLE` that are config
#: keys, each spelled as its `meshcheck check` flag
_TOP_KEYS = {o.name for o in OPTION_TABLE if o.config}
_EXPECT_KEYS = {"closed", "genus", "components", "allow-open"}


class ConfigError(Exception):
    """A config file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Config:
    path: str | None = None
    values: dict[str, Any] = field(default_factory=dict)
    per_file_ignores: tuple[tuple[str, tuple[str, ...]], ...] = ()
    expectations: tuple[tuple[str, dict[str, Any]], ...] = ()

    @property
    def root(self) -> str:
        return os.path.dirname(os.path.abspath(self.path)) if self.path else os.getcwd()

    @property
    def root_or_none(self) -> str | None:
        """The config's folder, or None without a config file."""
        return os.path.dirname(os.path.abspath(self.path)) if self.path else None

    def options_for(
        self, path: str, base: CheckOptions, fixed: frozenset[str] = frozenset()
    ) -> CheckOptions:
        """The options for one file: per-file ignores and expectations matched on its path.

        `fixed` names the options the command line set; the config never overrides those.
        """
        if not self.per_file_ignores and not self.expectations:
            return base
        rel = os.path.relpath(os.path.abspath(path), self.root).replace(os.sep, "/")
        options = base
        for pattern, codes in self.per_file_ignores:
            if _matches(pattern, rel):
                options = replace(options, ignore=options.ignore + codes)
        for pattern, expect in self.expectations:
            if _matches(pattern, rel):
                changes: dict[str, Any] = {}
                if "genus" in expect:
                    changes["expect_genus"] = expect["genus"]
                if "components" in expect:
                    changes["expect_components"] = expect["components"]
                if expect.get("allow-open") or expect.get("closed") is False:
                    changes["allow_open"] = True
                if expect.get("closed") is True:
                    changes["allow_open"] = False
                options = replace(options, **{k: v for k, v in changes.items() if k not in fixed})
        return options


class ConfigSet:
    """The config that governs each file: the closest one to the file, as ruff finds it.

    With `--config FILE` (or `--isolated`, no config) one config governs every file. Otherwise
    each file's folder is searched upward for its nearest config, so the answer for a file
    never depends on the folder meshcheck was started from. `primary` (the nearest config of
    the first path given) also supplies the run settings: jobs, timeout, fail-on, include and
    exclude. `options_for`'s `rebase(values)` turns another config's values into that
    config's base options (the command line still wins); the CLI gives it.
    """

    def __init__(self, primary: Config, fixed: bool) -> None:
        self.primary = primary
        self._fixed = fixed
        self._by_folder: dict[str, Config] = {}
        self._loaded: dict[str | None, Config] = {primary.path: primary}
        self._bases: dict[str | None, CheckOptions] = {}

    @classmethod
    def choose(cls, paths: list[str], explicit: str | None, isolated: bool) -> ConfigSet:
        if isolated:
            return cls(Config(), fixed=True)
        if explicit:
            return cls(load_config(explicit), fixed=True)
        first = os.path.abspath(paths[0]) if paths else os.getcwd()
        start = first if os.path.isdir(first) else os.path.dirname(first)
        return cls(load_config(find_config(start)), fixed=False)

    def for_file(self, path: str) -> Config:
        """The config governing `path` (ConfigError if the nearest one is invalid)."""
        if self._fixed:
            return self.primary
        folder = os.path.dirname(os.path.abspath(path))
        found = self._by_folder.get(folder)
        if found is None:
            where = find_config(folder)
            found = self._loaded.get(where)
            if found is None:
                found = self._loaded[where] = load_config(where)
            self._by_folder[folder] = found
        return found

    @property
    def used(self) -> tuple[str, ...]:
        """Every config file that governed a file so far (the primary first)."""
        paths = [self.primary.path, *(c.path for c in self._by_folder.values())]
        return tuple(dict.fromkeys(p for p in paths if p))

    def options_for(
        self,
        path: str,
        base: CheckOptions,
        fixed: frozenset[str] = frozenset(),
        rebase: Callable[[dict[str, Any]], CheckOptions] | None = None,
    ) -> CheckOptions:
        """The options for `path`: `base` (the primary config under the command line), or,
        for a file another config governs, `rebase` of that config's values (once per
        config); then its config's per-file ignores and expectations."""
        config = self.for_file(path)
        if config.path != self.primary.path and rebase is not None:
            if config.path not in self._bases:
                self._bases[config.path] = rebase(config.values)
            base = self._bases[config.path]
        return config.options_for(path, base, fixed)


def _matches(pattern: str, rel: str) -> bool:
    import pathspec

    return pathspec.GitIgnoreSpec.from_lines([pattern]).match_file(rel)


def find_config(start: str | None = None) -> str | None:
    """The nearest meshcheck.toml, or pyproject.toml with a [tool.meshcheck] table."""
    folder = os.path.abspath(start or os.getcwd())
    while True:
        candidate = os.path.join(folder, "meshcheck.toml")
        if os.path.isfile(candidate):
            return candidate
        pyproject = os.path.join(folder, "pyproject.toml")
        if os.path.isfile(pyproject) and _has_tool_table(pyproject):
            return pyproject
        parent = os.path.dirname(folder)
        if parent == folder:
            return None
        folder = parent


def _has_tool_table(path: str) -> bool:
    try:
        tool = tomllib.loads(read_small_file(path, MAX_CONFIG_BYTES).decode("utf-8")).get("tool")
    except (SmallFileError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False
    return isinstance(tool, dict) and "meshcheck" in tool


MAX_CONFIG_BYTES = 1 << 20


class SmallFileError(Exception):
    """A settings file that is not a regular file, is too big, or cannot be read."""


def read_small_file(path: str, limit: int) -> bytes:
    """The bytes of a regular file of at most `limit` bytes. A device, FIFO or folder is
    refused without being opened for reading (`/dev/zero` would never end, a FIFO blocks)."""
    import stat

    try:
        mode = os.stat(path).st_mode
        if not stat.S_ISREG(mode):
            raise SmallFileError(f"{path}: not a regular file")
        with open(path, "rb") as handle:
            data = handle.read(limit + 1)
    except OSError as error:
        raise SmallFileError(f"{path}: cannot read: {error.strerror or error}") from None
    if len(data) > limit:
        raise SmallFileError(f"{path}: larger than {limit >> 20} MiB; not a settings file")
    return data


def load_config(path: str | None) -> Config:
    """Read and validate a config file (None: no config)."""
    if path is None:
        return Config()
    try:
        data = tomllib.loads(read_small_file(path, MAX_CONFIG_BYTES).decode("utf-8"))
    except UnicodeDecodeError:
        raise ConfigError(f"{path}: not UTF-8 text") from None
    except SmallFileError as error:
        raise ConfigError(str(error)) from None
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"{path}: not valid TOML: {error}") from None
    except OSError as error:
        raise ConfigError(f"{path}: cannot read: {error.strerror}") from None
    tool = data.get("tool", {})
    if not isinstance(tool, dict):
        raise ConfigError(f"{path}: 'tool' must be a table")
    if os.path.basename(path) == "pyproject.toml":
        data = tool.get("meshcheck", {})
        where = f"{path} [tool.meshcheck]"
    else:
        data = tool.get("meshcheck", data)
        where = path
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: 'meshcheck' must be a table of settings, not {data!r}")
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise ConfigError(
            f"{where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(_TOP_KEYS))})"
        )
    data = _printer_table(data, where)
    values = {
        k: _check_value(k, v, where)
        for k, v in data.items()
        if k not in ("per-file-ignores", "expect")
    }
    ignores = data.get("per-file-ignores", {})
    if not isinstance(ignores, dict):
        raise ConfigError(f"{where}: 'per-file-ignores' must be a table of glob = [codes]")
    per_file = tuple(
        (str(glob), _codes(codes, f"{where}: per-file-ignores {glob!r}"))
        for glob, codes in ignores.items()
    )
    expect = data.get("expect", {})
    if not isinstance(expect, dict):
        raise ConfigError(f"{where}: 'expect' must be a table of glob = {{closed, genus, ...}}")
    expectations = []
    for glob, table in expect.items():
        if not isinstance(table, dict):
            raise ConfigError(f"{where}: expect {glob!r} must be a table")
        bad = sorted(set(table) - _EXPECT_KEYS)
        if bad:
            raise ConfigError(f"{where}: expect {glob!r}: unknown key {bad[0]!r}")
        for key in ("genus", "components"):
            if key in table and (
                not isinstance(table[key], int) or isinstance(table[key], bool) or table[key] < 0
            ):
                raise ConfigError(f"{where}: expect {glob!r}: {key} must be a whole number ≥ 0")
        for key in ("closed", "allow-open"):
            if key in table and not isinstance(table[key], bool):
                raise ConfigError(f"{where}: expect {glob!r}: {key} must be true or false")
        expectations.append((str(glob), dict(table)))
    _expectations_are_checked(values, expectations, where)
    return Config(path, values, per_file, tuple(expectations))


#: the keys of a `[printer]` table: a user profile, `base` (a built-in profile) with values
#: replaced (each spelled as its `meshcheck check` flag)
_PRINTER_KEYS = {
    "base", "min-wall", "unprintable-wall", "max-overhang", "build-volume", "trapped-cavities",
}  # fmt: skip


def _printer_table(data: dict[str, Any], where: str) -> dict[str, Any]:
    """`data` with a `[printer]` table (a user profile) spread into the top-level keys it
    sets (`base` into `printer`), so that one validation and one precedence (the command
    line's flags win) serve both spellings; a key set both ways is refused."""
    table = data.get("printer")
    if not isinstance(table, dict):
        return data
    bad = sorted(set(table) - _PRINTER_KEYS)
    if bad:
        raise ConfigError(
            f"{where}: printer: unknown key {bad[0]!r} (known: {', '.join(sorted(_PRINTER_KEYS))})"
        )
    spread = {k: v for k, v in data.items() if k != "printer"}
    for key, value in table.items():
        name = "printer" if key == "base" else key
        if name in spread:
            raise ConfigError(f"{where}: {name} is set both in [printer] and at the top level")
        spread[name] = value
    if "trapped-cavities" in spread and not isinstance(spread["trapped-cavities"], bool):
        raise ConfigError(f"{where}: printer: trapped-cavities must be true or false")
    return spread


#: the check each `expect` key is judged by: an expectation whose check is not selected
#: would never fire, so the config says something it does not do
_EXPECT_CHECKS = {"genus": "MC203", "components": "MC405"}


def _expectations_are_checked(
    values: dict[str, Any], expectations: list[tuple[str, dict[str, Any]]], where: str
) -> None:
    options = CheckOptions(select=values.get("select", ()), ignore=values.get("ignore", ()))
    for key, code in _EXPECT_CHECKS.items():
        if f"expect-{key}" in values and not options.is_selected(code):
            raise ConfigError(
                f"{where}: expect-{key} is checked by {code}, which select/ignore switch off, "
                f"so it would never fire (select {code[:3]} or {code})"
            )
    for glob, table in expectations:
        for key, code in _EXPECT_CHECKS.items():
            if key in table and not options.is_selected(code):
                raise ConfigError(
                    f"{where}: expect {glob!r}: {key} is checked by {code}, which select/ignore "
                    f"switch off, so it would never fire (select {code[:3]} or {code})"
                )


def _codes(value: Any, where: str) -> tuple[str, ...]:
    from meshcheck.checks import ALL

    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{where}: must be a list of check codes")
    for code in value:
        if not any(c.code.startswith(code.upper()) for c in ALL):
            raise ConfigError(f"{where}: no check code matches {code!r}")
    return tuple(v.upper() for v in value)


def _severities(value: Any, where: str) -> dict[str, str]:
    """The `[severity]` table: check code = "error" | "warning" | "info"."""
    from meshcheck.checks import BY_CODE

    if not isinstance(value, dict):
        raise ConfigError(f'{where}: severity must be a table of CODE = "error"|"warning"|"info"')
    chosen = {}
    for code, level in value.items():
        if str(code).upper() not in BY_CODE:
            raise ConfigError(f"{where}: severity: no check has the code {code!r}")
        if level not in ("error", "warning", "info"):
            raise ConfigError(
                f"{where}: severity {code}: must be error, warning or info, not {level!r}"
            )
        chosen[str(code).upper()] = level
    return chosen


def _check_value(key: str, value: Any, where: str) -> Any:
    """One top-level value, validated by its option's kind (`meshcheck.options.Option`)."""
    option = OPTION_BY_NAME[key]  # (the keys were checked against the table before)
    if option.kind in TUNABLE_KINDS:
        try:
            return option.check(value)
        except ValueError as error:
            raise ConfigError(f"{where}: {error}") from None
    if option.kind == "memory":
        if not (value == "auto" or parse_size(value) is not None):
            raise ConfigError(
                f'{where}: max-memory must be a size like 8GiB, 0 (no limit) or "auto", '
                f"not {value!r}"
            )
        return value
    if option.kind == "codes":
        return _codes(value, f"{where}: {key}")
    if option.kind == "globs":
        if isinstance(value, str):
            value = [value]
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise ConfigError(f"{where}: {key} must be a list of glob patterns")
        return tuple(value)
    if option.kind == "level":
        if value not in ("error", "warning", "info"):
            raise ConfigError(f"{where}: {key} must be error, warning or info, not {value!r}")
        return value
    if option.kind == "severities":
        return _severities(value, where)
    if option.kind == "bool":
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: {key} must be true or false")
        return value
    raise ConfigError(f"{where}: {key}: no rule for a {option.kind} value")  # pragma: no cover
