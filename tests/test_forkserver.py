"""The fork server the Makefile runs every stage through (pipeline/build/fork_server.py).

A stage run through it is the stage run by ``python -m``: the same files,
the same output and exit status; and the server itself never imports the
repository's code, so a stage always runs what is on disk.
"""

import os
import re
import signal
import subprocess
import time

import pytest
from conftest import PAPER_TOML, REPO, edit_toml

PY = REPO / ".venv" / "bin" / "python"


def _run(stage, args, forkserver):
    env = dict(os.environ, NSEA_FORKSERVER="1" if forkserver else "0")
    return subprocess.run(
        [str(PY), "-I", "-S", "pipeline/build/fork_server.py", "-m", stage, *map(str, args)],
        cwd=REPO,
        capture_output=True,
        text=True,
        env=env,
    )


def test_a_stage_through_the_server_writes_what_python_m_writes(tmp_path):
    runs = {}
    for forkserver in (True, False):
        out = tmp_path / f"forkserver_{forkserver}"
        out.mkdir()
        proc = _run("pipeline.stages.torque_laws", [PAPER_TOML, out], forkserver)
        assert proc.returncode == 0 and proc.stderr == "", proc.stderr
        assert re.fullmatch(r"wrote \S+, \S+ in \d+\.\d\d s\n", proc.stdout.replace(str(out), "OUT")), proc.stdout
        runs[forkserver] = {p.name: p.read_bytes() for p in sorted(out.iterdir())}
    assert runs[True] == runs[False] and runs[True]


def test_a_failing_stage_keeps_its_status_and_its_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(edit_toml(PAPER_TOML.read_text(), "n_springs", "2.5"))
    procs = [_run("pipeline.stages.torque_laws", [bad, tmp_path], forkserver) for forkserver in (True, False)]
    assert [p.returncode for p in procs] == [2, 2]
    assert procs[0].stderr == procs[1].stderr and "nsee.n_springs = 2.5" in procs[0].stderr, procs[0].stderr
    assert [p for p in tmp_path.iterdir() if p != bad] == []


