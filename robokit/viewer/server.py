"""The Meshcat server process, bound to the loopback interface only.

meshcat 0.3.2 starts ``python -m meshcat.servers.zmqserver``, whose tornado file server listens on every
interface (``0.0.0.0:7000``): anyone on the network can watch the scene and send it commands. robokit runs its
own server process instead. It is the same ``ZMQWebSocketBridge``, except that the HTTP/websocket server
listens on ``127.0.0.1`` and the zmq socket on ``tcp://127.0.0.1``. Like meshcat, it takes the first free
port from 7000 (web) and 6000 (zmq), so several viewers can run at once.

Process hygiene (the server must never outlive the Python process that started it):

- :class:`MeshcatServer` ends the process by its pid in :meth:`MeshcatServer.stop`, when the object is
  garbage collected, and at interpreter exit (a :func:`weakref.finalize`, which ``atexit`` also runs).
- On Linux the child asks the kernel for ``PR_SET_PDEATHSIG`` = SIGTERM, so it also dies when the parent is
  killed (SIGKILL included). The signal follows the *thread* that started the server: start viewers from a
  thread that lives as long as they do (the main thread, normally).
- The server runs in its own session (``start_new_session=True``), so a Ctrl-C in a terminal reaches the
  parent only; the parent's ``atexit`` then stops the server.

Child side: ``main()`` (run as ``python -c "from robokit.viewer.server import main; main()"``) prints
``zmq_url=...`` and ``web_url=...`` on two lines, like meshcat's server, then serves until it is terminated.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import os
import selectors
import signal
import subprocess
import sys
import tempfile
import time
import weakref
from collections.abc import Sequence
from typing import IO, Any

from robokit import _validate
from robokit.errors import ViewerError

#: The only address the server listens on.
LOOPBACK = "127.0.0.1"
#: Seconds allowed for the server process to print its URLs.
START_TIMEOUT_S = 20.0
#: Seconds allowed for the server process to end after SIGTERM before SIGKILL.
STOP_TIMEOUT_S = 3.0

_PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_CHILD_CODE = "from robokit.viewer.server import main; main()"


# -- child side -------------------------------------------------------------------------------------------


def _die_with_parent(parent_pid: int | None) -> None:
    """Linux: have the kernel send SIGTERM to this process when its parent dies (``prctl(2)``)."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
        err = ctypes.get_errno()
        print(f"robokit meshcat server: prctl(PR_SET_PDEATHSIG) failed: {os.strerror(err)}", file=sys.stderr)
    if parent_pid is not None and os.getppid() != parent_pid:  # the parent died before prctl took effect
        sys.exit(1)


