"""Run a stage as ``python -m`` would, from a process that has its libraries imported already.

Every Make recipe runs ``$(RUN) -m pipeline.<stage> ARGS``: this file, on
.venv's Python with ``-I -S`` (the standard library only, which starts in
milliseconds). It hands its argv, working folder, environment and its
stdin, stdout and stderr to a fork server over a Unix socket; the server
forks a child that runs the stage in them and, as its parent, tells the
client its exit status. The server imported numpy, SciPy, matplotlib and
numba once (PRELOAD: most of what a fresh stage process spends its time
on), and hides them from the garbage collector (gc.freeze);
it never imports a module of this repository, so every child imports the
stage's current code afresh. A child is the stage, as ``python -m`` runs
it: its output is written where make expects it, it exits with the
stage's status (or dies of the same signal), and a Ctrl-C to make reaches
it (the client passes SIGINT, SIGTERM, SIGHUP and SIGQUIT on, and a child
whose client is gone is interrupted).

The first client starts the server (in its own session, its own output to
/dev/null); it leaves once IDLE_S (5 minutes) pass with no stage running
and no request. A server serves one Python, one copy of this file, one
working folder and one setting of the variables that change what a
library does at import (``_KEY_VARIABLES``): another of any of them starts
another server.

The protocol, and who may use it:

1. The socket is a file in a folder only its user can enter
   (``socket_folder``: $XDG_RUNTIME_DIR/nsea-forkserver, else
   /tmp/nsea-forkserver-UID); either side uses the folder only if it is a
   real folder of its own user with no access for anyone else.
2. The client connects and reads the server's credentials (SO_PEERCRED):
   another user's listener gets nothing, and the stage runs in the client.
3. The client sends its argv, folder and environment (marshal) and its
   stdin, stdout and stderr (SCM_RIGHTS); the server reads the client's
   credentials first and serves its own user only.
4. The server forks the stage and answers "P" and its pid, then "S" and
   its wait status; the client exits with that status.

Where a server cannot be used (not Linux; ``NSEA_FORKSERVER=0``; no private
folder; another user's listener; or one that would not start), the client
becomes ``python -m`` itself (exec), with the same result.

Client and server are one file, longer than the others: the client runs as
a script on ``-I -S``, with no import path to a sibling module, and the
server is that script started again; both halves of the protocol stay
side by side.
"""

import fcntl
import gc
import hashlib
import marshal
import math
import os
import select
import signal
import socket
import stat
import struct
import sys

# A server with no stage running and no request for this long leaves: it
# outlives a build by long enough for the next one, a designer's edit of the
# params later, to find it ready (NSEA_FORKSERVER_IDLE_S: another number of
# seconds).
IDLE_S = 300.0
START_TIMEOUT_S = 10.0  # a client waits this long for a server it started
# The figures' matplotlib style, relative to the repository (the server's
# folder): the warm-up figure is drawn in it (_warm_matplotlib).
STYLE_FILE = os.path.join("pipeline", "figures", "paper.mplstyle")
# Imported once by the server: what more than one stage imports from outside
# the repository, except rerun (its import starts threads, which a fork does
# not carry). A library only one stage imports (SymPy and mpmath: the
# derivations) is left to that stage: loaded here, it would be loaded once all
# the same, and every stage would wait for it. The numerical libraries come
# first: a cold build's first stages compute, and one started during the
# preload (serve) finds them loaded, and numba warm, sooner. The standard
# library comes with them, but for tomllib: every stage reads its params file.
PRELOAD = (
    "tomllib",
    "numpy",
    "scipy.optimize",
    "scipy.integrate",
    "numba",
    "matplotlib",
    "matplotlib.pyplot",
    "matplotlib.backends.backend_agg",
    "matplotlib.backends.backend_pdf",
    "fontTools.subset",
    "pypdfium2",
)
_KEY_VARIABLES = ("PYTHON", "NUMBA_", "OPENBLAS_", "OMP_", "MKL_", "MPL", "MATPLOTLIB", "LC_", "LANG")
_FDS = 3  # stdin, stdout, stderr
_FD_SIZE = struct.calcsize("i")  # a file descriptor in SCM_RIGHTS
_FORWARDED = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP, signal.SIGQUIT)
_SUN_PATH = 108  # bytes of a Unix socket's path, its terminating NUL included (Linux)
THREAD_JOIN_S = 600.0  # longest wait for each of a stage's threads at its end (_leave_as_the_interpreter_does)


