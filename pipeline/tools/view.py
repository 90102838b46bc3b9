"""Browse a recording where the user is: ``python -m pipeline.tools.view results/traces.rrd``.

On a machine with a display, the native rerun viewer opens the recording.
Without one (a lab server reached over SSH, a container), or with ``--web``,
rerun serves its web viewer and prints the address to open, and the one-line
SSH port forward for a remote machine. Either way every port listens on
127.0.0.1 only, unless ``--bind`` says otherwise: a recording is nobody
else's business. Where neither viewer can start, one line on stderr says
why, with exit status 1.

``make view`` runs this on OUT's recording (``WEB=1``, ``BIND=...``,
``WEB_PORT=...``, ``GRPC_PORT=...``).
"""

import argparse
import getpass
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.parse
from pathlib import Path

LOCALHOST = "127.0.0.1"
# How long the native viewer must stay up to count as started: its display
# errors (no X server, no Wayland socket) come within a second.
NATIVE_START_S = 3.0
SERVE_START_S = 20.0


def has_display(environ=os.environ, platform=sys.platform):
    """Whether a native window can open: always on macOS and Windows; on Linux, an X or Wayland display."""
    if platform == "darwin" or platform.startswith("win"):
        return True
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY") or environ.get("WAYLAND_SOCKET"))


def web_url(web_port, grpc_port, host=LOCALHOST):
    """The page that opens the served recording in the web viewer."""
    source = f"rerun+http://{host}:{grpc_port}/proxy"
    return f"http://{host}:{web_port}/?url={urllib.parse.quote(source, safe='')}"


def ssh_forward(web_port, grpc_port):
    """The command that brings both ports of a remote machine to the user's own localhost."""
    return f"ssh -N -L {web_port}:{LOCALHOST}:{web_port} -L {grpc_port}:{LOCALHOST}:{grpc_port} {getpass.getuser()}@{socket.gethostname()}"


def rerun_executable():
    """The rerun executable beside this interpreter (the project's venv), else on PATH."""
    beside = Path(sys.executable).with_name("rerun")
    return str(beside) if beside.exists() else shutil.which("rerun")


def _port_free(bind, port):
    with socket.socket(socket.AF_INET6 if ":" in bind else socket.AF_INET) as s:
        try:
            s.bind((bind, port))
        except OSError:
            return False
    return True


def _wait_listening(proc, port, timeout_s):
    """True once ``port`` accepts connections on localhost; False if ``proc`` ends first or time runs out."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return False
        with socket.socket() as s:
            s.settimeout(0.2)
            if s.connect_ex((LOCALHOST, port)) == 0:
                return True
        time.sleep(0.1)
    return False


_RUNNING = []  # the viewer processes started here: a SIGTERM ends their sessions first


def _running(proc):
    _RUNNING.append(proc)
    return proc


def _on_sigterm(*_):
    """SIGTERM (a supervisor, a test): end every viewer session, then unwind like Ctrl-C.

    The viewers go first, from the handler itself: the SystemExit that follows
    can land where Python only reports it ("Exception ignored", in a
    finaliser), and the main flow, waiting on a viewer, then still returns.
    """
    for proc in _RUNNING:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
        except (ProcessLookupError, PermissionError):
            pass
    sys.exit(0)


def serve_web(rerun, rrd, bind, web_port, grpc_port, stderr=None):
    """Start rerun's web viewer and gRPC server on ``bind``; the running process, or None with a reason."""
    for port in (web_port, grpc_port):
        if not _port_free(bind, port):
            return (
                None,
                f"port {port} on {bind} is in use (another viewer?); choose others with WEB_PORT=... GRPC_PORT=...",
            )
    cmd = [rerun, "--serve-web", str(rrd), "--bind", bind, "--web-viewer-port", str(web_port), "--port", str(grpc_port)]
    # a session of its own: the rerun entry point is a wrapper around the viewer binary, and stop() ends both
    proc = _running(
        subprocess.Popen(
            cmd,
            stdout=subprocess.DEVNULL,
            stderr=stderr if stderr is not None else subprocess.DEVNULL,
            start_new_session=True,
        )
    )
    try:
        listening = _wait_listening(proc, web_port, SERVE_START_S)
    except BaseException:  # stopped while it starts: it goes with us
        stop(proc)
        raise
    if not listening:
        stop(proc)
        return None, f"rerun's web viewer did not start on {bind}:{web_port}"
    return proc, None


def stop(proc, grace_s=5.0):
    """End a server started by serve_web, with every process of its session."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(grace_s)
            break
        except subprocess.TimeoutExpired:
            continue


def _native(rerun, rrd, bind):
    """Run the native viewer; None once it was up and closed, else why it could not start."""
    proc = _running(
        subprocess.Popen(
            [rerun, str(rrd), "--bind", bind, "--port", "auto"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
    )
    try:
        proc.wait(NATIVE_START_S)
    except subprocess.TimeoutExpired:
        proc.stderr.close()  # up: its later messages are not ours to read
        try:
            proc.wait()
        finally:
            stop(proc)  # closed, or we were stopped (Ctrl-C, SIGTERM): the viewer goes with us
        return None
    if proc.returncode == 0:
        return None
    lines = [line.strip() for line in proc.stderr.read().splitlines() if line.strip()]
    return lines[-1] if lines else f"exit status {proc.returncode}"


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m pipeline.tools.view", description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", type=Path, help="the .rrd file, e.g. results/traces.rrd")
    parser.add_argument("--web", action="store_true", help="serve the web viewer even where a display exists")
    parser.add_argument(
        "--bind", default=LOCALHOST, help=f"address to listen on (default {LOCALHOST}: this machine only)"
    )
    parser.add_argument("--web-port", type=int, default=9090, help="HTTP port of the web viewer (default 9090)")
    parser.add_argument(
        "--grpc-port", type=int, default=9876, help="port the web viewer streams the recording from (default 9876)"
    )
    args = parser.parse_args(argv)
    # a SIGTERM (a supervisor, a test) unwinds like Ctrl-C, so that no viewer outlives us
    signal.signal(signal.SIGTERM, _on_sigterm)
    if not args.recording.is_file():
        print(f"view: no recording at {args.recording} (make all builds it)", file=sys.stderr)
        return 2
    rerun = rerun_executable()
    if rerun is None:
        print("view: the rerun executable is not installed (make all creates .venv with it)", file=sys.stderr)
        return 1
    if not args.web and has_display():
        try:
            why = _native(rerun, args.recording, args.bind)
        except KeyboardInterrupt:
            return 0
        if why is None:
            return 0
        print(f"view: the native viewer could not start ({why}); serving the web viewer instead", file=sys.stderr)
    proc, why = serve_web(rerun, args.recording, args.bind, args.web_port, args.grpc_port)
    if proc is None:
        print(f"view: {why}", file=sys.stderr)
        return 1
    try:
        print(f"Open {web_url(args.web_port, args.grpc_port)} in a browser (Ctrl-C stops the viewer).")
        if args.bind == LOCALHOST:
            print(f"From another machine, forward both ports first: {ssh_forward(args.web_port, args.grpc_port)}")
        else:
            print(
                f"Listening on {args.bind}: anyone who reaches this machine on ports {args.web_port} and {args.grpc_port} can see the recording."
            )
        sys.stdout.flush()
        return proc.wait()
    except KeyboardInterrupt:
        return 0
    finally:
        stop(proc)


if __name__ == "__main__":
    sys.exit(main())