def _loopback_bridge_class() -> type:
    from meshcat.servers.zmqserver import ZMQWebSocketBridge

    class LoopbackBridge(ZMQWebSocketBridge):
        """``ZMQWebSocketBridge`` whose tornado application listens on 127.0.0.1 only."""

        def __init__(self) -> None:
            super().__init__(host=LOOPBACK)  # host also sets the zmq address: tcp://127.0.0.1:<port>

        def make_app(self) -> Any:
            app = super().make_app()
            listen_everywhere = app.listen

            def listen_loopback(port: int, **kwargs: Any) -> Any:
                kwargs["address"] = LOOPBACK
                return listen_everywhere(port, **kwargs)

            app.listen = listen_loopback  # the bridge calls self.app.listen(port) while searching a free port
            return app

    return LoopbackBridge


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of the server process: bind, print the two URLs, serve until terminated."""
    parser = argparse.ArgumentParser(description="robokit's Meshcat server (127.0.0.1 only)")
    parser.add_argument("--parent-pid", type=int, default=None, help="exit if this process is not the parent")
    args = parser.parse_args(sys.argv[1:] if argv is None else list(argv))
    _die_with_parent(args.parent_pid)
    bridge = _loopback_bridge_class()()
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    # Nobody reads stdout after the URLs: send later prints to stderr (a file) so a full pipe never blocks us.
    os.dup2(sys.stderr.fileno(), sys.stdout.fileno())
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


# -- parent side ------------------------------------------------------------------------------------------


def _terminate(proc: subprocess.Popen[bytes], log: IO[bytes]) -> None:
    """End ``proc`` (a process this module started) by its pid: SIGTERM, then SIGKILL. Idempotent."""
    try:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
    finally:
        if proc.stdout is not None:
            proc.stdout.close()
        log.close()


def _read_tail(log: IO[bytes], limit: int = 2000) -> str:
    with contextlib.suppress(OSError, ValueError):
        log.flush()
        log.seek(0)
        return log.read().decode("utf-8", "replace")[-limit:]
    return ""


class MeshcatServer:
    """One server process started by robokit.

    Attributes:
        pid: process id of the server.
        zmq_url: ``tcp://127.0.0.1:<port>`` (commands from Python).
        web_url: ``http://127.0.0.1:<port>/static/`` (the page a browser opens).
        process: the ``subprocess.Popen`` object.
    """

    def __init__(self, process: subprocess.Popen[bytes], log: IO[bytes], zmq_url: str, web_url: str) -> None:
        self.process, self.zmq_url, self.web_url = process, zmq_url, web_url
        self.pid: int = process.pid
        self._log = log
        self._finalizer = weakref.finalize(self, _terminate, process, log)  # at GC and at interpreter exit

    @classmethod
    def start(cls, timeout_s: float = START_TIMEOUT_S) -> MeshcatServer:
        """Start a server process and wait (at most ``timeout_s`` [s]) for its URLs.

        Raises:
            ViewerError: the process could not start, exited early, printed no URLs in time, or printed URLs
                that are not on 127.0.0.1.
            InvalidArgument, NonFiniteInput: ``timeout_s`` is not a positive number.
        """
        timeout_s = _validate.scalar(timeout_s, "timeout_s", positive=True)
        log = tempfile.TemporaryFile(prefix="robokit-meshcat-")  # noqa: SIM115 (owned by the server object)
        cmd = [sys.executable, "-u", "-c", _CHILD_CODE, "--parent-pid", str(os.getpid())]
        env = dict(os.environ)  # the child must import this robokit, even one put on sys.path by hand
        package_root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH", "")) if p)
        try:
            proc = subprocess.Popen(
                cmd,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.PIPE,
                stderr=log,
                env=env,
                start_new_session=True,
            )
        except OSError as exc:
            log.close()
            raise ViewerError(f"cannot start the Meshcat server process {cmd[0]!r}: {exc}") from exc
        try:
            lines = _read_lines(proc, 2, timeout_s)
            urls = dict(line.split("=", 1) for line in lines if "=" in line)
            zmq_url, web_url = urls.get("zmq_url", ""), urls.get("web_url", "")
            if not zmq_url.startswith(f"tcp://{LOOPBACK}:") or not web_url.startswith(f"http://{LOOPBACK}:"):
                raise ViewerError(f"the Meshcat server printed unexpected URLs: {lines}")
        except ViewerError as exc:
            tail = _read_tail(log)
            _terminate(proc, log)
            raise ViewerError(f"{exc}\n--- server stderr ---\n{tail}" if tail else str(exc)) from None
        except BaseException:
            _terminate(proc, log)
            raise
        return cls(proc, log, zmq_url, web_url)

    @property
    def alive(self) -> bool:
        """Whether the server process is still running."""
        return self.process.poll() is None

    def stop(self) -> None:
        """End the server process (SIGTERM, then SIGKILL after 3 s). Safe to call more than once."""
        self._finalizer()

    def stderr_text(self) -> str:
        """What the server wrote on stderr so far (connections, warnings), for diagnosis."""
        return _read_tail(self._log, limit=1 << 20) if self._finalizer.alive else ""

    def __repr__(self) -> str:
        state = "running" if self.alive else "stopped"
        return f"MeshcatServer(pid={self.pid}, {self.web_url}, {state})"


def _read_lines(proc: subprocess.Popen[bytes], n: int, timeout_s: float) -> list[str]:
    """The first ``n`` lines ``proc`` prints on stdout, waiting at most ``timeout_s`` [s] in total."""
    if proc.stdout is None:
        raise ViewerError("the Meshcat server process has no stdout pipe")
    fd = proc.stdout.fileno()
    buf = b""
    deadline = time.monotonic() + timeout_s
    with selectors.DefaultSelector() as sel:
        sel.register(fd, selectors.EVENT_READ)
        while buf.count(b"\n") < n:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise ViewerError(f"the Meshcat server printed no URLs within {timeout_s:g} s")
            if not sel.select(remaining):
                continue
            chunk = os.read(fd, 4096)
            if not chunk:  # EOF: the process ended
                try:
                    code: int | str = proc.wait(timeout=STOP_TIMEOUT_S)
                except subprocess.TimeoutExpired:
                    code = "none (it closed its stdout)"
                raise ViewerError(f"the Meshcat server process exited prematurely with exit code {code}")
            buf += chunk
    return [line.strip() for line in buf.decode("utf-8", "replace").splitlines()[:n]]
