"""End to end: the Makefile as a build graph of real files (issue 2).

Each test builds into its own OUT folder, so the repository's results/ is
never touched and the tests can run in any order.
"""

import ast
import csv
import functools
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import PAPER_TOML, REPO, edit_toml, make, make_env

from pipeline import graph
from pipeline.vocabulary import SHARED_FOLDER

# Every file `make all` writes into OUT/results, and the module that writes it:
# the stages' own declarations (pipeline.graph), which the Makefile's rules come from.
RESULTS = {name: stage.module for name, stage in graph.writer().items()}
STAGES = sorted({s.module for s in graph.stages() if s.folder == "results"})
FIGURE_STAGES = sorted(s.module for s in graph.stages() if s.folder == "paper_figs")
SHARED_STAGES = sorted(s.module for s in graph.stages() if s.folder == "shared")
SHARED = {n for s in graph.stages() if s.folder == "shared" for n in s.outputs}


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


def test_each_stage_prints_one_line(small_run):
    lines = small_run[2].splitlines()  # a build from scratch, -j2: lines may come in any order
    assert all(re.fullmatch(r"wrote \S+(, \S+)* in \d+\.\d\d s", line) for line in lines), lines
    # the params-free stages ran only if their shared outputs were not yet built
    shared = [line for line in lines if line.startswith(f"wrote {SHARED_FOLDER}/")]
    assert len(shared) <= len(SHARED_STAGES), lines
    assert len(lines) - len(shared) == len(STAGES) + len(FIGURE_STAGES), lines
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
    assert [m for m in ran if m.startswith("pipeline.figures.")] == FIGURE_STAGES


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


# -- the build graph matches the code -------------------------------------


# What each stage imports when it runs, found by running it: the parent
# process loads the third-party libraries once, then forks one child per
# stage, which imports the stage and lists the repository files in
# sys.modules. Independent of pipeline.graph's reading of import statements.
_IMPORTED_AT_RUN_TIME = r"""
import importlib, json, os, sys
import matplotlib
matplotlib.use("agg")
import matplotlib.pyplot, numpy, scipy.integrate, scipy.optimize, sympy, mpmath, control, rerun
repo, found = sys.argv[1], sys.argv[2]
sys.path.insert(0, repo)
running = 0
for i, module in enumerate(sys.argv[3:]):
    if running == 2:  # two at a time, on the two cores
        os.wait()
        running -= 1
    if os.fork() == 0:
        importlib.import_module(module)
        files = sorted(os.path.relpath(m.__file__, repo) for m in list(sys.modules.values())
                       if getattr(m, "__file__", None) and os.path.abspath(m.__file__).startswith(repo + os.sep))
        files = [f for f in files if not f.startswith(".venv" + os.sep)]
        with open(os.path.join(found, f"{i}.json"), "w") as f:
            json.dump([module, files], f)
        os._exit(0)
    running += 1
while running:
    os.wait()
    running -= 1
"""


@pytest.fixture(scope="module")
def imported_at_run_time(tmp_path_factory):
    """{stage module: repository files it imports when it runs}."""
    modules = [s.module for s in graph.stages()]
    folder = tmp_path_factory.mktemp("imported")
    proc = subprocess.run([str(REPO / ".venv" / "bin" / "python"), "-c", _IMPORTED_AT_RUN_TIME, str(REPO), str(folder), *modules], capture_output=True, text=True, timeout=300, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-2000:]
    found = dict(json.loads(p.read_text()) for p in folder.iterdir())
    assert sorted(found) == sorted(modules), proc.stderr[-2000:]
    return found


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


def test_every_stage_depends_on_every_module_it_imports_at_run_time(imported_at_run_time):
    rules = _make_rules("OUTDIR")
    for stage in graph.stages():
        target = f"{SHARED_FOLDER}/{stage.outputs[0]}" if stage.folder == "shared" else f"OUTDIR/{stage.folder}/{stage.outputs[0]}"
        assert target in rules, f"no Make rule writes {target}"
        prereqs = set(rules[target][0])
        missing = set(imported_at_run_time[stage.module]) - prereqs
        assert not missing, f"{target} does not depend on {sorted(missing)}"
        assert stage.path in prereqs, target
        # a params-free stage does not depend on the params file; every other one does
        assert ("params/paper.toml" in prereqs) == (stage.folder != "shared"), target
        assert {f"{SHARED_FOLDER}/{n}" if n in SHARED else f"OUTDIR/results/{n}" for n in stage.reads} <= prereqs, target
        if "pipeline/paper.py" in imported_at_run_time[stage.module]:
            assert "data/paper.toml" in prereqs, target