class Impostor(Exception):
    """The socket's listener is another user's process."""


def idle_seconds(environ=os.environ):
    """NSEA_FORKSERVER_IDLE_S as seconds, IDLE_S where it is unset; ValueError naming it where it is not a number of seconds > 0."""
    text = environ.get("NSEA_FORKSERVER_IDLE_S")
    if text is None:
        return IDLE_S
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (0 < value < math.inf):
        raise ValueError(f"NSEA_FORKSERVER_IDLE_S = {text!r}: not a number of seconds > 0")
    return value


def _environment_files():
    """The venv's site-packages folder and pyvenv.cfg: what a reinstall changes (sys.prefix is the base Python's under -S)."""
    venv = os.path.dirname(os.path.dirname(os.path.abspath(sys.executable)))
    return os.path.join(
        venv, "lib", f"python{sys.version_info[0]}.{sys.version_info[1]}", "site-packages"
    ), os.path.join(venv, "pyvenv.cfg")


def socket_folder(environ=os.environ):
    """This user's private socket folder, made if need be, or None.

    None unless it is a real folder of this user's that no one else may
    enter.

    $XDG_RUNTIME_DIR/nsea-forkserver where that variable holds an absolute
    path, else /tmp/nsea-forkserver-UID. A folder someone else made there,
    or opened to others, or a symbolic link, is refused, not repaired.
    """
    base = environ.get("XDG_RUNTIME_DIR", "")
    folder = os.path.join(base, "nsea-forkserver") if os.path.isabs(base) else f"/tmp/nsea-forkserver-{os.getuid()}"
    try:
        os.mkdir(folder, 0o700)
    except FileExistsError:
        pass
    except OSError:
        return None
    try:
        st = os.lstat(folder)
    except OSError:
        return None
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o077:
        return None
    return folder


def address(environ=os.environ, cwd=None):
    """The server's socket path, or None (no private folder).

    One server per Python, copy of this file, ``cwd`` and setting of
    ``environ``'s import-time variables.

    A file in ``socket_folder``, named by a digest of what a server serves.
    """
    folder = socket_folder(environ)
    if folder is None:
        return None
    here = os.path.realpath(__file__)
    stamp = [
        os.path.realpath(sys.executable),
        here,
        os.stat(here).st_mtime_ns,
        os.path.realpath(cwd or os.getcwd()),
        os.getuid(),
    ]
    for path in _environment_files():
        stamp.append(os.stat(path).st_mtime_ns if os.path.exists(path) else None)
    stamp.append(sorted((k, v) for k, v in environ.items() if k.startswith(_KEY_VARIABLES)))
    path = os.path.join(folder, hashlib.sha256(repr(stamp).encode()).hexdigest()[:24] + ".sock")
    return path if len(os.fsencode(path)) < _SUN_PATH else None


def peer_uid(sock):
    """The user id of the process at the other end of the Unix socket ``sock`` (SO_PEERCRED)."""
    return struct.unpack("3i", sock.getsockopt(socket.SOL_SOCKET, socket.SO_PEERCRED, struct.calcsize("3i")))[1]


# -- the client ----------------------------------------------------------


def _exec_directly(module, args):
    os.execv(sys.executable, [sys.executable, "-m", module, *args])


def _connect(path):
    """A connection to the server at ``path``, or None; Impostor if another user listens there."""
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        sock.connect(path)
        uid = peer_uid(sock)
    except OSError:
        sock.close()
        return None
    if uid != os.getuid():
        sock.close()
        raise Impostor(f"{path} is served by uid {uid}, not this user's {os.getuid()}")
    return sock


def _start_server(path):
    """Start a server at ``path`` and connect to it, or None."""
    import subprocess
    import time

    server = subprocess.Popen(
        [sys.executable, os.path.realpath(__file__), "--serve", path],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        close_fds=True,
    )
    deadline = time.monotonic() + START_TIMEOUT_S
    while time.monotonic() < deadline:  # it listens before it imports: the wait is short
        sock = _connect(path)
        if sock is not None:
            return sock
        if server.poll() is not None:  # it could not listen: another server has the path, or none can be had here
            return _connect(path)
        time.sleep(0.005)
    return None


def _recv_exact(sock, n):
    data = b""
    while len(data) < n:
        chunk = sock.recv(n - len(data))
        if not chunk:
            return None
        data += chunk
    return data


def _die_of(signum):
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)
    os._exit(128 + signum)


