"""The fork server the Makefile runs every stage through (pipeline/forkserver.py).

A stage run through it is the stage run by ``python -m``: the same files,
the same output and exit status; and the server itself never imports the
repository's code, so a stage always runs what is on disk.
"""

import os
import re
import signal
import subprocess
import time

from conftest import PAPER_TOML, REPO, edit_toml

PY = REPO / ".venv" / "bin" / "python"


def _run(stage, args, forkserver):
    env = dict(os.environ, NSEA_FORKSERVER="1" if forkserver else "0")
    return subprocess.run([str(PY), "-I", "-S", "pipeline/forkserver.py", "-m", stage, *map(str, args)], cwd=REPO, capture_output=True, text=True, env=env)


def test_a_stage_through_the_server_writes_what_python_m_writes(tmp_path):
    runs = {}
    for forkserver in (True, False):
        out = tmp_path / f"forkserver_{forkserver}"
        out.mkdir()
        proc = _run("pipeline.laws", [PAPER_TOML, out], forkserver)
        assert proc.returncode == 0 and proc.stderr == "", proc.stderr
        assert re.fullmatch(r"wrote \S+, \S+ in \d+\.\d\d s\n", proc.stdout.replace(str(out), "OUT")), proc.stdout
        runs[forkserver] = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
    assert runs[True] == runs[False] and runs[True]


def test_a_failing_stage_keeps_its_status_and_its_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit_toml(PAPER_TOML.read_text(), "n_springs", "2.5"))
    procs = [_run("pipeline.laws", [bad, tmp_path], forkserver) for forkserver in (True, False)]
    assert [p.returncode for p in procs] == [2, 2]
    assert procs[0].stderr == procs[1].stderr and "nsee.n_springs = 2.5" in procs[0].stderr, procs[0].stderr
    assert [p for p in tmp_path.iterdir() if p != bad] == []