def test_a_bad_idle_time_is_one_line_and_status_2(tmp_path):
    env = dict(os.environ, NSEA_FORKSERVER="1", NSEA_FORKSERVER_IDLE_S="soon")
    proc = subprocess.run(
        [
            str(PY),
            "-I",
            "-S",
            "pipeline/build/fork_server.py",
            "-m",
            "pipeline.stages.torque_laws",
            str(PAPER_TOML),
            str(tmp_path),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        env=env,
    )
    assert proc.returncode == 2 and proc.stdout == ""
    assert (
        proc.stderr == "pipeline.stages.torque_laws: NSEA_FORKSERVER_IDLE_S = 'soon': not a number of seconds > 0\n"
    ), proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_the_server_imports_no_module_of_the_repository():
    # what it preloads is third-party only: a child imports the stage's code from disk
    code = "import runpy, sys; ns = runpy.run_path('pipeline/build/fork_server.py'); ns['_preload'](); print(sorted(m for m in sys.modules if m.split('.')[0] in ('pipeline', 'derivations')), 'matplotlib.pyplot' in sys.modules, 'scipy.optimize' in sys.modules)"
    proc = subprocess.run([str(PY), "-c", code], cwd=REPO, capture_output=True, text=True, check=True)
    assert proc.stdout.split() == ["[]", "True", "True"]


def test_the_warm_up_is_drawn_in_the_figures_style_and_leaves_rcparams_as_they_were():
    # a figure stage applies the style file and finds its fonts already looked
    # up at the style's sizes (the lookup is keyed by size); the server's own
    # rcParams are matplotlib's
    code = (
        "import runpy; ns = runpy.run_path('pipeline/build/fork_server.py'); ns['_preload']()\n"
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
    procs = [
        subprocess.Popen(
            [
                str(PY),
                "-I",
                "-S",
                "pipeline/build/fork_server.py",
                "-m",
                "pipeline.stages.torque_laws",
                str(PAPER_TOML),
                str(out),
            ],
            cwd=REPO,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for out in outs
    ]
    errors = [proc.communicate(timeout=120)[1] for proc in procs]
    assert [proc.returncode for proc in procs] == [0, 0, 0] and errors == ["", "", ""], errors
    direct = tmp_path / "direct"
    direct.mkdir()
    assert _run("pipeline.stages.torque_laws", [PAPER_TOML, direct], forkserver=False).returncode == 0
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
        [
            str(PY),
            "-I",
            "-S",
            "pipeline/build/fork_server.py",
            "-m",
            "pipeline.stages.steady_state_branches",
            str(PAPER_TOML),
            str(tmp_path),
        ],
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
    proc = subprocess.Popen(
        [str(PY), "-I", "-S", str(REPO / "pipeline" / "build" / "fork_server.py"), "-m", "sleeper", str(tmp_path)],
        cwd=tmp_path,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )

    def wait_for(condition, seconds):
        deadline = time.monotonic() + seconds
        while not condition() and time.monotonic() < deadline:
            time.sleep(0.02)
        return condition()

    assert wait_for(lambda: (tmp_path / "started").exists() and (tmp_path / "started").read_text(), 60)
    pid = int((tmp_path / "started").read_text())
    proc.kill()
    proc.wait()
    # a server still preloading sees the client go between two of its steps: under load a step (numba's
    # warm-up while other processes compile) can take longer than the stage's own reaction
    assert wait_for(lambda: (tmp_path / "interrupted").exists(), 60)
    assert wait_for(lambda: not os.path.exists(f"/proc/{pid}"), 60)


# -- who may use it (issue 31): a private folder, and the peer's credentials on both sides ------------------


def _address(env):
    """The socket path the client looks at under ``env``, found as the client runs (.venv, -I -S, the repository)."""
    code = "import runpy; print(runpy.run_path('pipeline/build/fork_server.py')['address']())"
    return subprocess.run(
        [str(PY), "-I", "-S", "-c", code], cwd=REPO, capture_output=True, text=True, env=env, check=True
    ).stdout.strip()


def _as_nobody_listen(path, report):
    """The pid of a forked process that becomes nobody and listens at ``path``, reporting what it gets to ``report``."""
    import pwd
    import socket

    nobody = pwd.getpwnam("nobody")
    ready_r, ready_w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the other user: listens, and writes down every byte and file descriptor it is given
        try:
            os.close(ready_r)
            os.setgid(nobody.pw_gid)
            os.setuid(nobody.pw_uid)
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            s.bind(str(path))
            s.listen(8)
            os.write(ready_w, b"r")
            s.settimeout(30)
            while True:
                conn, _ = s.accept()
                conn.settimeout(5)
                data, fds, _, _ = conn.recvmsg(1 << 16, socket.CMSG_SPACE(64))
                with open(report, "a") as f:
                    f.write(f"connection: {len(data)} bytes, {len(fds)} ancillary\n")
                conn.close()
        finally:
            os._exit(0)
    os.close(ready_w)
    assert os.read(ready_r, 1) == b"r"
    os.close(ready_r)
    return pid


def _laws_through_the_client(env, out):
    """pipeline.stages.torque_laws into ``out``, run as make runs a stage (the client, from the repository's folder) under ``env``."""
    return subprocess.run(
        [
            str(PY),
            "-I",
            "-S",
            "pipeline/build/fork_server.py",
            "-m",
            "pipeline.stages.torque_laws",
            str(PAPER_TOML),
            str(out),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        env=env,
    )


def _report_file(path):
    """An empty file ``path`` that user nobody may append to."""
    path.touch()
    os.chmod(path, 0o666)
    return path


def _stage_env(runtime):
    """A client's environment: its socket folder under ``runtime``, and a server of its own (a key variable)."""
    return dict(os.environ, NSEA_FORKSERVER="1", XDG_RUNTIME_DIR=str(runtime), PYTHONNSEATESTKEY=str(runtime))


@pytest.fixture
def shared_tmp():
    """A folder under /tmp that user nobody may enter (pytest's own are root's alone), removed afterwards."""
    import shutil
    import tempfile
    from pathlib import Path

    folder = Path(tempfile.mkdtemp(prefix="nsea-test-"))
    os.chmod(folder, 0o755)
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


root_only = pytest.mark.skipif(os.geteuid() != 0, reason="needs root, to listen as another user (as CI runs)")


@root_only
def test_another_users_listener_at_the_socket_gets_nothing(tmp_path, shared_tmp):
    # nobody's listener, moved (by root) to the very path the client will connect to: the client reads its
    # credentials, refuses it before sending anything, and runs the stage itself, writing what python -m writes
    import pwd

    env = _stage_env(shared_tmp / "runtime")
    (shared_tmp / "runtime").mkdir(mode=0o700)
    path = _address(env)
    assert path.startswith(str(shared_tmp / "runtime" / "nsea-forkserver"))
    attic = shared_tmp / "attic"
    attic.mkdir()
    os.chown(attic, pwd.getpwnam("nobody").pw_uid, -1)
    report = _report_file(attic / "report")
    pid = _as_nobody_listen(attic / "s.sock", report)
    try:
        os.rename(attic / "s.sock", path)
        out = tmp_path / "out"
        out.mkdir()
        proc = _laws_through_the_client(env, out)
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    assert proc.returncode == 0 and "not using the fork server" in proc.stderr and "uid" in proc.stderr, proc.stderr
    # it saw a connection at most, and nothing on it
    assert report.read_text() in (
        "",
        "connection: 0 bytes, 0 ancillary\n",
    )
    direct = tmp_path / "direct"
    direct.mkdir()
    assert _run("pipeline.stages.torque_laws", [PAPER_TOML, direct], forkserver=False).returncode == 0
    assert {p.name: p.read_bytes() for p in out.iterdir()} == {p.name: p.read_bytes() for p in direct.iterdir()}


@root_only
def test_a_socket_folder_of_another_user_is_not_used(tmp_path, shared_tmp):
    # the folder the client would use, made first by nobody (and opened to all), nobody listening in it: the
    # client uses no folder it does not own alone, connects to nothing there, and runs the stage itself
    import pwd

    env = _stage_env(shared_tmp)
    folder = shared_tmp / "nsea-forkserver"
    folder.mkdir()
    os.chmod(folder, 0o777)
    os.chown(folder, pwd.getpwnam("nobody").pw_uid, -1)
    report = _report_file(shared_tmp / "report")
    pid = _as_nobody_listen(folder / "bait.sock", report)
    try:
        out = tmp_path / "out"
        out.mkdir()
        proc = _laws_through_the_client(env, out)
    finally:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert report.read_text() == ""
    assert sorted(p.name for p in folder.iterdir()) == ["bait.sock"]  # nothing of ours was put there
    assert sorted(p.name for p in out.iterdir()) == ["dfaccuracy.csv", "nseechara.csv"]


def test_a_socket_folder_others_may_enter_is_refused(tmp_path, shared_tmp):
    # the user's own folder, but opened to the group: refused, not repaired, and the stage runs in the client
    env = _stage_env(shared_tmp)
    folder = shared_tmp / "nsea-forkserver"
    folder.mkdir()
    os.chmod(folder, 0o700)
    assert _address(env).startswith(str(folder))  # as it should be, it is used
    os.chmod(folder, 0o750)
    assert _address(env) == "None"
    out = tmp_path / "out"
    out.mkdir()
    proc = _laws_through_the_client(env, out)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    assert list(folder.iterdir()) == []
    assert os.stat(folder).st_mode & 0o777 == 0o750


def test_the_server_lives_in_a_private_folder_and_leaves_no_socket(tmp_path, shared_tmp):
    # a server of its own: its socket is a file in a mode-0700 folder of this user's, removed when it idles out
    env = dict(_stage_env(shared_tmp), NSEA_FORKSERVER_IDLE_S="5")
    path = _address(env)
    out = tmp_path / "out"
    out.mkdir()
    proc = _laws_through_the_client(env, out)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    folder = shared_tmp / "nsea-forkserver"
    st = os.lstat(folder)
    assert st.st_uid == os.getuid() and st.st_mode & 0o777 == 0o700
    assert os.path.dirname(path) == str(folder) and os.path.exists(path)
    deadline = time.monotonic() + 30
    while os.path.exists(path) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not os.path.exists(path)


def test_no_name_of_cpythons_private_api_is_used():
    # no module of the tree imports a private stdlib module (_socket, _sha256 ...) or reaches a private name of
    # a stdlib module (threading._shutdown, atexit._run_exitfuncs ...); os._exit is os's documented API
    import ast
    import sys

    found = []
    for path in sorted([*REPO.glob("pipeline/**/*.py"), *REPO.glob("derivations/*.py"), *REPO.glob("tests/*.py")]):
        tree = ast.parse(path.read_text())
        stdlib = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for a in node.names:
                    top = a.name.split(".")[0]
                    if top.startswith("_") and top.lstrip("_") and top in sys.stdlib_module_names:
                        found.append(f"{path.name}: import {a.name}")
                    if top in sys.stdlib_module_names:
                        stdlib.add(a.asname or top)
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                top = node.module.split(".")[0]
                if top in sys.stdlib_module_names and (
                    top.startswith("_") or any(a.name.startswith("_") for a in node.names)
                ):
                    found.append(f"{path.name}: from {node.module} import ...")
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in stdlib:
                if (
                    node.attr.startswith("_")
                    and not (node.attr.startswith("__") and node.attr.endswith("__"))
                    and (node.value.id, node.attr) != ("os", "_exit")
                ):
                    found.append(f"{path.name}:{node.lineno}: {node.value.id}.{node.attr}")
    assert found == []
