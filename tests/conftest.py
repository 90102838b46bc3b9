"""Shared fixtures: the repository, the paper's params, a params editor."""

import fcntl
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

# The in-process builds (test_actuator_space) fork worker processes after earlier tests in this
# process have run numba's parallel kernels: GNU OpenMP, numba's default layer here, does not
# survive a fork, so the tests take a fork-safe layer (the kernels' arithmetic is the same).
os.environ.setdefault("NUMBA_THREADING_LAYER", "forksafe")
# One BLAS thread, as the Makefile gives every stage: the in-process builds run
# two stages at once, and a second thread each would only contend for the cores.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
# The fork servers the tests' builds start (one per repository copy) leave soon after them.
os.environ.setdefault("NSEA_FORKSERVER_IDLE_S", "15")

from hypothesis import settings

from pipeline.model import params as params_mod

# Property tests draw the same examples on every run (make test is deterministic: a failure is
# reproducible, never a draw of the day); `pytest --hypothesis-profile=search` draws afresh.
settings.register_profile("deterministic", derandomize=True)
settings.register_profile("search", derandomize=False)
settings.load_profile("deterministic")

REPO = Path(__file__).resolve().parent.parent
PAPER_TOML = REPO / "params" / "paper.toml"


def survey_params(index, folder):
    """The params of tests/data/actuator_space.csv's actuator ``index`` (its full experiment), written into ``folder``."""
    import actuator_space

    path = Path(folder) / f"a{index:02d}.toml"
    path.write_text(actuator_space.toml_text(actuator_space.stored()[index]))
    return params_mod.load(path)


@pytest.fixture(scope="session")
def findings():
    """{label: Finding} of every paper equation: the derivation stage's own findings.json.

    pytest_sessionstart has made it up to date with derivations/ (it is the
    params-free stage every build reads), so the tests judge the findings
    the report prints, and SymPy's 12 s of proofs run once, not again per
    worker.
    """
    from derivations.finding import loads
    from pipeline.model.result_names import SHARED_FOLDER

    return {f.label: f for f in loads((REPO / SHARED_FOLDER / "findings.json").read_text(encoding="utf-8"))}


@pytest.fixture(scope="session")
def paper():
    """The paper's Table I actuator, validated and in SI."""
    return params_mod.load(PAPER_TOML)


def edit_toml(text, key, value):
    """Replace ``key = ...`` (first occurrence) with ``key = value``.

    ``value`` is TOML source; ``None`` deletes the line.
    """
    pattern = re.compile(rf"^{re.escape(key)}\s*=.*$", re.M)
    assert pattern.search(text), key
    return pattern.sub("" if value is None else f"{key} = {value}", text, count=1)


def small_toml():
    """The paper's actuator with a small experiment: fast end-to-end builds."""
    text = PAPER_TOML.read_text()
    for key, value in (
        ("torque_amplitudes_Nm", "[2, 6]"),
        ("sweep_freq_max_Hz", "30"),
        ("sweep_freq_steps_Hz", "[1]"),
        ("trace_cases_Nm_Hz", "[[6, 4]]"),
        ("stepped_sweep_settle_rtol", "1e-3"),
        ("stepped_sweep_refine_Hz", "0.05"),
    ):
        text = edit_toml(text, key, value)
    return text


def make_env():
    """The environment for a make of its own: not a child of `make test`'s jobserver, whose flags it would inherit."""
    return {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}


def make(*args, check=True):
    """Run make in the repository; fail with its output unless ``check`` is off."""
    proc = subprocess.run(
        ["make", "--no-print-directory", "-C", str(REPO), *args], capture_output=True, text=True, env=make_env()
    )
    if check and proc.returncode != 0:
        raise AssertionError(f"make {' '.join(args)} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return proc


def pytest_sessionstart(session):
    """Build the params-free outputs (SHARED_FOLDER) before any test runs make.

    Every build reads them; two builds that found them missing at once
    (the workers' first builds) would both write them, and the later
    write would leave the earlier build's outputs older than their
    prerequisite. Done once, by the controller (or the one process
    without pytest-xdist), before the workers start.
    """
    if hasattr(session.config, "workerinput"):
        return
    from pipeline.build import graph
    from pipeline.model.result_names import SHARED_FOLDER

    make(*(f"{SHARED_FOLDER}/{name}" for s in graph.stages() if s.folder == "shared" for name in s.outputs))


def once_per_run(tmp_path_factory, name, build):
    """The folder ``name``, filled by ``build(folder)`` once per test run, whichever pytest-xdist worker asks first.

    The others wait on a lock and reuse it. A build that fails leaves no
    mark, so the next to ask tries again (and fails with its own error).
    """
    root = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        root = root.parent  # shared by the workers of this run
    folder, mark = root / name, root / f"{name}.built"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not mark.exists():
            shutil.rmtree(folder, ignore_errors=True)
            folder.mkdir()
            build(folder)
            mark.write_text("")
    return folder


@pytest.fixture(scope="session")
def reference(tmp_path_factory):
    """An OUT holding a complete build of the paper, which the tests may copy but not change.

    The repository's own build when make finds it up to date (the README's
    `make all` before `make test`: the paper is not built twice), copied
    with its modification times; otherwise one `make -j2 all` into a fresh
    OUT.
    """

    def build(out):
        if make("-q", "all", check=False).returncode == 0:
            for folder in ("results", "paper_figs"):
                shutil.copytree(REPO / folder, out / folder)
        else:
            make("-j2", "all", f"OUT={out}")

    return once_per_run(tmp_path_factory, "reference", build)


@pytest.fixture(scope="session")
def small(small_run):
    return small_run[:2]


@pytest.fixture(scope="session")
def small_run(tmp_path_factory):
    """(params, OUT, make's stdout) of one uninterrupted build (make -j2) of a small experiment.

    The actuator is a hard one of issue 12 (its resonance reaches the NSEE's
    torque peak), so this make-built OUT is also one of the actuators
    tests/test_actuator_space.py checks.
    """
    import actuator_space

    def build(root):
        params = root / "small.toml"
        _, actuator, extra = actuator_space.REGRESSION[actuator_space.SMALL_BUILD]
        params.write_text(actuator_space.small_toml_text(actuator, **extra))
        (root / "make.stdout").write_text(make("-j2", "all", f"PARAMS={params}", f"OUT={root / 'out'}").stdout)

    root = once_per_run(tmp_path_factory, "small", build)
    return root / "small.toml", root / "out", (root / "make.stdout").read_text()


def pytest_collection_finish(session):
    """Hide what collection imported (SymPy, numba, matplotlib, the tests' modules) from the garbage collector.

    It lives until the session ends, so a full collection need not walk it,
    as pipeline/build/fork_server.py does for the stages it forks.
    """
    import gc

    gc.freeze()