def client(module, args):
    """Run ``python -m module args`` through the fork server; never returns."""
    if sys.platform != "linux" or os.environ.get("NSEA_FORKSERVER", "1") == "0":
        _exec_directly(module, args)
    try:
        idle_seconds()
    except ValueError as bad:
        sys.stderr.write(f"{module}: {bad}\n")
        sys.exit(2)
    child, pending = None, []

    def forward(signum, frame):  # to the stage once it runs; until then, held
        if child is None:
            pending.append(signum)
            return
        try:
            os.kill(child, signum)
        except ProcessLookupError:
            pass

    for s in _FORWARDED:
        signal.signal(s, forward)
    path = address()
    try:
        sock = None if path is None else _connect(path) or _start_server(path)
    except Impostor as who:  # nothing is sent to it: the stage runs here
        sys.stderr.write(f"{module}: not using the fork server: {who}\n")
        sock = None
    if pending:  # interrupted before the stage began
        _die_of(pending[0])
    if sock is None:
        _exec_directly(module, args)
    request = marshal.dumps({"argv": [module, *args], "cwd": os.getcwd(), "env": dict(os.environ)})
    try:
        sock.sendmsg(
            [struct.pack("!Q", len(request)), request],
            [(socket.SOL_SOCKET, socket.SCM_RIGHTS, struct.pack(f"{_FDS}i", *range(_FDS)))],
        )
        reply = _recv_exact(sock, 9)
    except OSError:
        reply = None
    if reply is None or reply[:1] != b"P":  # the server went before the stage began: run it here
        if pending:
            _die_of(pending[0])
        _exec_directly(module, args)
    child = struct.unpack("!q", reply[1:])[0]
    for signum in pending:
        forward(signum, None)
    reply = _recv_exact(sock, 5)
    if reply is None or reply[:1] != b"S":
        sys.stderr.write(f"{module}: the fork server lost the stage (pid {child})\n")
        os._exit(1)
    status = struct.unpack("!i", reply[1:])[0]
    if os.WIFSIGNALED(status):
        _die_of(os.WTERMSIG(status))
    os._exit(os.waitstatus_to_exitcode(status))


# -- the server ----------------------------------------------------------


def _preload(between=lambda: None):
    """Import PRELOAD, warming numba up after its import and matplotlib at the end, calling ``between()`` before each step and after the last."""
    import importlib

    def load(name):
        module = importlib.import_module(name)
        if name == "matplotlib":
            module.use("agg")  # as pipeline.figures.style does; pyplot then needs no display

    steps = []
    for name in PRELOAD:
        steps.append(lambda name=name: load(name))
        if name == "numba":
            steps.append(_warm_numba)
    steps.append(_warm_matplotlib)
    for step in steps:
        between()
        try:
            step()
        except ImportError:
            pass  # a stage that needs it says so itself
    # What is loaded now lives as long as every child: out of the collector's
    # sight, or a child's full collection would walk every object of it and
    # write to each one's page (copied on write).
    gc.freeze()
    between()


def _warm_matplotlib():
    """Draw and save one small figure in the figures' style, text and mathtext in it, so that the children find matplotlib's lazy parts built.

    The mathtext grammar, the fonts and fontTools' table readers are built
    on a first use and cached; each figure stage would otherwise build them
    again. Drawn in STYLE_FILE (the repository's data, not its code), the
    fonts are looked up at the sizes the figures use: the font caches are
    keyed by size. Its PDF is rendered to a PNG, as the figures' are.
    Nothing of this figure is kept, and rcParams are left as they were.
    """
    import io

    import matplotlib.pyplot as plt

    style = STYLE_FILE if os.path.exists(STYLE_FILE) else {"pdf.fonttype": 42}
    with plt.style.context(style):
        fig, (ax, log) = plt.subplots(1, 2, figsize=(2.8, 1.5), layout="constrained")
        ax.plot([0, 1], [0, -1], label=r"$\tau_{hb}$, $\theta_s$")
        ax.set_xlabel(r"frequency $f$ [Hz]")
        ax.set_ylabel("torque [N m]")
        ax.text(0, 0, "(a)", fontweight="bold")
        ax.legend(title=r"$\pm A_\tau$ [N m]")
        log.loglog([1, 100], [1e-2, 1])
        pdf = io.BytesIO()
        fig.savefig(pdf, format="pdf")
        plt.close(fig)
    try:  # and rendered, as a figure's PNG is (pipeline.figures.style.png_of_pdf)
        import pypdfium2
    except ImportError:
        return
    document = pypdfium2.PdfDocument(pdf.getvalue())
    document[0].render(scale=300 / 72).to_pil().save(io.BytesIO(), format="png")
    document.close()


