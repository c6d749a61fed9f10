"""Batch runs: workers, isolation (crash, timeout), discovery, config, baseline, cache."""

from __future__ import annotations

import json
import os
import shutil
import signal
import time

from click.testing import CliRunner

import meshcheck.runner
from meshcheck.cli import main
from meshcheck.options import CheckOptions
from tests.conftest import FIXTURES, split_runner


def run(*args: str) -> tuple[int, str]:
    result = CliRunner().invoke(main, list(args))
    return result.exit_code, result.output


def files_of(out: str) -> dict:
    return {os.path.basename(f["path"]): f for f in json.loads(out)["files"]}


def sample_folder(tmp_path, names=("torus.obj", "open_box.obj", "fin.obj", "cube_ascii.stl")):
    folder = tmp_path / "meshes"
    folder.mkdir()
    for name in names:
        shutil.copy(FIXTURES / name, folder / name)
    return folder


def test_jobs_do_not_change_the_report() -> None:
    base = ("check", "--format", "json", "--exit-zero", "--no-cache", str(FIXTURES))
    one = run(*base, "-j1")[1]
    two = run(*base, "-j2")[1]
    assert one == two and len(json.loads(one)["files"]) >= 35


def test_a_crashing_file_becomes_an_mc014_record(tmp_path, monkeypatch) -> None:
    folder = sample_folder(tmp_path)
    shutil.copy(FIXTURES / "torus.obj", folder / "crash.obj")
    real = meshcheck.runner.analyse_file

    def analyse(path, options, *args, **kwargs):
        if path.endswith("crash.obj"):
            os.kill(os.getpid(), signal.SIGSEGV)
        return real(path, options, *args, **kwargs)

    monkeypatch.setattr(meshcheck.runner, "analyse_file", analyse)
    code, out = run("check", "--format", "json", "--no-cache", "-j2", str(folder))
    records = files_of(out)
    assert code == 1 and len(records) == 5
    assert records["crash.obj"]["error"]["code"] == "MC014"
    assert "signal 11" in records["crash.obj"]["error"]["message"]
    assert records["torus.obj"]["status"] == "ok"


def test_a_slow_file_times_out_as_mc010(tmp_path, monkeypatch) -> None:
    folder = sample_folder(tmp_path, ("torus.obj",))
    shutil.copy(FIXTURES / "torus.obj", folder / "slow.obj")
    real = meshcheck.runner.analyse_file

    def analyse(path, options, *args, **kwargs):
        if path.endswith("slow.obj"):
            time.sleep(30)
        return real(path, options, *args, **kwargs)

    monkeypatch.setattr(meshcheck.runner, "analyse_file", analyse)
    code, out = run("check", "--format", "json", "--no-cache", "--timeout", "1", str(folder))
    records = files_of(out)
    assert records["slow.obj"]["error"]["code"] == "MC010"
    assert records["torus.obj"]["status"] == "ok" and code == 1


def test_fifo_and_symlink_loop_in_a_folder(tmp_path) -> None:
    folder = sample_folder(tmp_path, ("torus.obj",))
    os.mkfifo(folder / "pipe.stl")
    (folder / "loop").symlink_to(folder)
    runner = split_runner()
    result = runner.invoke(
        main, ["check", "--format", "json", "--follow-symlinks", "--no-cache", str(folder)]
    )
    assert result.exit_code == 0
    assert list(files_of(result.stdout)) == ["torus.obj"]
    assert "not a regular file, skipped" in result.stderr and "symlink loop" in result.stderr
    assert run("check", str(folder / "pipe.stl"))[0] == 2


def test_include_and_exclude(tmp_path) -> None:
    folder = sample_folder(tmp_path)
    _, out = run("check", "--format", "json", "--exit-zero", "--exclude", "*.obj", str(folder))
    assert list(files_of(out)) == ["cube_ascii.stl"]
    _, out = run("check", "--format", "json", "--exit-zero", "--include", "t*", str(folder))
    assert list(files_of(out)) == ["torus.obj"]


