"""End to end: the Makefile as a build graph of real files (issue 2).

Each test builds into its own OUT folder, so the repository's results/ is
never touched and the tests can run in any order.
"""

import csv
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
from conftest import PAPER_TOML, REPO, edit_toml, make, make_env

from pipeline.build import graph
from pipeline.model.result_names import SHARED_FOLDER

# Every file `make all` writes into OUT/results, and the module that writes it:
# the stages' own declarations (pipeline.build.graph), which the Makefile's rules come from.
RESULTS = {name: stage.module for name, stage in graph.writer().items()}
STAGES = sorted({s.module for s in graph.stages() if s.folder == "results"})
FIGURE_STAGES = sorted(s.module for s in graph.stages() if s.folder == "paper_figs")
SHARED_STAGES = sorted(s.module for s in graph.stages() if s.folder == "shared")


def tree(out):
    """{relative path: bytes} of every file under out (temporary files too).

    A rerun recording carries random chunk ids: it stands in by its name,
    and same_recordings() compares its content.
    """
    return {
        str(p.relative_to(out)): b"rrd" if p.suffix == ".rrd" else p.read_bytes()
        for p in sorted(Path(out).rglob("*"))
        if p.is_file()
    }


def same_recordings(a, b):
    """Whether every .rrd under a has the same content under b (rerun rrd compare)."""
    for p in sorted(Path(a).rglob("*.rrd")):
        other = Path(b) / p.relative_to(a)
        proc = subprocess.run(
            [str(REPO / ".venv" / "bin" / "rerun"), "rrd", "compare", "--unordered", str(p), str(other)],
            capture_output=True,
            text=True,
        )
        if proc.returncode != 0:
            return False
    return True


def test_all_builds_every_result(reference):
    for name in RESULTS:
        path = reference / "results" / name
        assert path.stat().st_size > 0, name
    assert not list(reference.rglob(".*.tmp"))


def test_second_make_does_nothing(reference):
    assert make("-q", "all", f"OUT={reference}", check=False).returncode == 0


def test_each_stage_prints_one_line(small_run):
    lines = small_run[2].splitlines()  # a build from scratch, -j2: lines may come in any order
    assert all(re.fullmatch(r"wrote \S+(, \S+)* in \d+\.\d\d s", line) for line in lines), lines
    # the params-free stages ran only if their shared outputs were not yet built
    shared = [line for line in lines if line.startswith(f"wrote {SHARED_FOLDER}/")]
    assert len(shared) <= len(SHARED_STAGES), lines
    assert len(lines) - len(shared) == len(STAGES) + len(FIGURE_STAGES), lines
    for name in RESULTS:
        assert sum(bool(re.search(rf"/results/{re.escape(name)}(,| in )", line)) for line in lines) == 1, (name, lines)


def test_other_params_go_to_other_out(small, reference):
    # A different experiment on the same actuator writes every result anew.
    _, out = small
    for name in (n for n, s in graph.writer().items() if not s.index):  # an index is the same for every params file
        assert (out / "results" / name).read_bytes() != (reference / "results" / name).read_bytes(), name
    assert (out / "paper_figs" / "REPORT.md").read_bytes() != (reference / "paper_figs" / "REPORT.md").read_bytes()


def test_bad_params_exit_2_and_write_nothing(tmp_path):
    params = tmp_path / "bad.toml"
    params.write_text(edit_toml(PAPER_TOML.read_text(), "n_springs", "2.5"))
    out = tmp_path / "out"
    proc = make("all", f"PARAMS={params}", f"OUT={out}", check=False)
    assert proc.returncode == 2
    assert "error: " in proc.stderr and "nsee.n_springs = 2.5" in proc.stderr
    assert [p for p in out.rglob("*") if p.is_file()] == []