def _warm_numba():
    """Compile and run one small array loop, so that the children find numba's CPU target built.

    Loading a stage's cached kernels first builds the target context, its
    typing and lowering registries and the runtime, once per process:
    otherwise paid by each compiled stage. This kernel itself is not cached.
    """
    try:
        import math

        import numba
        import numpy as np
    except ImportError:
        return

    @numba.njit(cache=False)
    def roots(x):
        out = np.empty(x.size)
        for i in range(x.size):
            out[i] = math.sqrt(x[i])
        return out

    roots(np.arange(4.0))


def _receive(conn):
    """(request, fds) of one client, or None."""
    head, ancillary, _, _ = conn.recvmsg(8, socket.CMSG_SPACE(_FDS * _FD_SIZE))
    fds = []
    for level, kind, data in ancillary:
        if level == socket.SOL_SOCKET and kind == socket.SCM_RIGHTS:
            fds = list(struct.unpack(f"{len(data) // _FD_SIZE}i", data[: len(data) - len(data) % _FD_SIZE]))
    try:
        body = _recv_exact(conn, struct.unpack("!Q", head)[0]) if len(head) == 8 else None
    except OSError:  # the client left while it sent
        body = None
    try:
        request = marshal.loads(body) if body is not None and len(fds) == _FDS else None
    except (EOFError, ValueError, TypeError):
        request = None
    if request is None:  # a bad request: its descriptors are not kept (a later stage would inherit them)
        for fd in fds:
            os.close(fd)
        return None
    return request, fds


def _become_stage(request, fds, ready):
    """In the forked child: take the client's files, folder, environment and argv, and run the stage as ``python -m``.

    ``ready`` is written to once its signal handlers are set: a signal that
    came while the interpreter was still leaving fork() would be lost.

    Returns
    -------
    (int, bool)
        The exit code, and whether a KeyboardInterrupt ended the stage.
    """
    import runpy

    for i, fd in enumerate(fds):
        os.dup2(fd, i)
        os.close(fd)
    os.chdir(request["cwd"])
    os.environ.clear()
    os.environ.update(request["env"])
    module, *args = request["argv"]
    sys.path[0] = os.getcwd()  # as -m puts it
    sys.argv = [module, *args]  # runpy sets argv[0] to the module's file, as -m does
    for s in _FORWARDED:
        signal.signal(s, signal.default_int_handler if s == signal.SIGINT else signal.SIG_DFL)
    os.write(ready, b"r")
    os.close(ready)
    interrupted, code = False, 0
    try:
        runpy.run_module(module, run_name="__main__", alter_sys=True)
    except SystemExit as done:  # as the interpreter reads sys.exit's argument
        if done.code is None or isinstance(done.code, int):
            code = done.code or 0
        else:
            sys.stderr.write(f"{done.code}\n")
            code = 1
    except BaseException as error:
        sys.excepthook(type(error), error, error.__traceback__)
        interrupted, code = isinstance(error, KeyboardInterrupt), 1
    _leave_as_the_interpreter_does()
    return code, interrupted


def _leave_as_the_interpreter_does():
    """Join the stage's threads and run its exit functions, as the interpreter does before it finalises.

    Finalising itself (tearing down every module imported) is skipped: for
    an interpreter that holds SymPy, matplotlib and numba it takes longer
    than many stages run, and the kernel frees the memory at once. The
    threads are joined through threading's public API, which cannot run
    the hooks it keeps for executors: a worker of an executor the stage
    left without shutdown() would wait for work for ever, so each thread
    is waited for THREAD_JOIN_S at most, and one still running is named on
    stderr and left (the stages shut theirs down).
    """
    import threading

    main = threading.main_thread()
    for thread in threading.enumerate():
        if thread is not main and not thread.daemon:
            thread.join(THREAD_JOIN_S)
            if thread.is_alive():
                sys.stderr.write(
                    f"fork server: the stage's thread {thread.name!r} still runs after {THREAD_JOIN_S:g} s:"
                    " not waited for\n"
                )
    EXIT_FUNCTIONS.run()
    for f in (sys.stdout, sys.stderr):
        try:
            f.flush()
        except (OSError, ValueError):
            pass


