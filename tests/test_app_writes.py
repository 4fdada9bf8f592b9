"""Panel's websocket write queue (``app.writes``): a message queued while the socket is still
writing the previous one is written, also when the writing task finishes before the new task
starts (the order that left the period-doubling scene's diagram unsent in the served app)."""

from __future__ import annotations

import asyncio
import threading

import pytest
from bokeh.document import Document
from panel.io import document as pdoc
from tornado.websocket import WebSocketClosedError

from app import writes


class Socket:
    """A page's socket as Panel's extra handlers see it: each write is a future we resolve."""

    def __init__(self):
        self.written, self.pending = [], []

    def write(self, conn, events=None, msg=None):
        self.written.append(msg)
        future = asyncio.get_running_loop().create_future()
        self.pending.append(future)
        return [future]


class Connection:
    def __init__(self, socket):
        self._socket = socket
        self.protocol = self

    def create(self, kind, events):
        return (kind, tuple(events))


def _queued_while_writing(doc, conn, socket) -> list:
    """The first message is being written; its write completes; then a second message is
    queued, as ``schedule_write_events`` does, before the new writing task has started."""

    async def scenario():
        pdoc.schedule_write_events(doc, [conn], ["first"])
        while not socket.pending:
            await asyncio.sleep(0)
        socket.pending[0].set_result(None)  # the first task resumes before the second starts
        pdoc.schedule_write_events(doc, [conn], ["second"])
        for _ in range(50):
            await asyncio.sleep(0)
            for future in socket.pending:
                if not future.done():
                    future.set_result(None)
        return [msg[1][0] for msg in socket.written]

    return _in_a_fresh_loop(scenario)


def _in_a_fresh_loop(coroutine):
    """``asyncio.run(coroutine())`` in a thread of its own: this thread may run a loop already
    (Playwright's sync API keeps one here once a browser test has run)."""
    out = {}

    def run():
        try:
            out["value"] = asyncio.run(coroutine())
        except BaseException as exc:  # noqa: BLE001 -- raised again in the test's thread
            out["error"] = exc

    thread = threading.Thread(target=run)
    thread.start()
    thread.join(30)
    if "error" in out:
        raise out["error"]
    return out["value"]


@pytest.fixture
def queue():
    socket = Socket()
    pdoc.extra_socket_handlers[Socket] = socket.write
    doc = Document()
    yield doc, Connection(socket), socket
    del pdoc.extra_socket_handlers[Socket]
    for queue in (pdoc._WRITE_MSGS, pdoc._WRITE_BLOCK, pdoc._WRITE_FUTURES):
        queue.pop(doc, None)


def test_a_message_queued_as_the_last_write_ends_is_written(queue, monkeypatch):
    monkeypatch.setattr(pdoc, "_dispatch_msgs", pdoc._dispatch_msgs)  # undone after the test
    writes.repair()
    assert _queued_while_writing(*queue) == ["first", "second"]
    assert not pdoc._WRITE_MSGS.get(queue[0])


def test_a_page_closed_while_written_ends_the_writing_task_quietly(queue):
    writes.repair()
    doc, conn, _ = queue

    def closed(conn, events=None, msg=None):
        raise WebSocketClosedError()

    pdoc.extra_socket_handlers[Socket] = closed
    pdoc._WRITE_BLOCK[doc] = True
    pdoc._WRITE_MSGS[doc] = {conn: [("PATCH-DOC", ("lost",))]}
    assert _in_a_fresh_loop(lambda: pdoc._dispatch_msgs(doc)) is None


def test_repair_wraps_once():
    writes.repair()
    wrapped = pdoc._dispatch_msgs
    writes.repair()
    assert pdoc._dispatch_msgs is wrapped and wrapped.repaired


def test_a_panel_without_the_internals_is_left_alone_with_a_warning(monkeypatch, caplog):
    monkeypatch.delattr(pdoc, "_WRITE_BLOCK")
    before = pdoc._dispatch_msgs
    with caplog.at_level("WARNING", logger="app.writes"):
        assert writes.repair() is False
    assert pdoc._dispatch_msgs is before
    assert "no panel.io.document._WRITE_BLOCK" in caplog.text