def _stage_processes(pgid):
    """PIDs of pipeline stages running in process group ``pgid``."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            stat = (proc / "stat").read_text()
            cmdline = (proc / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[2]) == pgid and b"-m" in cmdline and any(a.startswith(b"pipeline.") for a in cmdline):
            found.append(int(proc.name))
    return found


def _interrupt_build(params, out):
    """Start a serial `make all`, send SIGINT to it once a stage is running; return make's status."""
    proc = subprocess.Popen(
        ["make", "--no-print-directory", "-C", str(REPO), "-j1", "all", f"PARAMS={params}", f"OUT={out}"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        env=make_env(),
    )
    deadline = time.monotonic() + 60
    while not _stage_processes(proc.pid):
        assert proc.poll() is None and time.monotonic() < deadline, "no stage started"
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
    return proc.wait(timeout=120)


def test_sigint_mid_stage_leaves_no_partial_output_and_a_parallel_resume_is_byte_identical(small, tmp_path):
    # a finished build with the frequency sweeps' results removed: a serial make
    # rebuilds them and everything downstream. Interrupted in that first stage,
    # it leaves every file as it was (no partial output); `make -j2` then
    # finishes it, byte for byte the uninterrupted build (the recording: in
    # content). A parallel build from scratch is the `small` build itself.
    params, done = small
    reference = tree(done)
    sweep = graph.writer()["fa_phs.csv"]
    interrupted = 0
    for attempt in range(3):  # a stage can, rarely, finish between detection and signal
        out = tmp_path / f"attempt{attempt}"
        shutil.copytree(done, out)  # modification times kept: what depends on the removed files is stale, nothing else
        for name in sweep.outputs:
            (out / "results" / name).unlink()
        if _interrupt_build(params, out) == 0:
            assert tree(out) == reference
            continue
        interrupted += 1
        partial = tree(out)
        assert not all(f"results/{name}" in partial for name in sweep.outputs), "the sweep stage finished"
        for path, content in partial.items():
            assert content == reference[path], f"{path} differs from an uninterrupted build"
        make("-j2", "all", f"PARAMS={params}", f"OUT={out}")
        assert tree(out) == reference
        assert same_recordings(out, done)
        break
    assert interrupted, "no attempt was interrupted mid-stage"


def test_clean_removes_outputs(reference, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(reference, out)
    (out / "results" / ".operating_points.csv.x.tmp").write_text("left by a killed stage")
    make("clean", f"OUT={out}")
    assert [p for p in out.rglob("*") if p.is_file()] == []


def test_help_lists_the_verbs():
    text = make("help").stdout
    for verb in ["all", "test", "bench", "clean", "help"]:
        assert re.search(rf"^{verb} : ", text, re.M), verb


def test_table2_physical_row_is_the_stated_rule_applied_to_the_sweep(reference):
    # the rule read off fa_phs.csv here, independently of pipeline.solvers.crossings: on the
    # 1 Hz grid, eq. (gain)'s window, the first frequency above the gain's maximum
    # whose gain is below 0 dB
    sweep = list(csv.DictReader((reference / "results" / "fa_phs.csv").open()))
    rows = [r for r in csv.DictReader((reference / "results" / "table2.csv").open()) if r["model"] == "physical"]
    for r in rows:
        points = sorted(
            (float(s["freq_Hz"]), float(s["gain_eq_dB"]))
            for s in sweep
            if float(s["grid_step_Hz"]) == 1.0 and s["amplitude_Nm"] == r["amplitude_Nm"]
        )
        peak = max(range(len(points)), key=lambda i: points[i][1])
        below = [f for f, g in points[peak + 1 :] if g < 0]
        if points[peak][1] < 0:
            assert r["status"] == "below_throughout"
        elif below:
            assert r["status"] == "found" and float(r["reproduced_Hz"]) == below[0]
            assert float(r["difference_Hz"]) == float(r["reproduced_Hz"]) - float(r["paper_Hz"])
        else:
            assert r["status"] != "found"


def test_table2_compares_with_the_papers_values(reference):
    import tomllib

    paper = tomllib.loads((REPO / "data" / "paper.toml").read_text())["table2"]
    rows = list(csv.DictReader((reference / "results" / "table2.csv").open()))
    assert [r["model"] for r in rows[:2]] == ["physical", "describing_function"]
    for model, key in (("physical", "physical_Hz"), ("describing_function", "describing_function_Hz")):
        mine = [r for r in rows if r["model"] == model]
        assert [float(r["amplitude_Nm"]) for r in mine] == paper["amplitude_Nm"]
        assert [float(r["paper_Hz"]) for r in mine] == paper[key]
        for r in mine:
            # the paper's stated method, the same for both models
            assert (r["gain_definition"], r["crossing_rule"], float(r["grid_step_Hz"])) == (
                "eq_gain_window",
                "first_below_after_peak",
                1.0,
            )
            assert (r["stiffness"], r["inversion"]) == (
                ("df_maclaurin", "maclaurin") if model == "describing_function" else ("exact_law", "none")
            )


def test_read_columns_reads_what_csv_text_wrote_and_each_rewrite(tmp_path):
    # the parsed file is kept while unchanged: each reader gets its own copy, and a
    # rewrite of the same size (a new inode, as write_atomic makes) is read afresh
    from pipeline.build.stage import csv_text, read_columns, write_atomic

    path = tmp_path / "t.csv"
    x = np.array([0.1, -2.5e-300, np.inf, np.nan, 1 / 3])
    write_atomic(path, csv_text({"x": x, "kind": ["a", "b", "c", "d", "e"], "n": np.arange(5)}))
    first = read_columns(path)
    np.testing.assert_array_equal(first["x"], x)
    assert first["kind"].tolist() == list("abcde") and first["n"].dtype == float
    first["x"][0] = 7.0
    assert read_columns(path)["x"][0] == 0.1
    write_atomic(path, csv_text({"x": x[::-1], "kind": list("edcba"), "n": np.arange(5)}))
    np.testing.assert_array_equal(read_columns(path)["x"], x[::-1])
    write_atomic(path, "x,kind\n")
    empty = read_columns(path)
    assert empty["x"].size == 0 and empty["x"].dtype == float
