"""Browser fixtures: Debian's chromium through pytest-playwright, and a served explorer
(``app.testing``: the server is a ``panel serve`` subprocess, stopped by its PID at the end)."""

from __future__ import annotations

import pytest

from app.testing import CHROMIUM, CHROMIUM_ARGS, free_port, start_server, stop_server, wait_for_http


@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args):
    return {**browser_type_launch_args, "executable_path": CHROMIUM, "args": CHROMIUM_ARGS}


@pytest.fixture(scope="session")
def app_server():
    """The explorer's base URL and its process (for CPU checks)."""
    port = free_port()
    proc = start_server(port)
    url = f"http://127.0.0.1:{port}/explorer"
    try:
        wait_for_http(url, proc)
        yield url, proc
    finally:
        log = stop_server(proc)
        if "Traceback" in log:
            print(log[-5000:])
