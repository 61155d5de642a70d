"""Test harness: headless Chromium driven over the DevTools protocol (--remote-debugging-pipe) for render tests.

The pipe (fds 3 and 4 of the browser, NUL-separated JSON) needs no port and no extra package. A
page is loaded, console messages and uncaught exceptions are collected, JavaScript is evaluated
on it and screenshots are taken through the same connection.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path


INSTALL_HINT = "needs Debian's chromium: `apt-get install -y chromium` (as root) enables the replay render tests"
# Set to 1 (as .ci/run does) to make a missing chromium fail the render tests instead of skipping them.
REQUIRE_ENV = "GRASPPLAN_REQUIRE_CHROMIUM"
TIMEOUT_S = 60.0
WINDOW = (800, 600)


class CdpError(RuntimeError):
    pass


def processes_in_session(sid: int) -> list[int]:
    """Pids of the live processes whose session id is ``sid`` (from /proc)."""
    pids = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:  # the process ended while we looked
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            pids.append(int(stat.parent.name))
    return pids


class HeadlessChromium:
    """One headless Chromium process; :meth:`open` loads a page in a fresh tab."""

    def __init__(self, executable: str):
        self._profile = tempfile.mkdtemp(prefix="graspplan-chromium-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()
        # Move the browser's ends above 10 first so that placing them on 3 and 4 cannot clobber.
        child_r = fcntl.fcntl(to_browser_r, fcntl.F_DUPFD_CLOEXEC, 10)
        child_w = fcntl.fcntl(from_browser_w, fcntl.F_DUPFD_CLOEXEC, 10)
        os.close(to_browser_r)
        os.close(from_browser_w)

        def place_pipes():
            os.dup2(child_r, 3)
            os.dup2(child_w, 4)

        args = [
            executable, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
            "--disable-quic", "--no-first-run", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--disable-extensions",
            f"--user-data-dir={self._profile}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
            "--remote-debugging-pipe", "about:blank",
        ]
        self.proc = subprocess.Popen(args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                     stderr=subprocess.DEVNULL, pass_fds=(3, 4), preexec_fn=place_pipes,
                                     start_new_session=True)
        os.close(child_r)
        os.close(child_w)
        self._buffer = b""
        self._next_id = 0
        self.events: list[dict] = []

    # -- protocol ---------------------------------------------------------------------------------
    def call(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params or {}}
        if session is not None:
            message["sessionId"] = session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        while True:
            reply = self._receive(TIMEOUT_S)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise CdpError(f"{method}: {reply['error']}")
                return reply["result"]

    def wait_event(self, method: str, session: str) -> dict:
        for event in self.events:
            if event.get("method") == method and event.get("sessionId") == session:
                return event
        while True:
            event = self._receive(TIMEOUT_S)
            if event.get("method") == method and event.get("sessionId") == session:
                return event

    def _receive(self, timeout: float) -> dict:
        deadline = time.monotonic() + timeout
        while b"\0" not in self._buffer:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not select.select([self._from_browser], [], [], remaining)[0]:
                raise CdpError(f"chromium did not answer within {timeout} s")
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                raise CdpError(f"chromium exited (code {self.proc.poll()})")
            self._buffer += chunk
        raw, self._buffer = self._buffer.split(b"\0", 1)
        message = json.loads(raw)
        if "method" in message:
            self.events.append(message)
        return message

    # -- pages ------------------------------------------------------------------------------------
    def open(self, path: Path) -> Page:
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        for domain in ("Runtime", "Log", "Page"):
            self.call(f"{domain}.enable", session=session)
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": WINDOW[0], "height": WINDOW[1], "deviceScaleFactor": 1, "mobile": False},
                  session=session)
        self.call("Page.navigate", {"url": Path(path).resolve().as_uri()}, session=session)
        self.wait_event("Page.loadEventFired", session)
        return Page(self, session, target)

    def close(self) -> None:
        """Close the browser and wait until every process of its session (renderers, GPU) is gone."""
        try:
            if self.proc.poll() is None:
                self.call("Browser.close")
            self.proc.wait(timeout=10)
        except (CdpError, OSError, subprocess.TimeoutExpired):
            self.proc.kill()
            self.proc.wait()
        finally:
            os.close(self._to_browser)
            os.close(self._from_browser)
        # The browser was started as a session (and process group) leader: its helpers share its id.
        deadline = time.monotonic() + 10.0
        while processes_in_session(self.proc.pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        if processes_in_session(self.proc.pid):
            os.killpg(self.proc.pid, signal.SIGKILL)
        shutil.rmtree(self._profile, ignore_errors=True)


class Page:
    def __init__(self, browser: HeadlessChromium, session: str, target: str):
        self.browser, self.session, self.target = browser, session, target

    def evaluate(self, expression: str):
        """The value of a JavaScript expression (awaited if it is a promise); JS errors raise."""
        result = self.browser.call("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                                        "awaitPromise": True}, session=self.session)
        if "exceptionDetails" in result:
            raise CdpError(f"{expression!r} raised {result['exceptionDetails']}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout: float = TIMEOUT_S):
        """Poll until the expression is truthy; return its value."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.1)
        raise CdpError(f"timed out waiting for {expression!r}")

    def screenshot(self) -> bytes:
        """The page as PNG bytes, after the next animation frame has been drawn."""
        self.evaluate("new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))")
        data = self.browser.call("Page.captureScreenshot", {"format": "png"}, session=self.session)["data"]
        return base64.b64decode(data)

    def problems(self) -> list[str]:
        """Uncaught exceptions, console.error/assert calls and error-level log entries so far."""
        found = []
        for event in self.browser.events:
            if event.get("sessionId") != self.session:
                continue
            method, params = event["method"], event.get("params", {})
            if method == "Runtime.exceptionThrown":
                details = params["exceptionDetails"]
                found.append(f"uncaught: {details.get('exception', {}).get('description', details.get('text'))}")
            elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
                found.append("console.error: " + " ".join(str(a.get("value", a.get("description")))
                                                          for a in params.get("args", [])))
            elif method == "Log.entryAdded" and params["entry"].get("level") == "error":
                found.append(f"log error: {params['entry'].get('text')} ({params['entry'].get('url', '')})")
        return found

    def close(self) -> None:
        self.browser.call("Target.closeTarget", {"targetId": self.target})


