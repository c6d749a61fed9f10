"""The result cache is untrusted input: authenticated entries, sane records, no leaked
temporary files, pruning, and no writing through symlinked or shared folders."""

from __future__ import annotations

import copy
import errno
import hashlib
import json
import os
import shutil
import stat
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

import meshcheck.runner
from meshcheck.batch import cache
from meshcheck.cli import main
from meshcheck.options import CheckOptions
from meshcheck.runner import check_path
from tests.conftest import FIXTURES

DAY = 86400.0
FINDING = {
    "code": "MC101",
    "name": "boundary-edge",
    "severity": "error",
    "message": "1 hole",
    "count": 4,
    "sample": [1, 2],
}


@pytest.fixture(autouse=True)
def _fresh_cache_state(monkeypatch):
    """Each test is a new process as far as the cache knows: no secret loaded, nothing pruned."""
    monkeypatch.setattr(cache, "_SECRETS", {}, raising=False)
    monkeypatch.setattr(cache, "_PRUNED", set(), raising=False)


@pytest.fixture(scope="module")
def record() -> dict:
    return check_path(str(FIXTURES / "torus.obj"), CheckOptions()).to_dict()


def run(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.output


def entry_key(shard: int, n: int = 0) -> str:
    return f"{shard:02x}{n:062x}-{'b' * 32}-obj"


def entry_path(folder: Path, key: str) -> Path:
    return folder / key[:2] / (key + ".json")


def private_dir(path: Path) -> Path:
    os.mkdir(path, 0o700)
    return path


def sealed(key: str, report: dict) -> str:
    """An entry with a valid MAC, as only this user's meshcheck can make one."""
    text = json.dumps(report)
    secret = cache._secret()
    assert secret is not None
    mac = cache._mac(secret, key, text)
    return json.dumps({"format": cache.FORMAT, "key": key, "mac": mac, "report": text})


def only_entry(folder: Path) -> Path:
    [entry] = list(folder.rglob("*.json"))
    return entry


# --- 1. authentication and validation ------------------------------------------------------


def test_a_copied_entry_does_not_lend_its_verdict(tmp_path) -> None:
    meshes = private_dir(tmp_path / "meshes")
    shutil.copy(FIXTURES / "torus.obj", meshes / "solid.obj")
    shutil.copy(FIXTURES / "open_box.obj", meshes / "holed.obj")
    folder = tmp_path / "cache"
    args = ("check", "--format", "json", "--cache-dir", str(folder))
    code, out = run(*args, str(meshes / "solid.obj"))
    solid = json.loads(out)["files"][0]
    assert code == 0 and solid["verdict"].startswith("closed oriented solid")
    a_entry = only_entry(folder)
    # the same options and extension: only the content hash differs
    b_key = hashlib.sha256((meshes / "holed.obj").read_bytes()).hexdigest() + a_entry.stem[64:]
    target = entry_path(folder, b_key)
    target.parent.mkdir(mode=0o700, exist_ok=True)
    copied = json.loads(a_entry.read_text())
    for forged in (dict(copied, key=b_key), copied):  # the key field rewritten, or verbatim
        target.write_text(json.dumps(forged))
        code, out = run(*args, str(meshes / "holed.obj"))
        holed = json.loads(out)["files"][0]
        assert code == 1
        assert holed["verdict"] != solid["verdict"] and holed["stats"]["boundary_edges"] == 4
        assert cache.get(str(folder), b_key)["verdict"] == holed["verdict"]  # forgery replaced


def test_an_escape_sequence_in_a_cached_verdict_never_reaches_the_terminal(tmp_path) -> None:
    meshes = private_dir(tmp_path / "meshes")
    shutil.copy(FIXTURES / "torus.obj", meshes / "t.obj")
    folder = tmp_path / "cache"
    run("check", "--cache-dir", str(folder), str(meshes / "t.obj"))
    entry = only_entry(folder)
    report = json.loads(json.loads(entry.read_text())["report"])
    report["verdict"] = "\x1b]8;;https://evil.example\x07closed oriented solid\x1b]8;;\x07"
    entry.write_text(sealed(entry.stem, report))  # MAC-valid: only the validator is left
    code, out = run("check", "--cache-dir", str(folder), str(meshes / "t.obj"))
    assert code == 0 and "\x1b" not in out and "\x07" not in out
    assert "t.obj: closed oriented solid, genus 1" in out


def test_a_record_with_control_characters_is_neither_stored_nor_served(tmp_path, record) -> None:
    folder, key = tmp_path / "cache", entry_key(1)
    evil = dict(record, verdict="closed oriented solid\x1b]0;pwned\x07")
    cache.put(str(folder), key, evil)
    assert cache.get(str(folder), key) is None
    assert not entry_path(folder, key).exists()
    cache.put(str(folder), key, record)  # makes the shard folder
    entry_path(folder, key).write_text(sealed(key, evil))
    assert cache.get(str(folder), key) is None
    assert not entry_path(folder, key).exists()  # removed


def _tampered(key: str, report: dict, secret_entry: str) -> dict[str, bytes]:
    envelope = json.loads(secret_entry)
    changed = dict(envelope, report=envelope["report"].replace('"genus": 1', '"genus": 0'))
    assert changed != envelope
    return {
        "report edited, MAC kept": json.dumps(changed).encode(),
        "MAC of another key": sealed(entry_key(1, 99), report)
        .replace(entry_key(1, 99), key)
        .encode(),
        "no MAC (the old format)": json.dumps({"key": key, "report": report}).encode(),
        "MAC stripped": json.dumps({k: v for k, v in envelope.items() if k != "mac"}).encode(),
        "not JSON": b"{not json",
        "empty": b"",
        "nested a million deep": b"[" * 1_000_000,
        "bigger than an entry can be": b" " * (cache.MAX_ENTRY_BYTES + 1),
        "a JSON list": b"[]",
    }


def test_tampered_or_foreign_entries_are_misses_and_are_removed(tmp_path, record) -> None:
    folder, key = tmp_path / "cache", entry_key(1)
    cache.put(str(folder), key, record)
    good = entry_path(folder, key).read_text()
    assert cache.get(str(folder), key) == dict(record, path="")
    for why, content in _tampered(key, record, good).items():
        entry_path(folder, key).write_bytes(content)
        assert cache.get(str(folder), key) is None, why
        assert not entry_path(folder, key).exists(), why


def _mutations() -> dict:
    def finding(**change):
        return lambda r: r["findings"].append(dict(FINDING, **change))

    def stat_(name, value):
        return lambda r: r["stats"].__setitem__(name, value)

    return {
        "status": lambda r: r.update(status="fine"),
        "timings": lambda r: r.update(timings={"read": 0.1}),
        "unknown field": lambda r: r.update(trusted=True),
        "missing source": lambda r: r.pop("source"),
        "format": lambda r: r.update(format="step"),
        "verdict not text": lambda r: r.update(verdict=["closed"]),
        "verdict with C1 CSI": lambda r: r.update(verdict="ok\x9b31m"),
        "verdict with DEL": lambda r: r.update(verdict="ok\x7f"),
        "verdict with a newline": lambda r: r.update(verdict="ok\nfixtures/x.obj: ok"),
        "path with ESC": lambda r: r.update(path="x\x1b[2J.obj"),
        "findings not a list": lambda r: r.update(findings={"MC101": 1}),
        "finding not an object": lambda r: r["findings"].append("MC101"),
        "finding code too long": finding(code="MC1012"),
        "finding code with other digits": finding(code="MC١٠١"),
        "finding code lower case": finding(code="mc101"),
        "finding name": finding(name="Boundary Edge"),
        "finding severity": finding(severity="fatal"),
        "finding message with ESC": finding(message="\x1b]52;c;Y3VybA==\x07"),
        "finding count bool": finding(count=True),
        "finding count negative": finding(count=-1),
        "finding sample float": finding(sample=[1.5]),
        "finding extra field": lambda r: r["findings"].append(dict(FINDING, fix="rm -rf")),
        "stats missing a field": lambda r: r["stats"].pop("genus"),
        "stats extra field": stat_("holes", 0),
        "stats closed as 1": stat_("closed", 1),
        "stats faces as text": stat_("faces", "12"),
        "stats genus negative": stat_("genus", -1),
        "stats volume NaN": stat_("volume", float("nan")),
        "stats area infinite": stat_("area", float("inf")),
        "stats bbox shape": stat_("bbox", [[0.0, 0.0], [1.0, 1.0]]),
        "stats histogram key": stat_("degree_histogram", {"four": 2}),
        "stats histogram zero": stat_("degree_histogram", {"4": 0}),
        "error on an ok record": lambda r: r.update(error={"code": "MC001", "message": "x"}),
        "ok record without stats": lambda r: r.update(stats=None),
        "error record with stats": lambda r: r.update(status="error"),
        "error code outside MC0xx": lambda r: r.update(
            status="error", stats=None, error={"code": "MC101", "message": "x"}
        ),
        "source not an object": lambda r: r.update(source="ascii"),
        "source note with ESC": lambda r: r["source"].update(notes=["\x1b[31m"]),
        "source key with NUL": lambda r: r["source"].update({"a\x00": 1}),
        "source nested deep": lambda r: r["source"].update(deep=[[[[[[[[[[1]]]]]]]]]]),
    }


@pytest.mark.parametrize("mutation", sorted(_mutations()))
def test_the_record_validator_refuses_anything_but_a_sane_file_record(record, mutation) -> None:
    bad = copy.deepcopy(record)
    _mutations()[mutation](bad)
    assert cache.record_problem(bad) is not None
    assert cache.record_problem(record) is None


def test_the_record_validator_refuses_non_records() -> None:
    for value in (None, [], "ok", 1, {"status": "ok"}):
        assert cache.record_problem(value) is not None


def test_real_records_pass_the_validator_and_round_trip(tmp_path) -> None:
    folder = tmp_path / "cache"
    names = ("torus.obj", "open_box.obj", "hostile/obj_garbage.obj", "hostile/empty.stl")
    for n, name in enumerate(names):
        report = check_path(str(FIXTURES / name), CheckOptions()).to_dict()
        assert cache.record_problem(report) is None, name
        cache.put(str(folder), entry_key(n), report)
        assert cache.get(str(folder), entry_key(n)) == dict(report, path=""), name


def test_the_validator_knows_the_schema_fields() -> None:
    from meshcheck.core.stats import STAT_NAMES

    schema = json.loads(
        (Path(meshcheck.runner.__file__).parent / "report" / "report-v1.schema.json").read_text()
    )
    defs = schema["$defs"]
    assert tuple(cache.STATS) == STAT_NAMES
    assert set(cache.STATS) == set(defs["stats"]["required"])
    assert set(cache.RECORD_FIELDS) == set(defs["file"]["required"])
    assert set(cache.FINDING_FIELDS) == set(defs["finding"]["required"])
    assert set(cache.SEVERITIES) == set(defs["finding"]["properties"]["severity"]["enum"])


def test_real_reports_round_trip_through_the_cache(tmp_path, monkeypatch) -> None:
    meshes = private_dir(tmp_path / "meshes")
    names = ["torus.obj", "open_box.obj", "cube_binary_le.ply", "two_shells.stl"]
    names += ["hostile/obj_escape_in_names.obj", "hostile/obj_mtllib_etc_passwd.obj"]
    for name in names:
        shutil.copy(FIXTURES / name, meshes / os.path.basename(name))
    folder = tmp_path / "cache"
    args = ("check", "--format", "json", "--exit-zero", "--cache-dir", str(folder), str(meshes))
    first = run(*args)[1]
    assert len(list(folder.rglob("*.json"))) == len(names)

    def boom(*_a, **_k):
        raise RuntimeError("must not be called on a cache hit")

    monkeypatch.setattr(meshcheck.runner, "analyse_file", boom)
    assert run(*args)[1] == first


# --- the key file --------------------------------------------------------------------------


def test_the_key_is_private_made_once_and_kept_out_of_the_cache_folder(tmp_path, record) -> None:
    folder = tmp_path / "cache"
    cache.put(str(folder), entry_key(1), record)
    key_file = Path(cache.key_path())
    info = key_file.lstat()
    assert stat.S_ISREG(info.st_mode) and stat.S_IMODE(info.st_mode) == 0o600
    assert info.st_size == 32
    first = key_file.read_bytes()
    cache._SECRETS.clear()  # another process
    cache.put(str(folder), entry_key(2), record)
    assert key_file.read_bytes() == first and cache.get(str(folder), entry_key(1)) is not None
    assert not key_file.is_relative_to(cache.default_dir())
    assert [p.name for p in key_file.parent.iterdir() if p.name.startswith(".meshcheck")] == []


@pytest.mark.parametrize("kind", ["group-readable", "symlink", "folder", "short", "not ours"])
def test_a_doubtful_key_file_turns_the_cache_off(tmp_path, record, kind, monkeypatch) -> None:
    key_file = Path(cache.key_path())
    key_file.parent.mkdir(parents=True, exist_ok=True)
    if kind == "symlink":
        real = tmp_path / "elsewhere.key"
        real.write_bytes(os.urandom(32))
        real.chmod(0o600)
        key_file.symlink_to(real)
    elif kind == "folder":
        key_file.mkdir()
    else:
        key_file.write_bytes(os.urandom(5 if kind == "short" else 32))
        key_file.chmod(0o640 if kind == "group-readable" else 0o600)
    if kind == "not ours":
        uid = os.geteuid()
        monkeypatch.setattr(os, "geteuid", lambda: uid + 1)
    folder = tmp_path / "cache"
    cache.put(str(folder), entry_key(1), record)
    assert list(folder.rglob("*.json")) == []
    assert cache.get(str(folder), entry_key(1)) is None
    assert "cache key" in (cache.refusal(str(folder)) or "")


# --- 2. a full disk ------------------------------------------------------------------------


@pytest.mark.parametrize("target", ["os.write", "os.close", "os.replace", "json.dump"])
def test_a_failed_write_leaves_no_temporary_file(tmp_path, record, monkeypatch, target) -> None:
    folder = tmp_path / "cache"
    cache.put(str(folder), entry_key(0x10), record)  # the key and the folder exist: this works
    assert cache.get(str(folder), entry_key(0x10)) is not None
    module_name, name = target.split(".")
    module = {"os": os, "json": json}[module_name]
    real = getattr(module, name)

    def full(*args, **kwargs):
        if name == "close":
            real(*args, **kwargs)  # NFS reports ENOSPC at close, after closing
        raise OSError(errno.ENOSPC, "No space left on device")

    for n in range(20):
        with monkeypatch.context() as patch:
            patch.setattr(module, name, full)
            assert cache.put(str(folder), entry_key(0x20, n), record) is None
    shard = folder / "20"
    left = sorted(p.name for p in shard.iterdir()) if shard.exists() else []
    assert [n for n in left if not n.endswith(".json")] == []
    for n in left:  # whatever was written is a whole, valid entry
        assert cache.get(str(folder), n[:-5]) is not None


def test_prune_sweeps_temporary_files_left_by_a_crash(tmp_path) -> None:
    folder = private_dir(tmp_path / "cache")
    shard = private_dir(folder / "ab")
    old, new = shard / ".tmp-old", shard / ".tmp-new"
    old.write_bytes(b"")
    new.write_bytes(b"")
    then = time.time() - 2 * 3600
    os.utime(old, (then, then))
    assert cache.prune(str(folder)) == 1
    assert not old.exists() and new.exists()


# --- 3. pruning ----------------------------------------------------------------------------


def _aged(folder: Path, keys: list[str], ages: list[float]) -> None:
    now = time.time()
    for key, age in zip(keys, ages, strict=True):
        os.utime(entry_path(folder, key), (now - age, now - age))


def test_prune_keeps_the_most_recently_used_entries_under_the_size_cap(tmp_path, record) -> None:
    folder = tmp_path / "cache"
    keys = [entry_key(i) for i in range(10)]
    for key in keys:
        cache.put(str(folder), key, record)
    _aged(folder, keys, [600.0 - 60 * i for i in range(10)])  # keys[0] is the oldest
    foreign = folder / "00" / "notes.txt"
    foreign.write_text("not an entry")
    cap = sum(entry_path(folder, k).stat().st_size for k in keys[6:])
    assert cache.prune(str(folder), max_bytes=cap) == 6
    assert sorted(p.stem for p in folder.rglob("*.json")) == keys[6:]
    assert foreign.exists()


def test_entries_unused_for_30_days_are_pruned_and_a_hit_is_a_use(tmp_path, record) -> None:
    folder = tmp_path / "cache"
    stale, used, recent = entry_key(1), entry_key(2), entry_key(3)
    for key in (stale, used, recent):
        cache.put(str(folder), key, record)
    _aged(folder, [stale, used, recent], [31 * DAY, 31 * DAY, 2 * DAY])
    assert cache.get(str(folder), used) is not None  # refreshes its mtime
    assert cache.prune(str(folder)) == 1
    assert sorted(p.stem for p in folder.rglob("*.json")) == [used, recent]


def test_put_prunes_once_per_process_and_at_most_once_an_hour(tmp_path, record, monkeypatch):
    calls = []
    monkeypatch.setattr(cache, "_prune", lambda root, *_: calls.append(root.path) or 0)
    folder = tmp_path / "cache"
    for n in range(5):
        cache.put(str(folder), entry_key(n), record)
    assert len(calls) == 1
    cache._PRUNED.clear()  # a second process within the hour
    cache.put(str(folder), entry_key(7), record)
    assert len(calls) == 1
    then = time.time() - 2 * 3600
    os.utime(folder / cache.STAMP, (then, then))
    cache._PRUNED.clear()  # a process two hours later
    cache.put(str(folder), entry_key(8), record)
    assert len(calls) == 2


def test_the_limits_can_be_set_in_the_environment(tmp_path, record, monkeypatch) -> None:
    folder = tmp_path / "cache"
    old = [entry_key(i) for i in range(4)]
    for key in old:
        cache.put(str(folder), key, record)
    _aged(folder, old, [5 * DAY, 4 * DAY, 3 * DAY, 2 * DAY])
    one = entry_path(folder, old[0]).stat().st_size
    monkeypatch.setenv("MESHCHECK_CACHE_MAX_BYTES", str(2 * one))
    monkeypatch.setenv("MESHCHECK_CACHE_MAX_AGE_DAYS", "4.5")
    (folder / cache.STAMP).unlink()
    cache._PRUNED.clear()
    cache.put(str(folder), entry_key(9), record)
    assert sorted(p.stem for p in folder.rglob("*.json")) == [old[3], entry_key(9)]


# --- 4. folders ----------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", ["", "/", "/."])
def test_a_symlinked_cache_folder_is_not_used(tmp_path, record, suffix) -> None:
    real = private_dir(tmp_path / "real")
    link = tmp_path / "link"
    link.symlink_to(real)
    cache.put(str(link) + suffix, entry_key(1), record)
    assert list(real.iterdir()) == []
    cache.put(str(real), entry_key(1), record)
    assert cache.get(str(real), entry_key(1)) is not None
    assert cache.get(str(link) + suffix, entry_key(1)) is None
    assert "symlink" in (cache.refusal(str(link) + suffix) or "")


def test_a_symlinked_shard_folder_is_never_written_or_read_through(tmp_path, record) -> None:
    folder = private_dir(tmp_path / "cache")
    outside = private_dir(tmp_path / "outside")
    key = entry_key(0xAB)
    (folder / "ab").symlink_to(outside)
    cache.put(str(folder), key, record)
    assert list(outside.iterdir()) == []
    other = tmp_path / "other"  # a valid entry for the same key, planted behind the link
    cache.put(str(other), key, record)
    planted = outside / (key + ".json")
    shutil.copy(entry_path(other, key), planted)
    assert cache.get(str(folder), key) is None
    then = time.time() - 60 * DAY
    os.utime(planted, (then, then))
    cache.prune(str(folder), max_bytes=0)
    assert planted.exists()  # nothing is removed through the link either


def test_an_entry_that_is_a_symlink_is_not_followed(tmp_path, record) -> None:
    other, folder = tmp_path / "other", tmp_path / "cache"
    key = entry_key(1)
    cache.put(str(other), key, record)
    cache.put(str(folder), entry_key(1, 1), record)  # the shard folder exists
    link = entry_path(folder, key)
    link.symlink_to(entry_path(other, key))
    assert cache.get(str(folder), key) is None
    assert not link.is_symlink() and entry_path(other, key).exists()


@pytest.mark.parametrize("which", ["cache folder", "shard folder"])
def test_a_folder_writable_by_others_is_not_used(tmp_path, record, which) -> None:
    folder, key = tmp_path / "cache", entry_key(1)
    cache.put(str(folder), key, record)
    os.chmod(folder if which == "cache folder" else folder / key[:2], 0o777)
    assert cache.get(str(folder), key) is None
    cache.put(str(folder), entry_key(1, 1), record)
    assert not entry_path(folder, entry_key(1, 1)).exists()
    if which == "cache folder":
        assert "writable by group or others" in (cache.refusal(str(folder)) or "")


def test_a_folder_owned_by_someone_else_is_not_used(tmp_path, record, monkeypatch) -> None:
    folder, key = tmp_path / "cache", entry_key(1)
    cache.put(str(folder), key, record)  # the key is loaded: only the folder check is left
    uid = os.geteuid()
    with monkeypatch.context() as patch:
        patch.setattr(os, "geteuid", lambda: uid + 1)
        assert cache.get(str(folder), key) is None
        assert "not owned by the current user" in (cache.refusal(str(folder)) or "")
    assert cache.get(str(folder), key) is not None


def test_new_folders_are_private(tmp_path, record) -> None:
    folder = tmp_path / "a" / "cache"
    cache.put(str(folder), entry_key(1), record)
    for path in (folder, folder / entry_key(1)[:2]):
        assert stat.S_IMODE(path.stat().st_mode) == 0o700
    assert stat.S_IMODE(entry_path(folder, entry_key(1)).stat().st_mode) == 0o600


def test_names_that_are_not_entry_keys_are_refused(tmp_path, record) -> None:
    folder = tmp_path / "deep" / "cache"
    for bad in ("../../evil", "../evil", "ab/../../../evil", "", "ab" + "0" * 62 + "-x-obj"):
        cache.put(str(folder), bad, record)
        assert cache.get(str(folder), bad) is None
    assert [p for p in tmp_path.rglob("*evil*")] == []
    assert not folder.exists()