def test_config_file(tmp_cwd) -> None:
    folder = sample_folder(tmp_cwd)
    (tmp_cwd / "meshcheck.toml").write_text(
        'ignore = ["MC201", "MC204"]\n'
        '[per-file-ignores]\n"meshes/fin.obj" = ["MC102"]\n'
        '[expect]\n"meshes/open_box.obj" = {allow-open = true}\n'
        '"meshes/torus.obj" = {genus = 0}\n'
    )
    code, out = run("check", "--format", "json", "--no-cache", "meshes")
    records = files_of(out)
    assert [f["code"] for f in records["fin.obj"]["findings"]] == ["MC101"]
    assert [(f["code"], f["severity"]) for f in records["open_box.obj"]["findings"]] == [
        ("MC101", "info")
    ]
    assert [f["code"] for f in records["torus.obj"]["findings"]] == ["MC203"]
    assert code == 1
    (tmp_cwd / "meshcheck.toml").write_text("bogus = 1\n")
    code, out = run("check", str(folder))
    assert code == 2 and "unknown key 'bogus'" in out and "meshcheck.toml" in out
    (tmp_cwd / "meshcheck.toml").write_text('fail-on = "sometimes"\n')
    code, out = run("check", str(folder))
    assert code == 2 and "fail-on" in out


def test_pyproject_tool_table_is_found_from_a_subfolder(tmp_cwd, monkeypatch) -> None:
    sample_folder(tmp_cwd, ("fin.obj",))
    (tmp_cwd / "pyproject.toml").write_text('[tool.meshcheck]\nselect = ["MC102"]\n')
    monkeypatch.chdir(tmp_cwd / "meshes")
    _, out = run("check", "--format", "json", "--no-cache", "fin.obj")
    assert [f["code"] for f in files_of(out)["fin.obj"]["findings"]] == ["MC102"]


def test_baseline_reports_only_new_or_worse(tmp_cwd) -> None:
    folder = sample_folder(tmp_cwd)
    code, _ = run("check", "--write-baseline", "base.json", "--no-cache", "meshes")
    assert code == 0
    recorded = json.loads((tmp_cwd / "base.json").read_text())
    assert recorded["files"]["meshes/fin.obj"] == {"MC101": 6, "MC102": 1, "MC201": 5}
    code, out = run("check", "--baseline", "base.json", "--no-cache", "meshes")
    assert code == 0, out
    known = sum(sum(1 for _ in codes) for codes in recorded["files"].values())
    assert f"; {known} known findings suppressed by the baseline" in out
    assert "1 non-manifold edge" in out and "— 3 known findings in the baseline" in out  # fin
    shutil.copy(FIXTURES / "bowtie.obj", folder / "new.obj")
    code, out = run("check", "--format", "json", "--baseline", "base.json", "--no-cache", "meshes")
    records = files_of(out)
    assert code == 1 and records["new.obj"]["findings"] and not records["fin.obj"]["findings"]
    assert json.loads(out)["summary"]["baselined"] == known


def test_cache_hit_miss_and_corruption(tmp_path, monkeypatch) -> None:
    folder = sample_folder(tmp_path)
    cache = tmp_path / "cache"
    args = ("check", "--format", "json", "--exit-zero", "--cache-dir", str(cache), str(folder))
    first = run(*args)[1]
    entries = list(cache.rglob("*.json"))
    assert len(entries) == 4

    def boom(*_a, **_k):
        raise RuntimeError("must not be called on a cache hit")

    monkeypatch.setattr(meshcheck.runner, "analyse_file", boom)
    assert run(*args)[1] == first  # every file from the cache
    for entry in entries:
        entry.write_text("{not json")
    monkeypatch.undo()
    assert run(*args)[1] == first  # corrupt entries ignored, recomputed
    (folder / "torus.obj").write_bytes((FIXTURES / "open_box.obj").read_bytes())
    changed = files_of(run(*args)[1])
    assert changed["torus.obj"]["stats"]["boundary_edges"] == 4


