"""The build graph matches the code: what each stage imports and names, its help, the tree's lint, and a new figure being one new module.

Static checks of pipeline/build/graph.py's reading of the stages against the
stages themselves (run, imported, parsed), beside tests/test_build.py's
builds; a module of its own so that pytest-xdist runs it beside those.
"""

import ast
import functools
import json
import re
import shutil
import subprocess
import sys

import pytest
from conftest import REPO, make, make_env

from pipeline.build import graph
from pipeline.model.result_names import SHARED_FOLDER

SHARED = {n for s in graph.stages() if s.folder == "shared" for n in s.outputs}


# What each stage imports when it runs, found by running it: the parent
# process loads the third-party libraries once, then forks one child per
# stage, which imports the stage and lists the repository files in
# sys.modules. Independent of pipeline.build.graph's reading of import statements.
_IMPORTED_AT_RUN_TIME = r"""
import importlib, json, os, sys
import matplotlib
matplotlib.use("agg")
import matplotlib.pyplot, numpy, scipy.integrate, scipy.optimize, sympy, mpmath, control, rerun, numba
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
    proc = subprocess.run(
        [str(REPO / ".venv" / "bin" / "python"), "-c", _IMPORTED_AT_RUN_TIME, str(REPO), str(folder), *modules],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    found = dict(json.loads(p.read_text()) for p in folder.iterdir())
    assert sorted(found) == sorted(modules), proc.stderr[-2000:]
    return found


@pytest.mark.parametrize(
    "module", ["pipeline/solvers/crossings.py", "pipeline/model/describing_function.py", "pipeline/figures/style.py"]
)
def test_editing_a_module_rebuilds_exactly_the_stages_that_import_it(reference, imported_at_run_time, module):
    # make -n -W (as if the module were just edited, nothing touched) on a finished build: the stages it runs are
    # those whose run-time imports hold the module, found by running them, and the indexes (they list every module)
    proc = subprocess.run(
        # -o: make would remake its included graph even under -n, and the graph is not what is asked
        [
            "make",
            "--no-print-directory",
            "-C",
            str(REPO),
            "-n",
            "-W",
            module,
            "-o",
            "build/graph.mk",
            "-o",
            "build/graph_cache.json",
            "all",
            f"OUT={reference}",
        ],
        capture_output=True,
        text=True,
        env=make_env(),
    )
    assert proc.returncode == 0, proc.stderr
    ran = set(re.findall(r"fork_server\.py -m ([\w.]+)", proc.stdout))
    importers = {m for m, files in imported_at_run_time.items() if module in files}
    indexes = {s.module for s in graph.stages() if s.index}
    assert importers and ran == importers | indexes, sorted(ran ^ (importers | indexes))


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
        target = (
            f"{SHARED_FOLDER}/{stage.outputs[0]}"
            if stage.folder == "shared"
            else f"OUTDIR/{stage.folder}/{stage.outputs[0]}"
        )
        assert target in rules, f"no Make rule writes {target}"
        prereqs = set(rules[target][0])
        missing = set(imported_at_run_time[stage.module]) - prereqs
        assert not missing, f"{target} does not depend on {sorted(missing)}"
        assert stage.path in prereqs, target
        # a params-free stage does not depend on the params file; every other one does
        assert ("params/paper.toml" in prereqs) == (stage.folder != "shared"), target
        assert {f"{SHARED_FOLDER}/{n}" if n in SHARED else f"OUTDIR/results/{n}" for n in stage.reads} <= prereqs, (
            target
        )
        if "pipeline/model/published.py" in imported_at_run_time[stage.module]:
            assert "data/paper.toml" in prereqs, target


# What each layer of pipeline/ may import (pipeline/__init__.py says why): its
# own folder and the layers above it; build/ the model only; tools/ anything.
# derivations/ writes results as a stage does.
MAY_IMPORT = {
    "model": {"model"},
    "solvers": {"model", "solvers"},
    "stages": {"model", "solvers", "build", "stages"},  # a stage's helper module; test_no_stage_imports_another_stage
    "derivations": {"model", "solvers", "build"},
    "figures": {"model", "build", "figures"},
    "build": {"model", "build"},
    "tools": {"model", "solvers", "stages", "figures", "build", "tools"},
}


def layer_violations(root):
    """(module, imported name) of every import statement under ``root`` (pipeline/ and derivations/) against MAY_IMPORT."""
    found = []
    for path in sorted(root.glob("pipeline/*/*.py")) + sorted(root.glob("derivations/*.py")):
        rel = path.relative_to(root).parts
        layer = "derivations" if rel[0] == "derivations" else rel[1]
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module] if node.module != "pipeline" else [f"pipeline.{a.name}" for a in node.names]
            else:
                continue
            for name in names:
                parts = name.split(".")
                if parts[0] != "pipeline" or len(parts) < 2 or parts[1] == "STARTED":
                    continue
                if parts[1] not in MAY_IMPORT[layer]:
                    found.append(("/".join(rel), name))
    return found


def test_every_import_goes_the_layers_direction():
    assert layer_violations(REPO) == []


def test_an_import_against_the_direction_is_found(tmp_path):
    # a model module that reaches into a solver, and a solver into a stage
    for rel, text in {
        "pipeline/model/law.py": "from pipeline.solvers import roots\n",
        "pipeline/solvers/step.py": "def f():\n    import pipeline.stages.sweep\n",
        "pipeline/stages/ok.py": "from pipeline.solvers.roots import bracketed_root\nfrom pipeline import STARTED\n",
    }.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    assert layer_violations(tmp_path) == [
        ("pipeline/model/law.py", "pipeline.solvers"),
        ("pipeline/solvers/step.py", "pipeline.stages.sweep"),
    ]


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
    docstrings = {
        id(n.body[0].value)
        for n in ast.walk(tree)
        if isinstance(n, (ast.Module, ast.FunctionDef, ast.ClassDef)) and n.body and isinstance(n.body[0], ast.Expr)
    }
    return {
        n.value
        for n in ast.walk(tree)
        if isinstance(n, ast.Constant)
        and isinstance(n.value, str)
        and id(n) not in docstrings
        and re.fullmatch(r"[\w.]+\.(csv|json|md|npy|rrd)", n.value)
    }


def test_each_stage_declares_the_files_it_names():
    # a results file a stage's own code names is one it declares it reads or writes;
    # a file it declares it reads is named in it or in a helper it imports (no stale declarations)
    for stage in graph.stages():
        own = _file_literals(stage.path)
        assert own <= set(stage.reads) | set(stage.outputs), (
            f"{stage.path} names {sorted(own - set(stage.reads) - set(stage.outputs))} but does not declare them"
        )
        named = own.union(*(_file_literals(p) for p in stage.imports))
        assert set(stage.reads) <= named, (
            f"{stage.path} declares it reads {sorted(set(stage.reads) - named)} but never names them"
        )


def test_the_graph_cache_holds_what_parsing_reads(tmp_path):
    # build/graph_cache.json as python -m pipeline.build.graph writes it: each
    # module's entry is what parsing it reads, under its bytes' hash
    target = tmp_path / "graph_cache.json"
    graph.write_cache(target)
    entries = json.loads(target.read_text())
    assert sorted(entries) == graph.sources()
    for path, (digest, docstring, declarations, imports) in entries.items():
        assert digest == graph._digest(path) and graph._Module(docstring, declarations, tuple(imports)) == graph._read(
            path
        ), path


def test_a_module_whose_bytes_changed_is_parsed_not_read_from_the_cache(tmp_path, monkeypatch):
    fresh, changed = "pipeline/stages/torque_laws.py", "pipeline/stages/from_rest_sweeps.py"
    cache = tmp_path / "graph_cache.json"
    cache.write_text(
        json.dumps({fresh: [graph._digest(fresh), "from the cache", "{}", []], changed: ["0" * 64, "stale", "{}", []]})
    )
    monkeypatch.setattr(graph, "CACHE", cache)
    cached = (graph._cached, graph._module, graph._declarations)
    for f in cached:
        f.cache_clear()
    try:
        assert graph._module(fresh).docstring == "from the cache"
        assert graph._module(changed) == graph._read(changed) and graph._module(changed).docstring != "stale"
    finally:
        for f in cached:
            f.cache_clear()


@pytest.mark.parametrize(
    "module",
    [s.module for s in graph.stages()]
    + ["pipeline.tools.view", "pipeline.tools.inverse_design", "pipeline.tools.check_params", "pipeline.tools.bench"],
)
# runpy, on a module other tests imported
@pytest.mark.filterwarnings("ignore:.*found in sys.modules after import of package:RuntimeWarning")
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
    for name in subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard"],
        cwd=REPO,
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split():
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
        proc = subprocess.run(
            ["make", "--no-print-directory", "-C", str(repo), *args, f"OUT={out}"],
            capture_output=True,
            text=True,
            env=make_env(),
        )
        assert proc.returncode == 0, proc.stdout + proc.stderr
        return proc.stdout

    # it runs, and so do the stages that list every module (the indexes, the report); no other stage
    assert sorted(re.findall(r"fork_server\.py -m ([\w.]+)", run("-n", "all"))) == [
        "pipeline.figures.figures_readme",
        "pipeline.figures.hello",
        "pipeline.figures.paper_report",
        "pipeline.stages.results_readme",
    ]
    run("-j2", "all")
    figs = out / "paper_figs"
    assert (figs / "hello.png").stat().st_size > 0 and (figs / "hello.pdf").stat().st_size > 0
    assert (
        "## beyond:hello: The reproduced 0 dB crossings against torque amplitude." in (figs / "REPORT.md").read_text()
    )
    assert json.loads((figs / "manifest.json").read_text())["beyond:hello"] == {
        "files": ["hello.pdf", "hello.png"],
        "results": ["table2.csv"],
    }
    assert (
        "| `hello` (.pdf, .png) | `pipeline/figures/hello.py` | beyond the paper (`beyond:hello`): Table II's reproduced crossings, once more |"
        in (figs / "README.md").read_text()
    )
    assert run("-q", "all") == ""


# The model and numerical core: the laws, the DF, roots, the integrator and
# its step, the balances, the crossing rules, and the oracle they are tested on.
NUMERICAL_CORE = (
    "model/elastic_element",
    "model/describing_function",
    "model/linear_sea_relations",
    "model/increasing_root",
    "solvers/roots",
    "solvers/rk4",
    "solvers/simulation_kernel",
    "solvers/balance_kernel",
    "solvers/linear_response",
    "solvers/simulate",
    "solvers/first_harmonic",
    "solvers/df_fold_curves",
    "solvers/harmonic_balance",
    "solvers/orbit_measures",
    "solvers/floquet",
    "solvers/crossings",
    "solvers/torque_control",
    "solvers/oracles",
)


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
    doc = ast.get_docstring(tree)
    shared = _sections(doc).get("Shared parameters", "")
    # "Its parameters (...) are pipeline.<module>'s": that module's Shared parameters
    for other in re.findall(r"are (pipeline\.[\w.]+)'s", " ".join(doc.split())):
        other_doc = ast.get_docstring(ast.parse((REPO / (other.replace(".", "/") + ".py")).read_text()))
        shared += _sections(other_doc).get("Shared parameters", "")
    functions = [n for n in tree.body if isinstance(n, ast.FunctionDef)]
    functions += [
        f
        for c in tree.body
        if isinstance(c, ast.ClassDef) and not c.name.startswith("_")
        for f in c.body
        if isinstance(f, ast.FunctionDef)
    ]
    missing = []
    for f in functions:
        if f.name.startswith("_") or any(
            isinstance(d, ast.Name) and d.id in ("property", "cached_property") for d in f.decorator_list
        ):
            continue
        sections = _sections(ast.get_docstring(f))
        documented = sections.get("Parameters", "") + shared
        names = [a.arg for a in f.args.args + f.args.kwonlyargs if a.arg != "self"]
        undocumented = [a for a in names if not re.search(rf"^\s*(\w+, )*{a}(, \w+)*( :|$)", documented, re.M)]
        if "Returns" not in sections or undocumented:
            missing.append((f.name, "Returns" in sections, undocumented))
    assert not missing, missing