class _ExitFunctions:
    """The atexit functions, kept so that a forked stage runs them.

    They are those registered in the server and its stages; a stage runs
    them as an exiting interpreter would.

    The interpreter runs them only while it finalises, which a forked stage
    skips, and atexit has no public call that runs them. So ``install``
    (the server's first step, before it imports a library) wraps
    atexit.register and atexit.unregister to keep a list of them too;
    ``run`` calls them, the last registered first, reporting an exception
    and going on, as atexit does.
    """

    def __init__(self):
        self.calls = []
        self._atexit = None

    def install(self):
        import atexit

        self._atexit = (atexit, atexit.register, atexit.unregister)
        atexit.register, atexit.unregister = self.register, self.unregister

    def register(self, func, *args, **kwargs):
        self.calls.append((func, args, kwargs))
        return self._atexit[1](func, *args, **kwargs)

    def unregister(self, func):
        self.calls = [c for c in self.calls if c[0] != func]
        return self._atexit[2](func)

    def run(self):
        import traceback

        while self.calls:
            func, args, kwargs = self.calls.pop()
            try:
                func(*args, **kwargs)
            except BaseException:
                sys.stderr.write(f"Exception ignored in atexit callback {func!r}:\n")
                traceback.print_exc()


EXIT_FUNCTIONS = _ExitFunctions()


def _die(code, interrupted):
    """End the forked child with ``code``, or of SIGINT after a KeyboardInterrupt (as python does)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)  # from here a Ctrl-C ends the child at once
    if interrupted:
        os.kill(os.getpid(), signal.SIGINT)
    os._exit(code)


class _Stages:
    """The server's stages while they run: each one's client, and how its end is seen.

    The server forks each stage itself and is its parent: it tells the
    client the stage's pid, then its exit status, which only a parent can
    wait for; a stage whose client is gone (killed) is interrupted as Ctrl-C
    would. With no pidfd (Linux before 5.3), the ends are polled.
    """

    POLL_S = 0.05

    def __init__(self, listener):
        self.listener = listener
        self.uid = os.getuid()
        self.clients = {}  # pid -> its client's connection, None once the client is gone
        self.pidfds = {}  # pidfd -> pid

    def __len__(self):
        return len(self.clients)

    def _fork(self, conn, request, fds, freeze):
        sys.stdout.flush()
        sys.stderr.flush()
        if freeze:
            gc.freeze()  # what is loaded so far is not the child's to collect (as after the preload)
        ready_r, ready_w = os.pipe()
        child = os.fork()
        if child == 0:
            self._child(conn, request, fds, ready_r, ready_w)
        os.close(ready_w)
        for fd in fds:
            os.close(fd)
        os.read(ready_r, 1)  # its handlers are set (or it is gone): the client may pass signals on from now
        os.close(ready_r)
        try:
            conn.sendall(b"P" + struct.pack("!q", child))
        except OSError:
            conn.close()  # the client is gone
            conn = None
            os.kill(child, signal.SIGINT)
        self.clients[child] = conn
        try:
            self.pidfds[os.pidfd_open(child)] = child
        except (AttributeError, OSError):
            pass  # polled

    def _child(self, conn, request, fds, ready_r, ready_w):
        """The forked child, every step in one try that ends in os._exit: it never returns into the server's loop."""
        code, interrupted = 1, False
        try:
            os.close(ready_r)
            self.listener.close()  # a stage left behind must not hold the socket
            for other in self.clients.values():
                if other is not None:
                    other.close()
            for pidfd in self.pidfds:
                os.close(pidfd)
            conn.close()
            code, interrupted = _become_stage(request, fds, ready_w)
        except BaseException as error:  # a Ctrl-C before the stage ran ends it as python's does
            interrupted = isinstance(error, KeyboardInterrupt)
            try:
                sys.excepthook(type(error), error, error.__traceback__)
                sys.stderr.flush()
            except BaseException:
                pass
        finally:
            try:
                _die(code, interrupted)
            finally:
                os._exit(1)  # a signal that came before _die could take it

    def _accept(self, freeze):
        try:
            conn, _ = self.listener.accept()
        except OSError:  # the client left before it was accepted
            return
        try:
            received = _receive(conn) if peer_uid(conn) == self.uid else None
        except OSError:  # the client left before it asked
            received = None
        if received is None:
            conn.close()
        else:
            self._fork(conn, received[0], received[1], freeze)

    def _end(self, pid, status):
        conn = self.clients.pop(pid)
        if conn is not None:
            try:
                conn.sendall(b"S" + struct.pack("!i", status))
            except OSError:
                pass
            conn.close()

    def poll(self, timeout, accept=True, freeze=False):
        """Wait up to ``timeout`` s (None: without end) for a request, a stage's end or a client's leaving, and act on what came; whether anything did."""
        conns = {conn: pid for pid, conn in self.clients.items() if conn is not None}
        polled = len(self.pidfds) < len(self.clients)
        if polled and (timeout is None or timeout > self.POLL_S):
            timeout = self.POLL_S
        watched = ([self.listener] if accept else []) + list(conns) + list(self.pidfds)
        ready = select.select(watched, [], [], timeout)[0]
        for r in ready:
            if r is self.listener:
                self._accept(freeze)
            elif r in conns:
                if self.clients.get(conns[r]) is not r:
                    continue  # its stage ended earlier in this round, and _end closed it
                try:
                    gone = not r.recv(1)
                except OSError:  # reset: a client that died with the reply unread
                    gone = True
                if gone:  # the client is gone (killed): interrupt the stage as Ctrl-C would
                    r.close()
                    self.clients[conns[r]] = None
                    os.kill(conns[r], signal.SIGINT)
            else:
                pid = self.pidfds.pop(r)
                os.close(r)
                self._end(pid, os.waitpid(pid, 0)[1])
        if polled:
            for pid in [p for p in self.clients if p not in self.pidfds.values()]:
                ended, status = os.waitpid(pid, os.WNOHANG)
                if ended:
                    self._end(pid, status)
                    ready.append(pid)
        return bool(ready)