def test_no_stage_imports_another_stage(imported_at_run_time):
    # stages import the core and the vocabulary, never each other (figures: their own helpers)
    paths = {s.path for s in graph.stages()}
    for stage in graph.stages():
        others = set(imported_at_run_time[stage.module]) & paths - {stage.path}
        assert not others, f"{stage.path} imports the stage(s) {sorted(others)}"


@functools.cache  # each module is read once, however many stages import it
def _file_literals(path):
    """Names of results files (``x.csv``, ``.json``, ``.md``, ``.npy``, ``.rrd``) written as whole string literals in a module."""
    tree = ast.parse((REPO / path).read_text())
    docstrings = {id(n.body[0].value) for n in ast.walk(tree) if isinstance(n, (ast.Module, ast.FunctionDef, ast.ClassDef)) and n.body and isinstance(n.body[0], ast.Expr)}
    return {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docstrings and re.fullmatch(r"[\w.]+\.(csv|json|md|npy|rrd)", n.value)}


def test_each_stage_declares_the_files_it_names():
    # a results file a stage's own code names is one it declares it reads or writes;
    # a file it declares it reads is named in it or in a helper it imports (no stale declarations)
    for stage in graph.stages():
        own = _file_literals(stage.path)
        assert own <= set(stage.reads) | set(stage.outputs), f"{stage.path} names {sorted(own - set(stage.reads) - set(stage.outputs))} but does not declare them"
        named = own.union(*(_file_literals(p) for p in stage.imports))
        assert set(stage.reads) <= named, f"{stage.path} declares it reads {sorted(set(stage.reads) - named)} but never names them"


@pytest.mark.parametrize("module", [s.module for s in graph.stages()] + ["pipeline.view", "pipeline.inverse_design", "pipeline.params", "pipeline.bench"])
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


def test_no_report_is_cut_out_of_another_reports_markdown():
    # reports are rendered from structured results (CSV, JSON): a reworded heading breaks nothing
    cutting = re.compile(r"""\.(split|partition|index|find)\(\s*f?["']\\?n?#""")
    for module in sorted((REPO / "pipeline").rglob("*.py")) + sorted((REPO / "derivations").glob("*.py")):
        found = [line.strip() for line in module.read_text().splitlines() if cutting.search(line)]
        assert not found, (str(module.relative_to(REPO)), found)


def test_all_builds_every_declared_file():
    # the Makefile's `all`, as make reads it, is every file the stages declare and nothing else
    rules = _make_rules("OUTDIR")
    declared = {f"OUTDIR/{s.folder}/{n}" for s in graph.stages() if s.folder != "shared" for n in s.outputs}
    assert set(rules["all"][0]) == declared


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


def test_read_columns_reads_what_csv_text_wrote_and_each_rewrite(tmp_path):
    # the parsed file is kept while unchanged: each reader gets its own copy, and a
    # rewrite of the same size (a new inode, as write_atomic makes) is read afresh
    from pipeline.stage import csv_text, read_columns, write_atomic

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


