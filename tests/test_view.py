"""make view: the viewer where the user is, listening on this machine only (pipeline/tools/view.py)."""

import os
import socket
import subprocess
import sys
import time
import urllib.parse
import urllib.request

import pytest
from conftest import REPO

from pipeline.tools import view

PY = str(REPO / ".venv" / "bin" / "python")


def test_a_display_is_found_where_there_is_one():
    assert view.has_display({"DISPLAY": ":0"}, "linux") and view.has_display({"WAYLAND_DISPLAY": "wayland-0"}, "linux")
    assert not view.has_display({}, "linux") and not view.has_display({"DISPLAY": ""}, "linux")
    assert view.has_display({}, "darwin") and view.has_display({}, "win32")


def test_the_web_address_opens_the_served_recording():
    url = urllib.parse.urlsplit(view.web_url(9090, 9876))
    assert (url.scheme, url.hostname, url.port) == ("http", "127.0.0.1", 9090)
    assert urllib.parse.parse_qs(url.query)["url"] == ["rerun+http://127.0.0.1:9876/proxy"]
    assert "-L 9090:127.0.0.1:9090 -L 9876:127.0.0.1:9876" in view.ssh_forward(9090, 9876)


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listening(port):
    """Local addresses (hex, as /proc/net/tcp{,6} writes them) listening on ``port``."""
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as f:
            for line in f.readlines()[1:]:
                local, state = line.split()[1], line.split()[3]
                address, hex_port = local.split(":")
                if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                    found.append(address)
    return found


@pytest.fixture(scope="module")
def tiny_rrd(tmp_path_factory):
    # a recording of a few points: what is served does not matter here, only where
    path = tmp_path_factory.mktemp("view") / "tiny.rrd"
    code = "import rerun as rr, sys; rec = rr.RecordingStream('tiny'); rec.save(sys.argv[1]); rec.log('/x', rr.Scalars(1.0)); rec.flush()"
    subprocess.run([PY, "-c", code, str(path)], check=True, timeout=60)
    return path


def _start(args, env):
    return subprocess.Popen(
        [PY, "-m", "pipeline.tools.view", *args],
        cwd=REPO,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _headless_env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    return {**env, **extra}


@pytest.mark.skipif(sys.platform != "linux", reason="reads /proc/net/tcp")
def test_without_a_display_the_web_viewer_is_served_on_localhost_only(tiny_rrd):
    web, grpc = _free_port(), _free_port()
    proc = _start([str(tiny_rrd), "--web-port", str(web), "--grpc-port", str(grpc)], _headless_env())
    try:
        line = proc.stdout.readline()
        assert line.startswith(f"Open http://127.0.0.1:{web}/?url="), line
        assert "ssh -N -L" in proc.stdout.readline()
        page = urllib.request.urlopen(f"http://127.0.0.1:{web}/", timeout=10).read()
        assert b"<html" in page.lower()
        for port in (web, grpc):
            assert _listening(port) == ["0100007F"], (port, _listening(port))  # 127.0.0.1 and nothing else
    finally:
        proc.terminate()
        proc.wait(timeout=20)
    assert _gone(web, grpc), "the viewer outlived make view"


def _gone(*ports, within_s=10):
    """Whether nothing listens on ``ports`` any more (waiting up to ``within_s``)."""
    deadline = time.monotonic() + within_s
    while any(_listening(p) for p in ports) and time.monotonic() < deadline:
        time.sleep(0.2)
    return not any(_listening(p) for p in ports)


@pytest.mark.skipif(sys.platform != "linux", reason="reads /proc/net/tcp")
def test_a_display_that_cannot_open_falls_back_to_the_web_viewer(tiny_rrd):
    web, grpc = _free_port(), _free_port()
    proc = _start([str(tiny_rrd), "--web-port", str(web), "--grpc-port", str(grpc)], _headless_env(DISPLAY=":997"))
    try:
        assert proc.stdout.readline().startswith(f"Open http://127.0.0.1:{web}/")
    finally:
        proc.terminate()
        _, err = proc.communicate(timeout=20)
    assert _gone(web, grpc), "the viewer outlived make view"
    lines = err.strip().splitlines()
    assert (
        len(lines) == 1
        and lines[0].startswith("view: the native viewer could not start (")
        and "serving the web viewer instead" in lines[0]
    ), err


def test_a_port_in_use_is_one_line_and_status_1(tiny_rrd):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        proc = _start(
            [str(tiny_rrd), "--web", "--web-port", str(port), "--grpc-port", str(_free_port())], _headless_env()
        )
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 1 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"view: port {port} on 127.0.0.1 is in use"), err


def test_a_missing_recording_is_status_2(tmp_path):
    proc = _start([str(tmp_path / "none.rrd")], _headless_env())
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 2 and out == "" and err.count("\n") == 1 and "no recording at" in err