def _lock(path):
    """The socket folder's lock file, open and locked (flock, exclusive): one for all its servers."""
    lock = os.open(os.path.join(os.path.dirname(path), "lock"), os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o600)
    fcntl.flock(lock, fcntl.LOCK_EX)
    return lock


def _listen(path):
    """(a socket listening at ``path``, its socket file's inode), or None where a live server has it.

    Under the folder's lock, so that two servers starting at once do not
    both take it: a socket file no server answers on (one that died) is
    removed first.
    """
    lock = _lock(path)
    try:
        probe = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            probe.connect(path)
            return None  # a live server
        except FileNotFoundError:
            pass
        except OSError:
            os.unlink(path)  # a socket file of a server that is gone
        finally:
            probe.close()
        listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        listener.bind(path)
        listener.listen(64)
        return listener, os.stat(path).st_ino
    finally:
        os.close(lock)


def _unlisten(listener, path, inode):
    """Close the listener and remove its socket file (``inode``), unless another server's has taken the path since."""
    lock = _lock(path)
    try:
        listener.close()
        try:
            if os.stat(path).st_ino == inode:
                os.unlink(path)
        except FileNotFoundError:
            pass
    finally:
        os.close(lock)


def serve(path):
    """Listen at ``path``, import PRELOAD, and fork a stage per request.

    It leaves once ``idle_seconds()`` pass with no stage running and none
    asked for.

    A request that comes while the preload runs is forked at once from what
    is loaded so far, if a core is free for it (the preload keeps one busy):
    a cold build's first stages would otherwise leave a core idle for the
    two seconds the preload takes.
    """
    EXIT_FUNCTIONS.install()
    sys.path[0] = os.getcwd()  # not this file's folder: the repository's modules are the children's to import
    folder = os.path.dirname(path)
    if socket_folder() != folder:
        return  # not this user's private folder
    try:
        listening = _listen(path)
    except OSError:
        return
    if listening is None:
        return  # another server has it
    listener, inode = listening
    try:
        stages = _Stages(listener)
        spare_cores = len(os.sched_getaffinity(0)) - 1
        _preload(lambda: stages.poll(0, accept=len(stages) < spare_cores, freeze=True))
        idle = idle_seconds()
        while stages.poll(None if len(stages) else idle) or len(stages):
            pass
    finally:
        _unlisten(listener, path, inode)


def main(argv):
    if argv[:1] == ["--serve"]:
        serve(argv[1])
        return
    if len(argv) < 2 or argv[0] != "-m":
        sys.stderr.write("usage: python -I -S pipeline/build/fork_server.py -m MODULE [ARG ...]\n")
        sys.exit(2)
    client(argv[1], argv[2:])


if __name__ == "__main__":
    main(sys.argv[1:])
