"""End to end: the Makefile as a build graph of real files (issue 2).

Each test builds into its own OUT folder, so the repository's results/ is
never touched and the tests can run in any order.
"""

import ast
import csv
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import PAPER_TOML, REPO, edit_toml, make

# Every file `make all` writes into OUT/results, and the module that writes it.
RESULTS = {
    "operating_points.csv": "pipeline.operating_points",
    "nseechara.csv": "pipeline.nseechara",
    "derivations.md": "derivations.report",
    "derivations.tex": "derivations.report",
    "derivations.json": "derivations.report",
    "fa_phs.csv": "pipeline.sweep",
    "fa_dfs.csv": "pipeline.sweep",
    "phsresult.csv": "pipeline.traces",
    "dfsresult.csv": "pipeline.traces",
    "table2.csv": "pipeline.table2",
    "table2_interpretations.csv": "pipeline.table2",
    "table2.md": "pipeline.table2",
    "traces.rrd": "pipeline.recording",
    "dfaccuracy.csv": "pipeline.dfaccuracy",
    "nfr_branches.csv": "pipeline.nfr_branches",
    "nfr_pieces.csv": "pipeline.nfr_branches",
    "stepped_sweeps.csv": "pipeline.stepped_sweep",
    "stepped_jumps.csv": "pipeline.stepped_sweep",
    "stepped_sweep_traces.npy": "pipeline.stepped_sweep",
    "stepped_drift.csv": "pipeline.stepped_sweep",
    "folds.csv": "pipeline.nfr",
    "nfr.md": "pipeline.nfr",
    "bandwidth.csv": "pipeline.nfr",
    "lpv.json": "pipeline.lpv",
    "lpv_bode.csv": "pipeline.lpv",
    "design_chart.csv": "pipeline.design_chart",
    "controller.csv": "pipeline.controller",
    "controller_response.csv": "pipeline.controller",
    "claims.json": "pipeline.claims",
}
STAGES = sorted(set(RESULTS.values()))
# pipeline/figures modules that are not stages
FIGURE_HELPERS = {"__init__.py", "style.py", "diagrams.py", "frequency_response.py", "time_traces.py"}


def tree(out):
    """{relative path: bytes} of every file under out (temporary files too).

    A rerun recording carries random chunk ids: it stands in by its name,
    and same_recordings() compares its content.
    """
    return {str(p.relative_to(out)): b"rrd" if p.suffix == ".rrd" else p.read_bytes() for p in sorted(Path(out).rglob("*")) if p.is_file()}


def same_recordings(a, b):
    """Whether every .rrd under a has the same content under b (rerun rrd compare)."""
    for p in sorted(Path(a).rglob("*.rrd")):
        other = Path(b) / p.relative_to(a)
        proc = subprocess.run([str(REPO / ".venv" / "bin" / "rerun"), "rrd", "compare", "--unordered", str(p), str(other)], capture_output=True, text=True)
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


def test_each_stage_prints_one_line(reference_run):
    lines = reference_run[1].splitlines()  # -j2: lines may come in any order
    figure_stages = len(list((REPO / "pipeline" / "figures").glob("*.py"))) - len(FIGURE_HELPERS)
    assert all(re.fullmatch(r"wrote \S+(, \S+)* in \d+\.\d\d s", line) for line in lines), lines
    assert len(lines) == len(STAGES) + figure_stages, lines
    for name in RESULTS:
        assert sum(bool(re.search(rf"/results/{re.escape(name)}(,| in )", line)) for line in lines) == 1, (name, lines)


def test_touching_params_rebuilds_exactly_its_dependents(reference, tmp_path):
    # A copy of a finished build, with its params file older than every output.
    out = tmp_path / "out"
    shutil.copytree(reference, out)  # keeps modification times
    params = tmp_path / "p.toml"
    shutil.copy(PAPER_TOML, params)
    past = min(p.stat().st_mtime for p in (out / "results").iterdir()) - 5
    os.utime(params, (past, past))
    assert make("-q", "all", f"PARAMS={params}", f"OUT={out}", check=False).returncode == 0
    future = time.time() + 5
    os.utime(params, (future, future))
    rebuilt = make("-n", "all", f"PARAMS={params}", f"OUT={out}").stdout
    ran = sorted(re.findall(r"-m ([\w.]+)", rebuilt))
    assert [m for m in ran if not m.startswith("pipeline.figures.")] == STAGES
    # every figure stage depends on the params file too
    assert len([m for m in ran if m.startswith("pipeline.figures.")]) == len(list((REPO / "pipeline" / "figures").glob("*.py"))) - len(FIGURE_HELPERS)


