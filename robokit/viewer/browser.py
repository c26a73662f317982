"""Headless Chromium: find it, and turn a static page or the live viewer into a PNG.

Two ways to take a picture of a Meshcat scene (measured on a 2-core VM with SwiftShader's software WebGL):

- :func:`screenshot_file`: ``chromium --headless --screenshot`` on a page of :meth:`Viewer.save_html`. The
  page holds the whole scene, so a *virtual* time budget is enough (about 4 s of real time for the Panda).
- :func:`screenshot_url` / :class:`HeadlessChromium`: the live viewer receives its scene over a websocket,
  which virtual time does not wait for, so Chromium is driven over the DevTools protocol (tornado's websocket
  client) and waits in *real* time before ``Page.captureScreenshot``.

Every Chromium is started in its own session with a fresh temporary profile; it is ended by its pid (and
the process group it leads) and the profile is removed, on success, on error and on timeout.
"""

from __future__ import annotations

import asyncio
import base64
import contextlib
import json
import os
import pathlib
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import urllib.request
from collections.abc import Sequence
from typing import IO, Any

from robokit import _validate
from robokit.errors import BrowserNotFound, InvalidArgument, ViewerError

#: Environment variable naming the Chromium executable to use (a path or a command name).
ENV_VAR = "ROBOKIT_CHROMIUM"
#: Command names looked up in PATH, in this order.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")
#: Flags of every headless run: no sandbox (containers), software WebGL, nothing talks to the network.
HEADLESS_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-crash-reporter",
    "--disable-breakpad",
    "--no-first-run",
    "--no-default-browser-check",
    "--hide-scrollbars",
    "--mute-audio",
)
_INSTALL_HINT = f"`apt-get install chromium`, or set {ENV_VAR} to the browser's executable"


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome executable, or ``None``.

    ``$ROBOKIT_CHROMIUM`` wins when set (``None`` if it names nothing executable); otherwise the first of
    :data:`CHROMIUM_NAMES` found in ``PATH``.
    """
    override = os.environ.get(ENV_VAR)
    if override:
        return shutil.which(os.path.expanduser(override))
    for name in CHROMIUM_NAMES:
        path = shutil.which(name)
        if path:
            return path
    return None


def require_chromium() -> str:
    """:func:`find_chromium`, or :class:`~robokit.errors.BrowserNotFound` saying how to install one."""
    path = find_chromium()
    if path is None:
        override = os.environ.get(ENV_VAR)
        if override:
            raise BrowserNotFound(f"{ENV_VAR}={override!r} is not an executable; {_INSTALL_HINT}")
        names = ", ".join(CHROMIUM_NAMES)
        raise BrowserNotFound(f"no headless Chromium found in PATH ({names}): {_INSTALL_HINT}")
    return path


#: Largest window side [px] accepted by :func:`screenshot_file` and :class:`HeadlessChromium`.
MAX_WINDOW_SIDE = 8192


def _check_size(size: Sequence[int]) -> tuple[int, int]:
    """(width, height) [px]: two integers in [1, :data:`MAX_WINDOW_SIDE`] (a tuple, list or array)."""
    try:
        if isinstance(size, (str, bytes)):
            raise TypeError
        w, h = size
    except (TypeError, ValueError):
        raise InvalidArgument(f"size: expected (width, height) in pixels, received {size!r}") from None
    width = _validate.integer(w, "size[0] (width [px])", minimum=1, maximum=MAX_WINDOW_SIDE)
    height = _validate.integer(h, "size[1] (height [px])", minimum=1, maximum=MAX_WINDOW_SIDE)
    return width, height


# -- the process --------------------------------------------------------------------------------------------


def _wait_exited(proc: subprocess.Popen[bytes], timeout_s: float) -> bool:
    """Wait until child ``proc`` exits, WITHOUT reaping it (its pid and process group stay reserved).

    Where ``os.waitid`` is missing (macOS) this falls back to ``Popen.poll``, which reaps.
    """
    deadline = time.monotonic() + timeout_s
    while True:
        if proc.returncode is not None:
            return True
        if hasattr(os, "waitid"):
            try:
                if os.waitid(os.P_PID, proc.pid, os.WEXITED | os.WNOWAIT | os.WNOHANG) is not None:
                    return True
            except ChildProcessError:  # already reaped
                return True
        elif proc.poll() is not None:
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.02)


def _end_process(proc: subprocess.Popen[bytes], grace_s: float = 5.0) -> None:
    """End a Chromium this module started: SIGTERM to its pid, then SIGKILL to the process group it leads.

    The leader is not reaped before the group is signalled, so its pid (= the group id) cannot have been
    reused by an unrelated process.
    """
    if proc.returncode is None:
        if not _wait_exited(proc, 0.0):
            with contextlib.suppress(ProcessLookupError):
                os.kill(proc.pid, signal.SIGTERM)
            _wait_exited(proc, grace_s)
        if proc.returncode is None:  # not reaped yet: the group id cannot belong to anyone else
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)  # the leader, if still alive, and any helper left behind
    proc.wait()


def _start(cmd: list[str], log: IO[bytes]) -> subprocess.Popen[bytes]:
    try:
        return subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT, start_new_session=True
        )
    except OSError as exc:
        raise BrowserNotFound(f"cannot run {cmd[0]!r}: {exc}; {_INSTALL_HINT}") from exc


def _tail(path: pathlib.Path, limit: int = 1500) -> str:
    try:
        return path.read_text("utf-8", "replace")[-limit:]
    except OSError:
        return ""


def screenshot_file(
    html_path: str | os.PathLike[str],
    png_path: str | os.PathLike[str],
    size: Sequence[int] = (1024, 768),
    budget_ms: int = 30000,
    *,
    timeout_s: float | None = None,
) -> pathlib.Path:
    """Render a local HTML file (e.g. :meth:`Viewer.save_html`) with headless Chromium into a PNG.

    Args:
        html_path: the page.
        png_path: where the PNG goes (overwritten).
        size: (width, height) of the window [px].
        budget_ms: Chromium's ``--virtual-time-budget`` [ms of virtual time] to let scripts run and meshes
            load; 30000 draws the whole Panda in about 4 s of real time. (A budget far shorter than the
            page's load, e.g. 100 ms, can leave Chromium waiting: the timeout then ends it.)
        timeout_s: real-time limit [s] (default ``budget_ms / 1000 + 30``); then the process group is killed.

    Returns:
        the absolute path of the PNG.

    Raises:
        BrowserNotFound: no Chromium. ViewerError: Chromium failed, timed out or wrote no PNG.
    """
    html = pathlib.Path(html_path).expanduser().resolve()
    if not html.is_file():
        raise InvalidArgument(f"html_path: no such file {str(html)!r}")
    png = pathlib.Path(png_path).expanduser().resolve()
    w, h = _check_size(size)
    budget = _validate.integer(budget_ms, "budget_ms", minimum=1)
    limit = (
        budget / 1000 + 30.0 if timeout_s is None else _validate.scalar(timeout_s, "timeout_s", positive=True)
    )
    chromium = require_chromium()
    png.unlink(missing_ok=True)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="robokit-chromium-"))
    log_path = tmp / "chromium.log"
    try:
        cmd = [
            chromium,
            *HEADLESS_FLAGS,
            f"--user-data-dir={tmp / 'profile'}",
            f"--screenshot={png}",
            f"--window-size={w},{h}",
            f"--virtual-time-budget={budget}",
            html.as_uri(),
        ]
        with open(log_path, "wb") as log:
            proc = _start(cmd, log)
            try:
                finished = _wait_exited(proc, limit)
            finally:
                _end_process(proc, grace_s=2.0)
        if not finished:
            raise ViewerError(f"chromium did not finish the screenshot of {html.name} within {limit:g} s")
        if proc.returncode != 0 or not png.is_file():
            raise ViewerError(
                f"chromium exited with code {proc.returncode} and {'a' if png.is_file() else 'no'} PNG:\n"
                f"{_tail(log_path)}"
            )
        return png
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# -- DevTools protocol ------------------------------------------------------------------------------------


class HeadlessChromium:
    """One headless Chromium driven over the DevTools protocol, for pages that load in real time.

    Example::

        with HeadlessChromium(size=(1024, 768)) as browser:
            browser.navigate(viewer.url)
            time.sleep(8.0)                      # the scene arrives over the viewer's websocket
            browser.screenshot("live.png")

    Args:
        size: viewport (width, height) [px].
        timeout_s: limit [s] for starting and for each protocol command.

    Attributes:
        pid: process id of the browser (robokit ends it by this pid in :meth:`close`).

    Raises:
        BrowserNotFound: no Chromium. ViewerError: it did not start or stopped answering.
    """

    def __init__(self, size: Sequence[int] = (1024, 768), *, timeout_s: float = 30.0) -> None:
        self._proc: subprocess.Popen[bytes] | None = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._ws: Any = None
        self._thread: threading.Thread | None = None
        self._tmp = pathlib.Path(tempfile.mkdtemp(prefix="robokit-chromium-"))
        self._events: list[dict[str, Any]] = []
        self._next_id = 0
        try:
            wh, limit = _check_size(size), _validate.scalar(timeout_s, "timeout_s", positive=True)
            self._open(require_chromium(), wh, limit)
        except BaseException:
            self.close()
            raise

    def _open(self, chromium: str, size: tuple[int, int], timeout_s: float) -> None:
        self.timeout_s = timeout_s
        profile = self._tmp / "profile"
        cmd = [
            chromium,
            *HEADLESS_FLAGS,
            f"--user-data-dir={profile}",
            f"--window-size={size[0]},{size[1]}",
            "--remote-debugging-address=127.0.0.1",
            "--remote-debugging-port=0",
            "about:blank",
        ]
        self._log_path = self._tmp / "chromium.log"
        with open(self._log_path, "wb") as log:
            self._proc = _start(cmd, log)
        self.pid = self._proc.pid
        port = self._devtools_port(profile / "DevToolsActivePort", timeout_s)
        no_proxy = urllib.request.build_opener(urllib.request.ProxyHandler({}))
        with no_proxy.open(f"http://127.0.0.1:{port}/json/list", timeout=timeout_s) as resp:
            targets = json.load(resp)
        pages = [t for t in targets if t.get("type") == "page" and "webSocketDebuggerUrl" in t]
        if not pages:
            raise ViewerError(f"chromium (pid {self.pid}) shows no page target: {targets}")
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="robokit-devtools", daemon=True)
        self._thread.start()
        self._ws = self._run(self._connect(pages[0]["webSocketDebuggerUrl"]))
        self.call("Page.enable")
        self.call(
            "Emulation.setDeviceMetricsOverride",
            width=size[0],
            height=size[1],
            deviceScaleFactor=1,
            mobile=False,
        )

    def _devtools_port(self, path: pathlib.Path, timeout_s: float) -> int:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self._proc is not None and self._proc.poll() is not None:
                code = self._proc.returncode
                raise ViewerError(f"chromium exited with code {code}:\n{_tail(self._log_path)}")
            with contextlib.suppress(OSError, ValueError):
                lines = path.read_text().split()
                if len(lines) >= 2:
                    return int(lines[0])
            time.sleep(0.05)
        tail = _tail(self._log_path)
        raise ViewerError(f"chromium wrote no DevToolsActivePort within {timeout_s:g} s:\n{tail}")

    # -- async plumbing (the event loop runs in its own thread, so this works inside Jupyter too) ---------
    def _run(self, coro: Any, timeout_s: float | None = None) -> Any:
        if self._loop is None:
            raise ViewerError("the browser is closed")
        future = asyncio.run_coroutine_threadsafe(coro, self._loop)
        try:
            return future.result(self.timeout_s if timeout_s is None else timeout_s)
        except TimeoutError:
            future.cancel()
            limit = self.timeout_s if timeout_s is None else timeout_s
            raise ViewerError(f"chromium (pid {self.pid}) did not answer within {limit:g} s") from None

    @staticmethod
    async def _connect(url: str) -> Any:
        from tornado.websocket import websocket_connect

        return await websocket_connect(url, max_message_size=1 << 30)

    async def _call(self, method: str, params: dict[str, Any]) -> dict[str, Any]:
        self._next_id += 1
        mid = self._next_id
        await self._ws.write_message(json.dumps({"id": mid, "method": method, "params": params}))
        while True:
            raw = await self._ws.read_message()
            if raw is None:
                raise ViewerError(f"chromium (pid {self.pid}) closed the DevTools connection")
            msg = json.loads(raw)
            if msg.get("id") == mid:
                if "error" in msg:
                    raise ViewerError(f"DevTools {method} failed: {msg['error']}")
                return dict(msg.get("result", {}))
            if "method" in msg:
                self._events.append(msg)

    async def _wait_event(self, method: str) -> dict[str, Any]:
        while True:
            for k, event in enumerate(self._events):
                if event.get("method") == method:
                    del self._events[: k + 1]
                    return event
            raw = await self._ws.read_message()
            if raw is None:
                raise ViewerError(f"chromium (pid {self.pid}) closed the DevTools connection")
            msg = json.loads(raw)
            if "method" in msg:
                self._events.append(msg)

    # -- public commands ----------------------------------------------------------------------------------
    def call(self, method: str, **params: Any) -> dict[str, Any]:
        """Send one DevTools command (``"Page.navigate"``, ``"Runtime.evaluate"``, ...); return its result."""
        return dict(self._run(self._call(method, params)))

    def navigate(self, url: str) -> None:
        """Open ``url`` and wait for its ``load`` event (scripts ran; websocket content may still arrive)."""
        self._events.clear()
        result = self.call("Page.navigate", url=url)
        if result.get("errorText"):
            raise ViewerError(f"chromium cannot open {url}: {result['errorText']}")
        self._run(self._wait_event("Page.loadEventFired"))

    def evaluate(self, expression: str) -> Any:
        """Evaluate a JavaScript expression in the page and return its value (JSON-serialisable)."""
        result = self.call("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in result:
            raise ViewerError(f"JavaScript error: {result['exceptionDetails'].get('text', result)}")
        return result.get("result", {}).get("value")

    def screenshot(self, png_path: str | os.PathLike[str]) -> pathlib.Path:
        """Capture the viewport as a PNG at ``png_path`` (overwritten); returns the absolute path."""
        result = self.call("Page.captureScreenshot", format="png")
        png = pathlib.Path(png_path).expanduser().resolve()
        png.write_bytes(base64.b64decode(result["data"]))
        return png

    # -- lifetime -----------------------------------------------------------------------------------------
    @property
    def closed(self) -> bool:
        return self._proc is None or self._proc.returncode is not None

    def close(self) -> None:
        """Disconnect, end the browser by its pid (then its process group), remove the profile. Idempotent."""
        loop, ws, thread = self._loop, self._ws, self._thread
        if loop is not None and ws is not None:
            with contextlib.suppress(Exception):
                asyncio.run_coroutine_threadsafe(self._aclose(ws), loop).result(2.0)
        self._loop = self._ws = self._thread = None
        if self._proc is not None:
            _end_process(self._proc)
        if loop is not None:
            loop.call_soon_threadsafe(loop.stop)
            if thread is not None:
                thread.join(2.0)
            if not loop.is_running():
                loop.close()
        shutil.rmtree(self._tmp, ignore_errors=True)

    @staticmethod
    async def _aclose(ws: Any) -> None:
        ws.close()
        with contextlib.suppress(Exception):
            await asyncio.wait_for(_drain(ws), 1.0)

    def __enter__(self) -> HeadlessChromium:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()


async def _drain(ws: Any) -> None:
    while await ws.read_message() is not None:
        pass


def screenshot_url(
    url: str,
    png_path: str | os.PathLike[str],
    wait_s: float = 8.0,
    *,
    size: Sequence[int] = (1024, 768),
) -> pathlib.Path:
    """Screenshot a live page (e.g. :attr:`Viewer.url`) after waiting ``wait_s`` [s] of real time.

    The Meshcat page receives its scene over a websocket after it has loaded; 8 s is enough for the Panda
    with software WebGL on 2 cores. Chromium is ended by its pid afterwards.

    Returns:
        the absolute path of the PNG.
    """
    wait = _validate.scalar(wait_s, "wait_s", nonnegative=True)
    with HeadlessChromium(size=size) as browser:
        browser.navigate(url)
        time.sleep(wait)
        return browser.screenshot(png_path)
