"""Test-only helpers for the viewer tests: DWA samples of a finished episode, and a minimal
Chrome DevTools Protocol client for headless Chromium.

``dwa_samples`` re-evaluates the DWA at every logged step (the episode loop does not record its
samples yet): the robot's logged pose and previous command, the obstacles' logged positions with
velocities from consecutive positions, and the logged weights to pick the best sample. The result
is what the DWA considered at that pose, for drawing; it is not claimed to reproduce the episode's
choice bit for bit (the loop's perception and stall recovery are not replayed).

``Chromium`` talks CDP over ``--remote-debugging-pipe`` (file descriptors 3 and 4, messages ended
by NUL), so it needs nothing beyond the standard library and Debian's ``chromium``.
"""

from __future__ import annotations

import base64
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from homenav.local.dwa import best_index
from homenav.local.robot import RobotState
from homenav.local.types import ObstacleSnapshot, Weights
from homenav.plotting.viewer import StepSamples
from homenav.sim.pieces import build_dwa


def dwa_samples(result, every: int = 1) -> list[StepSamples]:
    """One :class:`StepSamples` per step of ``result`` (steps not a multiple of ``every`` get none)."""
    s = result.scenario
    grid = s.load_grid()
    dwa = build_dwa({"sensing_range_m": s.sensing_range_m, **s.effective_dwa_params(),
                     "keep_trajectories": True}, s.robot)
    log = result.log
    dt = s.robot.dt_s
    obs = result.obstacle_xy_m
    out = []
    for k in range(len(log)):
        if k % every:
            out.append(StepSamples(np.zeros((0, dwa.n_steps, 2)), -1))
            continue
        v0 = float(log.v_mps[k - 1]) if k else 0.0
        w0 = float(log.omega_radps[k - 1]) if k else 0.0
        state = RobotState(float(log.x_m[k]), float(log.y_m[k]), float(log.theta_rad[k]), v0, w0)
        vel = (obs[k + 1] - obs[k]) / dt
        snap = ObstacleSnapshot(obs[k].copy(), vel, np.asarray(result.obstacle_radii_m, dtype=float))
        ev = dwa.evaluate(dwa.context(state, (float(log.waypoint_x_m[k]), float(log.waypoint_y_m[k])), grid,
                                      snap))
        w = Weights.normalised(float(log.alpha[k]), float(log.beta[k]), float(log.gamma[k]))
        out.append(StepSamples(ev.trajectories[:, :, :2].copy(), best_index(ev, w), ev.admissible.copy()))
    return out


# --------------------------------------------------------------------------- headless Chromium
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--hide-scrollbars", "--force-device-scale-factor=1", "--mute-audio")


def find_chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        exe = shutil.which(name)
        if exe:
            return exe
    return None


class CDPError(RuntimeError):
    pass


def _above(fd: int, low: int) -> int:
    """``fd`` moved to a descriptor number >= ``low`` (the old one closed)."""
    import fcntl

    new = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, low)
    os.close(fd)
    return new


class Chromium:
    """Headless Chromium with one page, driven over the DevTools pipe."""

    def __init__(self, exe: str, width: int = 1280, height: int = 900, timeout_s: float = 30.0):
        self.timeout_s = timeout_s
        self._profile = tempfile.mkdtemp(prefix="homenav-chromium-")
        cmd_r, self._cmd_w = os.pipe()
        self._res_r, res_w = os.pipe()
        cmd_r, res_w = _above(cmd_r, 10), _above(res_w, 10)  # never 3 or 4 themselves
        args = [*CHROMIUM_FLAGS, f"--user-data-dir={self._profile}", f"--window-size={width},{height}",
                "--remote-debugging-pipe", "about:blank"]
        # Chromium reads commands on fd 3 and answers on fd 4: bash puts the pipe ends there (dash
        # takes single-digit descriptors only)
        wrap = f'exec "$0" "$@" 3<&{cmd_r} 4>&{res_w} {cmd_r}<&- {res_w}>&-'
        self.proc = subprocess.Popen(
            [shutil.which("bash") or "/bin/bash", "-c", wrap, exe, *args], stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, pass_fds=(cmd_r, res_w))
        os.close(cmd_r)
        os.close(res_w)
        self._buf = b""
        self._id = 0
        self.events: list[dict] = []
        target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = self.call("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        self.call("Page.enable", session=True)
        self.call("Runtime.enable", session=True)
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}, session=True)

    def _read_message(self, deadline: float) -> dict:
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise CDPError("timed out waiting for Chromium")
            ready, _, _ = select.select([self._res_r], [], [], left)
            if ready:
                chunk = os.read(self._res_r, 1 << 20)
                if not chunk:
                    raise CDPError("Chromium closed the DevTools pipe")
                self._buf += chunk
        msg, _, self._buf = self._buf.partition(b"\0")
        return json.loads(msg)

    def call(self, method: str, params: dict | None = None, session: bool = False) -> dict:
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = self.session
        os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + self.timeout_s
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise CDPError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_event(self, method: str, timeout_s: float | None = None) -> dict:
        for i, ev in enumerate(self.events):
            if ev.get("method") == method:
                return self.events.pop(i)
        deadline = time.monotonic() + (timeout_s or self.timeout_s)
        while True:
            ev = self._read_message(deadline)
            if ev.get("method") == method:
                return ev
            self.events.append(ev)

    def open(self, path: Path) -> None:
        self.events.clear()
        self.call("Page.navigate", {"url": Path(path).resolve().as_uri()}, session=True)
        self.wait_event("Page.loadEventFired")

    def eval(self, expression: str, await_promise: bool = False):
        r = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True,
                                           "awaitPromise": await_promise}, session=True)
        if "exceptionDetails" in r:
            raise CDPError(f"JavaScript error in {expression[:80]!r}: {r['exceptionDetails']}")
        return r["result"].get("value")

    def wait_for(self, expression: str, timeout_s: float = 10.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            v = self.eval(expression)
            if v:
                return v
            time.sleep(0.02)
        raise CDPError(f"timed out waiting for {expression!r}")

    def screenshot(self, path: Path, whole_page: bool = True) -> Path:
        data = self.call("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": whole_page},
                         session=True)["data"]
        Path(path).write_bytes(base64.b64decode(data))
        return Path(path)

    def close(self) -> None:
        try:
            self.call("Browser.close")
        except (CDPError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for fd in (self._cmd_w, self._res_r):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self._profile, ignore_errors=True)