def make_demo_scene():
    """A fixed table, a blue box sliding along x with its two contacts (shown from t = 1 s) and a
    green bar turning half a turn about z, over 2 s."""
    import numpy as np
    import trimesh

    from graspplan.viz import PoseTrack, ReplayBody, ReplayScene, ReplayVisual, contact_visuals

    t = np.linspace(0.0, 2.0, 11)
    T_slide = np.tile(np.eye(4), (len(t), 1, 1))
    T_slide[:, 0, 3] = np.linspace(-0.3, 0.3, len(t))
    T_slide[:, 2, 3] = 0.05
    T_turn = np.array([trimesh.transformations.rotation_matrix(a, [0, 0, 1]) for a in np.linspace(0, np.pi, len(t))])
    T_turn[:, 1, 3] = 0.3
    T_turn[:, 2, 3] = 0.1
    table = ReplayBody("table", (ReplayVisual.from_mesh(trimesh.creation.box((1.0, 0.8, 0.02)),
                                                        rgba=(0.6, 0.45, 0.3, 1.0)),),
                       PoseTrack.fixed(trimesh.transformations.translation_matrix([0.0, 0.0, -0.01])))
    box = ReplayBody("box", (ReplayVisual.from_mesh(trimesh.creation.box((0.1, 0.1, 0.1)), rgba=(0.2, 0.4, 0.9, 1.0)),),
                     PoseTrack(t, T_slide))
    bar = ReplayBody("bar", (ReplayVisual.from_mesh(trimesh.creation.box((0.2, 0.05, 0.05)), rgba=(0.1, 0.8, 0.1, 1.0)),),
                     PoseTrack(t, T_turn))
    contacts = ReplayBody("contacts", contact_visuals([[0.05, 0, 0], [-0.05, 0, 0]], [[-1, 0, 0], [1, 0, 0]], 0.5),
                          PoseTrack(t, T_slide), visible_from=1.0)
    return ReplayScene((table, box, bar, contacts))