def test_other_params_go_to_other_out(small, reference):
    # A different experiment on the same actuator writes every result anew.
    _, out = small
    for name in RESULTS:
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
    """Start `make all`, send SIGINT to it once a stage is running; return make's status."""
    proc = subprocess.Popen(
        ["make", "--no-print-directory", "-C", str(REPO), "all", f"PARAMS={params}", f"OUT={out}"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 60
    while not _stage_processes(proc.pid):
        assert proc.poll() is None and time.monotonic() < deadline, "no stage started"
        time.sleep(0.005)
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
    return proc.wait(timeout=120)


def test_sigint_mid_stage_leaves_no_partial_output_and_a_parallel_resume_is_byte_identical(small, tmp_path):
    # a serial build interrupted at its first stage, then finished by `make -j2`:
    # nearly every output comes from the resumed run, and all must equal the
    # uninterrupted build's, byte for byte (the recording: in content)
    params, done = small
    reference = tree(done)
    interrupted = 0
    for attempt in range(3):  # a stage can, rarely, finish between detection and signal
        out = tmp_path / f"attempt{attempt}"
        if _interrupt_build(params, out) == 0:
            assert tree(out) == reference
            continue
        interrupted += 1
        partial = tree(out)
        assert len([p for p in partial if p.startswith("results/")]) < len(RESULTS)
        for path, content in partial.items():
            assert content == reference[path], f"{path} differs from an uninterrupted build"
        assert len(partial) <= len(reference) // 2, "the interrupted build had done most of the work"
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


# -- the build graph matches the code -------------------------------------


def _pipeline_imports(module_path, seen=None):
    """Repository modules imported by ``module_path``, transitively."""
    seen = set() if seen is None else seen
    for node in ast.walk(ast.parse(module_path.read_text())):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        for name in names:
            parts = name.split(".")
            # importing a.b.c runs a/__init__.py, a/b/__init__.py, then a/b/c.py
            candidates = [REPO.joinpath(*parts[:i], "__init__.py") for i in range(1, len(parts) + 1)]
            candidates.append(REPO.joinpath(*parts[:-1], parts[-1] + ".py"))
            for path in candidates:
                if path.is_file() and path not in seen:
                    seen.add(path)
                    _pipeline_imports(path, seen)
    return seen


def _make_rules(out):
    """{target: (normal prerequisites, order-only prerequisites)} from make's database."""
    db = make("-pqR", f"OUT={out}", "all", check=False).stdout
    rules = {}
    for line in db.splitlines():
        m = re.match(r"^(\S[^:=#]*):(?!=)(.*)$", line)
        if m and not line.startswith(("#", ".", "\t")):
            normal, _, order = m.group(2).partition("|")
            rules[m.group(1).strip()] = (normal.split(), order.split())
    return rules


def _stage_modules():
    """Modules whose ``__main__`` block runs ``stage.main(build)``."""
    modules = sorted((REPO / "pipeline").rglob("*.py")) + sorted((REPO / "derivations").glob("*.py"))
    stages = [p for p in modules if re.search(r"^    (stage|style)\.main(_text)?\((build|draw)\)$", p.read_text(), re.M)]
    return stages + [REPO / "pipeline" / "recording.py"]  # a stage with a binary output of its own


def test_every_stage_has_a_rule_listing_its_imports():
    out = "OUTDIR"
    rules = _make_rules(out)
    stage_rules = {}
    for target, (normal, _) in rules.items():
        if normal and normal[0].startswith(("pipeline/", "derivations/")):
            stage_rules[normal[0]] = (target, normal)
    for module in _stage_modules():
        rel = str(module.relative_to(REPO))
        assert rel in stage_rules, f"no Make rule runs {rel}"
        target, prereqs = stage_rules[rel]
        missing = {str(p.relative_to(REPO)) for p in _pipeline_imports(module)} - set(prereqs)
        assert not missing, f"{target} does not depend on {sorted(missing)}"
        assert "params/paper.toml" in prereqs, f"{target} does not depend on the params file"


def _entry_points():
    """Modules a user runs with python -m: every stage, and the tools."""
    stages = [".".join(p.relative_to(REPO).with_suffix("").parts) for p in _stage_modules()]
    return stages + ["pipeline.view", "pipeline.design", "pipeline.params", "pipeline.bench"]


@pytest.mark.parametrize("module", _entry_points())
@pytest.mark.filterwarnings("ignore:.*found in sys.modules after import of package:RuntimeWarning")  # runpy, on a module other tests imported
def test_every_entry_point_has_help(module, monkeypatch, capsys):
    # argparse everywhere: --help names the command and says what it does
    import runpy

    monkeypatch.setattr(sys, "argv", [module, "--help"])
    with pytest.raises(SystemExit) as done:
        runpy.run_module(module, run_name="__main__", alter_sys=True)
    out = capsys.readouterr().out
    assert done.value.code == 0 and out.startswith(f"usage: python -m {module} "), out[:200]
    assert len(out.split("\n\n")[1].strip()) > 10, out  # the summary


def test_no_stage_imports_another_stage():
    # stages import the core and the vocabulary, never each other (figures: their own helpers)
    stages = set(_stage_modules())
    for module in sorted(stages):
        others = {p for p in _pipeline_imports(module) if p in stages and p != module}
        assert not others, f"{module.relative_to(REPO)} imports the stage(s) {sorted(str(p.relative_to(REPO)) for p in others)}"


def test_no_report_is_cut_out_of_another_reports_markdown():
    # reports are rendered from structured results (CSV, JSON): a reworded heading breaks nothing
    cutting = re.compile(r"""\.(split|partition|index|find)\(\s*f?["']\\?n?#""")
    for module in sorted((REPO / "pipeline").rglob("*.py")) + sorted((REPO / "derivations").glob("*.py")):
        found = [line.strip() for line in module.read_text().splitlines() if cutting.search(line)]
        assert not found, (str(module.relative_to(REPO)), found)


def test_all_builds_every_stage_target():
    rules = _make_rules("OUTDIR")
    stage_targets = {t for t, (normal, _) in rules.items() if normal and normal[0].startswith(("pipeline/", "derivations/"))}
    assert {t for t in stage_targets if t.startswith("OUTDIR/results/")} == {f"OUTDIR/results/{name}" for name in RESULTS}
    assert stage_targets <= set(rules["all"][0])


def test_table2_physical_row_is_the_stated_rule_applied_to_the_sweep(reference):
    # the rule read off fa_phs.csv here, independently of pipeline.crossings: on the
    # 1 Hz grid, eq. (gain)'s window, the first frequency above the gain's maximum
    # whose gain is below 0 dB
    sweep = list(csv.DictReader((reference / "results" / "fa_phs.csv").open()))
    rows = [r for r in csv.DictReader((reference / "results" / "table2.csv").open()) if r["model"] == "physical"]
    for r in rows:
        points = sorted((float(s["freq_Hz"]), float(s["gain_eq_dB"])) for s in sweep if float(s["grid_step_Hz"]) == 1.0 and s["amplitude_Nm"] == r["amplitude_Nm"])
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
            assert (r["gain_definition"], r["crossing_rule"], float(r["grid_step_Hz"])) == ("eq_gain_window", "first_below_after_peak", 1.0)
            assert (r["stiffness"], r["inversion"]) == (("df_maclaurin", "maclaurin") if model == "describing_function" else ("exact_law", "none"))


def test_the_tree_is_clean_under_ruff():
    # the lint rules of pyproject.toml [tool.ruff.lint]
    proc = subprocess.run([str(REPO / ".venv" / "bin" / "ruff"), "check", "--no-cache", str(REPO)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout[-3000:]