def test_the_tree_is_clean_under_ruff():
    # the lint rules of pyproject.toml [tool.ruff.lint], and its formatting
    ruff = str(REPO / ".venv" / "bin" / "ruff")
    for args in (["check", "--no-cache"], ["format", "--check", "--no-cache"]):
        proc = subprocess.run([ruff, *args, str(REPO)], capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, (args, proc.stdout[-3000:])


NEW_FIGURE = '''"""beyond:hello: a figure a contributor adds, to show that one module is all it takes."""

from pipeline.figures import style

LABEL = "beyond:hello"
READS = ("table2.csv",)
ABOUT = "Table II's reproduced crossings, once more"
CAPTION = "The reproduced 0 dB crossings against torque amplitude."


def draw(params, results):
    t = style.read_columns(results / "table2.csv")
    fig = style.figure(2.0)
    fig.subplots().plot(t["amplitude_Nm"], t["reproduced_Hz"], "o")
    return {"hello": fig}


if __name__ == "__main__":
    style.main(draw)
'''


def test_a_new_figure_is_one_new_module_and_nothing_else(reference, tmp_path):
    # a copy of the repository (same modification times) with one module added, and a copy of a finished build
    repo = tmp_path / "repo"
    for name in subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=REPO, capture_output=True, text=True, check=True).stdout.split():
        if not (REPO / name).is_file():
            continue  # deleted in the working tree
        (repo / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / name, repo / name)
    (repo / ".venv").symlink_to(REPO / ".venv")
    shutil.copytree(REPO / SHARED_FOLDER, repo / SHARED_FOLDER)  # the params-free outputs the reference build made
    (repo / "pipeline" / "figures" / "hello.py").write_text(NEW_FIGURE)
    out = tmp_path / "out"
    shutil.copytree(reference, out)

    def run(*args):
        proc = subprocess.run(["make", "--no-print-directory", "-C", str(repo), *args, f"OUT={out}"], capture_output=True, text=True, env=make_env())
        assert proc.returncode == 0, proc.stdout + proc.stderr
        return proc.stdout

    # it runs, and so do the stages that list every module (the indexes, the report); nothing else
    assert sorted(re.findall(r"-m ([\w.]+)", run("-n", "all"))) == ["pipeline.figures.hello", "pipeline.figures.index", "pipeline.figures.report", "pipeline.index"]
    run("-j2", "all")
    figs = out / "paper_figs"
    assert (figs / "hello.png").stat().st_size > 0 and (figs / "hello.pdf").stat().st_size > 0
    assert "## beyond:hello: The reproduced 0 dB crossings against torque amplitude." in (figs / "REPORT.md").read_text()
    assert json.loads((figs / "manifest.json").read_text())["beyond:hello"] == {"files": ["hello.pdf", "hello.png"], "results": ["table2.csv"]}
    assert "| `hello` (.pdf, .png) | `pipeline/figures/hello.py` | beyond the paper (`beyond:hello`): Table II's reproduced crossings, once more |" in (figs / "README.md").read_text()
    assert run("-q", "all") == ""


# The model and numerical core: the laws, the DF, roots, the integrator and
# its step, the balances, the crossing rules, and the oracle they are tested on.
NUMERICAL_CORE = ("nsee", "describing", "roots", "linear_sea", "rk4", "kernel", "balance_kernel", "linear_response", "simulate", "first_harmonic", "multiharmonic", "crossings", "reference")


def _sections(doc):
    """{numpydoc section title: its text} of a docstring."""
    found, title = {}, None
    lines = (doc or "").split("\n")
    for i, line in enumerate(lines):
        if i + 1 < len(lines) and re.fullmatch(r"-{3,}", lines[i + 1].strip()) and line.strip():
            title = line.strip()
            found[title] = ""
        elif title:
            found[title] += line + "\n"
    return found


@pytest.mark.parametrize("module", NUMERICAL_CORE)
def test_the_numerical_cores_public_functions_have_numpydoc_sections(module):
    # a Returns section, and every argument under Parameters (or the module's Shared parameters)
    tree = ast.parse((REPO / "pipeline" / f"{module}.py").read_text())
    shared = _sections(ast.get_docstring(tree)).get("Shared parameters", "")
    functions = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
    functions += [f for c in tree.body if isinstance(c, ast.ClassDef) and not c.name.startswith("_") for f in c.body if isinstance(f, ast.FunctionDef)]
    missing = []
    for f in functions:
        if f.name.startswith("_") or any(isinstance(d, ast.Name) and d.id in ("property", "cached_property") for d in f.decorator_list):
            continue
        sections = _sections(ast.get_docstring(f))
        documented = sections.get("Parameters", "") + shared
        names = [a.arg for a in f.args.args + f.args.kwonlyargs if a.arg != "self"]
        undocumented = [a for a in names if not re.search(rf"^\s*(\w+, )*{a}(, \w+)*( :|$)", documented, re.M)]
        if "Returns" not in sections or undocumented:
            missing.append((f.name, "Returns" in sections, undocumented))
    assert not missing, missing
