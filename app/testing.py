"""Serving the explorer for tests and benchmarks: a ``panel serve`` subprocess on localhost,
stopped by its PID, and Debian's chromium for Playwright (``playwright install`` cannot
download browsers here)."""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

import psutil

#: The folder holding ``app/`` (a checkout's root): the server runs there.
ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = os.environ.get("TAPCOLUMN_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
#: Run the server under ``setpriv --pdeathsig KILL`` (util-linux) where there is one: it dies
#: with its parent. A server whose parent was killed (a timed-out script) otherwise ignores
#: SIGTERM: its shutdown log line goes to a pipe with no reader, and the handler dies there.
DIE_WITH_PARENT = ["setpriv", "--pdeathsig", "KILL"] if shutil.which("setpriv") else []


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(cond, timeout=10.0, step=0.02) -> bool:
    """Poll ``cond`` until it is true (``True``) or ``timeout`` seconds pass (``False``)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(step)
    return False


def wait_for_http(url: str, proc, timeout=60.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"panel serve exited with {proc.returncode}")
        try:
            with urllib.request.urlopen(url, timeout=30):  # a session takes seconds under load
                return
        except OSError:
            time.sleep(0.2)
    raise RuntimeError(f"panel serve did not answer at {url} within {timeout} s")


def start_server(port: int, extra=(), cmd=None, cwd=ROOT):
    """``panel serve app/explorer.py`` on localhost (or ``cmd``); closed sessions are reaped
    within ~6 s. Its output is read as it comes and returned by ``stop_server``.

    The unused-session lifetime must exceed the page's load time: a session reaped before its
    websocket connects is rebuilt without the page's resource settings.
    """
    if cmd is None:
        cmd = [sys.executable, "-m", "panel", "serve", "app/explorer.py", "--port", str(port),
               "--address", "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}",
               "--check-unused-sessions", "1000", "--unused-session-lifetime", "5000", *extra]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        filter(None, [str(ROOT), os.environ.get("PYTHONPATH")]))}
    proc = subprocess.Popen([*DIE_WITH_PARENT, *cmd], cwd=cwd, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    _drain(proc)
    return proc


def _drain(proc) -> None:
    """Read the server's output as it comes into ``proc.log_lines``: the pipe holds 64 kB, and
    a server whose log fills it (Bokeh warns once per message to a closed tab) blocks in
    ``write``, hanging."""
    proc.log_lines = lines = []

    def pump():
        for line in iter(proc.stdout.readline, b""):
            lines.append(line.decode(errors="replace"))

    proc.log_pump = threading.Thread(target=pump, daemon=True)
    proc.log_pump.start()


def stop_server(proc) -> str:
    """Stop the server (its process group: only what we started); its whole output."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(10)
    proc.log_pump.join(10)
    return "".join(proc.log_lines)


def screenshot(page, tmp_path_factory, name: str) -> Path:
    """A full-page screenshot of ``page`` (into ``TAPCOLUMN_SCREENSHOTS`` if set, to be looked at),
    checked to hold more than a blank page."""
    out = Path(os.environ.get("TAPCOLUMN_SCREENSHOTS") or tmp_path_factory.mktemp("scenes"))
    out.mkdir(parents=True, exist_ok=True)
    time.sleep(1.0)  # let the canvas paint
    path = out / f"{name}.png"
    page.screenshot(path=str(path), full_page=True)
    assert path.stat().st_size > 20_000
    return path


def cpu_seconds(pid: int) -> float:
    """User plus system CPU seconds of process ``pid`` so far."""
    times = psutil.Process(pid).cpu_times()
    return times.user + times.system
