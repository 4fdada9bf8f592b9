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


#: What a failed browser test's report adds about the page: the status line, the messages
#: shown, and each named data source's length (a panel that got no data is 0).
PAGE_STATE = """() => {
    if (!window.Bokeh || !Bokeh.documents.length) return "no Bokeh document";
    const out = [`at ${location.search}`];
    for (const m of Bokeh.documents[0].all_models) {
        if (m.name && m.data) out.push(`${m.name}: ${Object.values(m.data)[0]?.length ?? 0}`);
        else if (m.name === "run-status") out.push(`run-status: ${m.text}`);
        const shown = (m.css_classes || []).some(c => /app-message|panel-problem/.test(c));
        if (shown && m.text) out.push(`message: ${m.text}`);
    }
    return out.sort().join("\\n");
}"""


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    server = item.funcargs.get("app_server")
    item.log_start = len(server[1].log_lines) if server else 0
    return (yield)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    """A failed test that used the served explorer reports the server's log during the test
    and what its page held, so that a failure seen once (on a loaded machine) says why."""
    report = yield
    server = item.funcargs.get("app_server") if report.when == "call" else None
    if server is not None and report.failed:
        lines = server[1].log_lines[getattr(item, "log_start", 0):]
        report.sections.append(("explorer log during the test", "".join(lines[-300:])))
        page = item.funcargs.get("page")
        if page is not None:
            try:
                report.sections.append(("the page held", page.evaluate(PAGE_STATE)))
            except Exception as exc:  # noqa: BLE001 -- a closed or crashed page
                report.sections.append(("the page held", f"unreadable: {exc}"))
    return report
