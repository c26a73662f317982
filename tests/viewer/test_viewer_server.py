"""The Meshcat server robokit starts: loopback only, free ports, and no process left behind."""

from __future__ import annotations

import gc
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request

import pytest

from robokit.errors import ViewerError
from robokit.viewer import MeshcatServer, Viewer

linux_only = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc (Linux only)")


def _running(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie waiting for its reaper counts as ended)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            state = f.read().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state not in ("Z", "X")


def _wait_ended(pid: int, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while _running(pid):
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def _decode_address(hex_addr: str) -> tuple[str, int]:
    host, port = hex_addr.split(":")
    raw = bytes.fromhex(host)
    if len(raw) == 4:
        return socket.inet_ntop(socket.AF_INET, raw[::-1]), int(port, 16)
    words = b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))  # four little-endian 32-bit words
    return socket.inet_ntop(socket.AF_INET6, words), int(port, 16)


def listening_sockets(pid: int) -> list[tuple[str, int]]:
    """(address, port) of every TCP socket in LISTEN state that process ``pid`` holds, from /proc."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            m = re.fullmatch(r"socket:\[(\d+)\]", os.readlink(f"/proc/{pid}/fd/{fd}"))
        except OSError:
            continue
        if m:
            inodes.add(m.group(1))
    found = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        if not os.path.exists(table):
            continue
        with open(table) as f:
            for line in f.readlines()[1:]:
                fields = line.split()
                if fields[3] == "0A" and fields[9] in inodes:  # 0A = TCP_LISTEN
                    found.append(_decode_address(fields[1]))
    return sorted(found)


def _port(url: str) -> int:
    return int(re.search(r":(\d+)", url.split("//", 1)[1]).group(1))


@linux_only
def test_server_listens_on_loopback_only_and_ends_on_close(panda):
    viewer = Viewer(panda)
    pid = viewer.server.pid
    try:
        sockets = listening_sockets(pid)
        ports = {_port(viewer.server.zmq_url), _port(viewer.url)}
        assert {p for _, p in sockets} == ports  # exactly the zmq socket and the web server
        assert all(addr == "127.0.0.1" for addr, _ in sockets), sockets
        if shutil.which("ss"):  # the same from the kernel's socket diagnostics, when iproute2 is there
            out = subprocess.run(["ss", "-ltnpH"], capture_output=True, text=True, check=True).stdout
            ours = [line.split()[3] for line in out.splitlines() if f"pid={pid}," in line]
            assert len(ours) == 2, out
            assert all(local.startswith("127.0.0.1:") for local in ours), ours
        no_proxy = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        with no_proxy.open(viewer.url, timeout=5) as resp:  # the page is really served
            assert b"MeshCat.Viewer" in resp.read()
    finally:
        viewer.close()
    assert viewer.closed
    assert not viewer.server.alive
    assert _wait_ended(pid, 1.0)
    viewer.close()  # idempotent


@linux_only
def test_server_ends_on_context_exit_even_when_the_body_raises(panda):
    with pytest.raises(RuntimeError, match="boom"), Viewer(panda) as viewer:
        pid = viewer.server.pid
        assert _running(pid)
        raise RuntimeError("boom")
    assert _wait_ended(pid, 1.0)


@linux_only
def test_server_ends_when_the_viewer_is_garbage_collected(panda):
    viewer = Viewer(panda)
    pid = viewer.server.pid
    del viewer
    gc.collect()
    assert _wait_ended(pid, 1.0)


@linux_only
def test_two_viewers_run_at_once_on_different_ports(panda):
    with Viewer(panda) as first, Viewer(panda) as second:
        assert first.server.pid != second.server.pid
        assert _port(first.url) != _port(second.url)
        assert _port(first.server.zmq_url) != _port(second.server.zmq_url)
        for viewer in (first, second):
            viewer.display(panda.q0)  # both answer
            assert all(addr == "127.0.0.1" for addr, _ in listening_sockets(viewer.server.pid))


@linux_only
def test_server_dies_with_a_killed_parent():
    """PR_SET_PDEATHSIG: SIGKILL the Python process that owns a viewer; its server must follow."""
    code = (
        "import sys, time, robokit\n"
        "from robokit.viewer import Viewer\n"
        "v = Viewer(robokit.load('planar_2r'))\n"
        "print(v.server.pid, flush=True)\n"
        "time.sleep(60)\n"
    )
    parent = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    server_pid = None
    try:
        server_pid = int(parent.stdout.readline())
        assert _running(server_pid)
        parent.kill()
        parent.wait(5)
        assert _wait_ended(server_pid, 5.0), "the server outlived its killed parent"
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait(5)
        parent.stdout.close()
        if server_pid is not None and _running(server_pid):  # started (indirectly) by this test
            os.kill(server_pid, signal.SIGKILL)


def test_meshcat_server_start_and_stop():
    server = MeshcatServer.start()
    try:
        assert server.alive
        assert server.zmq_url.startswith("tcp://127.0.0.1:")
        assert server.web_url.startswith("http://127.0.0.1:") and server.web_url.endswith("/static/")
        assert "running" in repr(server)
    finally:
        server.stop()
    assert not server.alive
    assert server.process.returncode is not None
    assert "stopped" in repr(server)
    server.stop()  # idempotent


@linux_only
def test_a_server_that_exits_early_raises_viewer_error(monkeypatch, panda):
    from robokit.viewer import server as server_module

    monkeypatch.setattr(
        server_module, "_CHILD_CODE", "import sys; print('no urls', file=sys.stderr); sys.exit(3)"
    )
    with pytest.raises(ViewerError, match="exit code 3") as info:
        MeshcatServer.start()
    assert "no urls" in str(info.value)  # the server's stderr is in the message
    with pytest.raises(ViewerError):
        Viewer(panda)


@linux_only
def test_a_silent_server_times_out_and_is_ended(monkeypatch):
    from robokit.viewer import server as server_module

    code = "import os, sys, time; print(os.getpid(), file=sys.stderr, flush=True); time.sleep(60)"
    monkeypatch.setattr(server_module, "_CHILD_CODE", code)
    started = []
    real_popen = subprocess.Popen

    def recording_popen(*args, **kwargs):
        proc = real_popen(*args, **kwargs)
        started.append(proc.pid)
        return proc

    monkeypatch.setattr(server_module.subprocess, "Popen", recording_popen)
    with pytest.raises(ViewerError, match=r"no URLs within 0\.5 s"):
        MeshcatServer.start(timeout_s=0.5)
    [pid] = started
    assert _wait_ended(pid, 1.0)