def test_jsonl_streams_the_same_lines_as_the_whole_document(tmp_path) -> None:
    folder = sample_folder(tmp_path)
    streamed = run("check", "--format", "jsonl", "--no-cache", "-j2", str(folder))[1]
    target = tmp_path / "whole.jsonl"
    run("check", "--format", "jsonl", "--no-cache", "-o", str(target), str(folder))
    assert streamed == target.read_text()
    lines = streamed.splitlines()
    assert len(lines) == 5 and "summary" in json.loads(lines[-1])


def test_ctrl_c_stops_workers_prints_a_partial_summary_and_exits_130(tmp_path) -> None:
    import subprocess
    import sys

    shutil.copy(FIXTURES / "torus.obj", tmp_path / "a.obj")
    shutil.copy(FIXTURES / "torus.obj", tmp_path / "slow.obj")
    marker = tmp_path.parent / f"{tmp_path.name}.working"
    # the slow file says it is being worked on (a marker file) before it sleeps: the signal is
    # sent on that evidence, never after a fixed delay that a busy machine can outrun
    script = (
        "import pathlib, time, meshcheck.runner as r\n"
        "real = r.analyse_file\n"
        "def slow(path, options, *args, **kwargs):\n"
        "    if path.endswith('slow.obj'):\n"
        f"        pathlib.Path({str(marker)!r}).write_text('working')\n"
        "        time.sleep(120)\n"
        "    return real(path, options, *args, **kwargs)\n"
        "r.analyse_file = slow\n"
        "from meshcheck.cli import main\n"
        "main()\n"
    )
    paths = [str(tmp_path)]
    proc = subprocess.Popen(
        [sys.executable, "-c", script, "check", "--no-cache", "-j1", "--timeout", "600", *paths],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # a shell starts background jobs with SIGINT ignored, and Python then keeps it ignored:
        # give the child the default disposition a terminal's Ctrl-C meets
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    while not marker.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    if not marker.exists():
        proc.kill()
        out, err = proc.communicate(timeout=60)
        raise AssertionError(f"the slow file was never worked on; stdout: {out!r} stderr: {err!r}")
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, f"exit {proc.returncode}; stdout: {out!r}; stderr: {err!r}"
    assert "interrupted" in err and "of 2 files done" in err and "Traceback" not in err, err


def test_never_writes_over_a_file_found_in_a_folder(tmp_path) -> None:
    folder = sample_folder(tmp_path, ("torus.obj",))
    before = (folder / "torus.obj").read_bytes()
    for option in ("-o", "--write-baseline"):
        code, out = run("check", "--no-cache", option, str(folder / "torus.obj"), str(folder))
        assert code == 2 and "never writes over input" in out
    assert (folder / "torus.obj").read_bytes() == before


def test_cache_entries_depend_on_the_extension(tmp_path) -> None:
    folder = tmp_path / "c"
    folder.mkdir()
    shutil.copy(FIXTURES / "cube.off", folder / "x.off")
    shutil.copy(FIXTURES / "cube.off", folder / "x.stl")
    cache = str(tmp_path / "cache")
    off = files_of(run("check", "--format", "json", "--cache-dir", cache, str(folder / "x.off"))[1])
    stl = files_of(run("check", "--format", "json", "--cache-dir", cache, str(folder / "x.stl"))[1])
    assert off["x.off"]["status"] == "ok" and stl["x.stl"]["status"] == "error"


def test_command_line_flags_beat_config_expectations(tmp_cwd) -> None:
    sample_folder(tmp_cwd, ("torus.obj", "open_box.obj"))
    (tmp_cwd / "meshcheck.toml").write_text('[expect]\n"meshes/**" = {closed = true, genus = 0}\n')
    code, out = run("check", "--format", "json", "--no-cache", "meshes")
    assert code == 1 and "MC203" in {f["code"] for f in files_of(out)["torus.obj"]["findings"]}
    base = ("check", "--format", "json", "--no-cache")
    code, out = run(*base, "--expect-genus", "1", "meshes/torus.obj")
    assert code == 0 and not files_of(out)["torus.obj"]["findings"]
    code, out = run(*base, "--allow-open", "meshes/open_box.obj")
    assert code == 0
    assert {f["severity"] for f in files_of(out)["open_box.obj"]["findings"]} == {"info"}


def test_reports_get_the_usual_file_mode(tmp_path) -> None:
    old = os.umask(0o022)
    try:
        run("check", "--no-cache", "-o", str(tmp_path / "r.txt"), str(FIXTURES / "torus.obj"))
    finally:
        os.umask(old)
    assert (tmp_path / "r.txt").stat().st_mode & 0o777 == 0o644


def test_a_crashing_worker_prints_no_fault_dump(tmp_path) -> None:
    import subprocess
    import sys

    folder = sample_folder(tmp_path, ("torus.obj",))
    shutil.copy(FIXTURES / "torus.obj", folder / "crash.obj")
    script = (
        "import os, signal, meshcheck.runner as r\n"
        "real = r.analyse_file\n"
        "def crash(path, options, *args, **kwargs):\n"
        "    if path.endswith('crash.obj'):\n"
        "        os.kill(os.getpid(), signal.SIGSEGV)\n"
        "    return real(path, options, *args, **kwargs)\n"
        "r.analyse_file = crash\n"
        "from meshcheck.cli import main\n"
        "main()\n"
    )
    result = subprocess.run(
        [sys.executable, "-X", "faulthandler", "-c", script, "check", "--no-cache", str(folder)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 1 and "MC014" in result.stdout, result.stdout + result.stderr
    assert "Fatal Python error" not in result.stderr, result.stderr


def test_a_batch_preloads_the_kernels_only_where_they_were_built(tmp_path, monkeypatch) -> None:
    """A batch loads the C kernels once before its workers fork; an install without them
    (no compiler) runs the numpy path and has nothing to load."""
    from meshcheck.batch import run as batch_run
    from meshcheck.core import self_intersections

    loads: list[bool] = []
    monkeypatch.setattr(self_intersections, "preload", lambda: loads.append(True) or True)
    paths = [str(FIXTURES / "tetrahedron.stl")] * batch_run.PRELOAD_FILES
    options = CheckOptions()
    monkeypatch.setattr(self_intersections, "kernels_cached", lambda: False)
    batch_run.run_batch(paths, lambda _p: options, jobs=1, timeout=60)
    assert loads == []
    monkeypatch.setattr(self_intersections, "kernels_cached", lambda: True)
    batch_run.run_batch(paths, lambda _p: options, jobs=1, timeout=60)
    assert loads == [True]


def test_the_run_plan_reaches_the_workers(monkeypatch) -> None:
    """Each worker analyses as the run's plan says, handed to it (no environment variable
    or module global): a run of one file gives that file the run's -j threads, a run of
    several files one thread each, and every worker the plan's folders and limit."""
    import multiprocessing

    import pytest

    from meshcheck.batch import run as batch_run
    from meshcheck.batch import work
    from meshcheck.runner import error_report

    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("the spy reaches the workers through fork")

    def spy(path, options, plan):
        said = f"{plan.threads} {plan.view_dir} {plan.thumbnail_dir} {plan.memory_limit}"
        return error_report(path, "MC090", said, options)

    monkeypatch.setattr(work, "check_one", spy)
    plan = work.RunPlan(view_dir="/v", thumbnail_dir="/t", memory_limit=0)
    one = batch_run.run_batch(["a.obj"], lambda _p: CheckOptions(), 2, 60, plan)
    assert [r.error["message"] for r in one] == ["2 /v /t 0"]
    two = batch_run.run_batch(["a.obj", "b.obj"], lambda _p: CheckOptions(), 2, 60, plan)
    assert [r.error["message"] for r in two] == ["1 /v /t 0"] * 2