def test_a_bad_idle_time_is_one_line_and_status_2(tmp_path):
    env = dict(os.environ, NSEA_FORKSERVER="1", NSEA_FORKSERVER_IDLE_S="soon")
    proc = subprocess.run([str(PY), "-I", "-S", "pipeline/forkserver.py", "-m", "pipeline.laws", str(PAPER_TOML), str(tmp_path)], cwd=REPO, capture_output=True, text=True, env=env)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == "pipeline.laws: NSEA_FORKSERVER_IDLE_S = 'soon': not a number of seconds > 0\n", proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_server_imports_no_module_of_the_repository():
    # what it preloads is third-party only: a child imports the stage's code from disk
    code = (
        "import runpy, sys; ns = runpy.run_path('pipeline/forkserver.py'); ns['_preload'](); print(sorted(m for m in sys.modules if m.split('.')[0] in ('pipeline', 'derivations')), 'matplotlib.pyplot' in sys.modules, 'scipy.optimize' in sys.modules)"
    )
    proc = subprocess.run([str(PY), "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert proc.stdout.split() == ["[]", "True", "True"]


def test_the_warm_up_is_drawn_in_the_figures_style_and_leaves_rcparams_as_they_were():
    # a figure stage applies the style file and finds its fonts already looked
    # up at the style's sizes (the lookup is keyed by size); the server's own
    # rcParams are matplotlib's
    code = (
        "import runpy; ns = runpy.run_path('pipeline/forkserver.py'); ns['_preload']()\n"
        "import matplotlib, matplotlib.pyplot as plt; from matplotlib import font_manager as fm\n"
        "changed = sorted(k for k, v in matplotlib.rc_params().items() if matplotlib.rcParams[k] != v and k != 'backend_fallback')\n"
        "plt.style.use(ns['STYLE_FILE'])\n"
        "hits = []\n"
        "for size in (plt.rcParams['font.size'], plt.rcParams['axes.labelsize']):\n"
        "    before = fm.FontManager._findfont_cached.cache_info().hits; fm.findfont(fm.FontProperties(size=size))\n"
        "    hits.append(fm.FontManager._findfont_cached.cache_info().hits - before)\n"
        "print(changed, hits)"
    )
    proc = subprocess.run([str(PY), "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert proc.stdout.split() == ["[]", "[1,", "1]"], proc.stdout


def test_stages_requested_while_the_server_starts_write_what_python_m_writes(tmp_path):
    # a server of its own, asked for three stages at once while it imports:
    # those a spare core takes are forked from what it has loaded so far, the
    # others wait for the preload; each writes what python -m writes
    env = dict(os.environ, NSEA_FORKSERVER="1", PYTHONNSEATESTKEY=str(tmp_path))
    outs = [tmp_path / f"run{k}" for k in range(3)]
    for out in outs:
        out.mkdir()
    procs = [subprocess.Popen([str(PY), "-I", "-S", "pipeline/forkserver.py", "-m", "pipeline.laws", str(PAPER_TOML), str(out)], cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for out in outs]
    errors = [proc.communicate(timeout=120)[1] for proc in procs]
    assert [proc.returncode for proc in procs] == [0, 0, 0] and errors == ["", "", ""], errors
    direct = tmp_path / "direct"
    direct.mkdir()
    assert _run("pipeline.laws", [PAPER_TOML, direct], forkserver=False).returncode == 0
    expected = {p.name: p.read_bytes() for p in sorted(direct.iterdir())}
    assert expected and all({p.name: p.read_bytes() for p in sorted(out.iterdir())} == expected for out in outs)


def test_ctrl_c_while_the_server_starts_stops_the_stage(tmp_path):
    # a server of its own (a variable of the key set) on one core, so that
    # the request waits for the preload (no spare core to start it early),
    # interrupted while it imports: the signal is held, passed on once the
    # stage can take it, and the stage stops as python -m would, writing
    # nothing
    env = dict(os.environ, NSEA_FORKSERVER="1", PYTHONNSEATESTKEY=str(tmp_path))
    one_core = {min(os.sched_getaffinity(0))}
    proc = subprocess.Popen(
        [str(PY), "-I", "-S", "pipeline/forkserver.py", "-m", "pipeline.nfr_branches", str(PAPER_TOML), str(tmp_path)],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: os.sched_setaffinity(0, one_core),
    )
    time.sleep(1.0)  # the server is still importing
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == -signal.SIGINT and "KeyboardInterrupt" in err, err[-500:]
    assert list(tmp_path.iterdir()) == []


def test_a_stage_whose_client_is_killed_is_interrupted_and_reaped(tmp_path):
    # the server is the stage's parent: it sees the client's connection close,
    # interrupts the stage as Ctrl-C would, and waits for it (no zombie left)
    (tmp_path / "sleeper.py").write_text(
        "import os, pathlib, sys, time\nout = pathlib.Path(sys.argv[1])\n(out / 'started').write_text(str(os.getpid()))\ntry:\n    time.sleep(60)\nexcept KeyboardInterrupt:\n    (out / 'interrupted').write_text('')\n    raise\n"
    )
    env = dict(os.environ, NSEA_FORKSERVER="1")
    proc = subprocess.Popen([str(PY), "-I", "-S", str(REPO / "pipeline" / "forkserver.py"), "-m", "sleeper", str(tmp_path)], cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def wait_for(condition, seconds):
        deadline = time.monotonic() + seconds
        while not condition() and time.monotonic() < deadline:
            time.sleep(0.02)
        return condition()

    assert wait_for(lambda: (tmp_path / "started").exists() and (tmp_path / "started").read_text(), 60)
    pid = int((tmp_path / "started").read_text())
    proc.kill()
    proc.wait()
    assert wait_for(lambda: (tmp_path / "interrupted").exists(), 10)
    assert wait_for(lambda: not os.path.exists(f"/proc/{pid}"), 10)
