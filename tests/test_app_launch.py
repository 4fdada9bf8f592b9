"""The launcher (``tapcolumn-explorer``): localhost unless ``--lan``, limits checked before the
server starts and passed to it, and it serves from any directory."""

from __future__ import annotations

import sys

import psutil
import pytest

from app.launch import EXPLORER, serve_command, serve_env
from app.testing import free_port, start_server, stop_server, wait_for_http

MODEL = "Bokeh.documents[0].get_model_by_name"
FIRST_TAP = (f"() => window.Bokeh && Bokeh.documents.length > 0 && {MODEL}('column-lines') && "
             f"{MODEL}('column-lines').data.t.length > 0")

#: The text of an element, into its shadow roots (Bokeh renders widgets inside them).
DEEP_TEXT = """e => { const walk = n => (n.shadowRoot ? walk(n.shadowRoot) : "") +
    [...n.childNodes].map(c => c.nodeType === 3 ? c.textContent :
                          c.nodeName === "STYLE" ? "" : walk(c)).join("");
    return walk(e) }"""


def test_the_command_binds_localhost_unless_told_and_checks_the_limits():
    cmd = serve_command([])
    assert "0.0.0.0" not in cmd and cmd[cmd.index("--address") + 1] == "127.0.0.1"
    assert str(EXPLORER) in cmd and EXPLORER.is_file()  # an absolute path: any directory
    lan = serve_command(["--lan", "192.168.1.20", "--port", "5100"])
    assert lan[lan.index("--address") + 1] == "0.0.0.0" and "192.168.1.20:5100" in lan
    with pytest.raises(SystemExit):
        serve_command(["--lan", "127.0.0.1"])
    with pytest.raises(ValueError, match="--max-taps = 0"):
        serve_command(["--max-taps", "0"])
    assert serve_command(["--max-taps", "7"])[-2:] == ["--args", "--max-taps=7"]
    assert serve_command(["--stats"])[-2:] == ["--plugins", "app.stats"]
    assert serve_env(["--workers", "3"])["TAPCOLUMN_WORKERS"] == "3"


def listening_addresses(pid: int, port: int) -> set[str]:
    """Local addresses on which process ``pid`` listens at ``port``."""
    return {c.laddr.ip for c in psutil.Process(pid).net_connections(kind="inet")
            if c.status == psutil.CONN_LISTEN and c.laddr.port == port}


@pytest.mark.browser
def test_the_launcher_listens_on_localhost_and_passes_the_limits(browser, tmp_path):
    port = free_port()
    cmd = [sys.executable, "-m", "app.launch", "--port", str(port), "--stats",
           "--max-sphere-taps", "100"]
    proc = start_server(port, cmd=cmd, cwd=tmp_path)  # not the checkout: any directory
    try:
        wait_for_http(f"http://127.0.0.1:{port}/tapcolumn-stats", proc)
        assert listening_addresses(proc.pid, port) == {"127.0.0.1"}  # nothing else
        context = browser.new_context(viewport={"width": 1300, "height": 900})
        page = context.new_page()
        page.goto(f"http://localhost:{port}/explorer?scene=Fig.+1&N=5&taps=2", timeout=120000)
        try:
            page.wait_for_function(FIRST_TAP, polling=100, timeout=120000)
            alert = page.locator(".app-message")
            assert not alert.is_visible()
            handle = page.locator(".slider-taps .noUi-handle").first
            handle.focus()
            for _ in range(19):  # 5 spheres x 21 taps is over the budget of 100
                handle.press("ArrowRight")
            alert.wait_for(state="visible", timeout=60000)
            assert "budget of 100" in alert.evaluate(DEEP_TEXT)
        finally:
            context.close()
    finally:
        stop_server(proc)
