"""Panel's queue of websocket writes, with one race closed: no page message is left unsent.

A document change made while the page's socket is still writing the previous message is
serialised at once and queued (``panel.io.document.schedule_write_events``: ``_WRITE_MSGS``,
flagged by ``_WRITE_BLOCK``), and a task, ``_dispatch_msgs``, is scheduled to write it.  The
task that is writing the previous message clears the flag when it has nothing left of its own.
If it does so before the new task starts, Panel 1.9's ``_dispatch_msgs`` sees no flag and
returns: the queued message waits for the page's next change, and when a run's last results
were in it (the end of a run), for ever.  Measured in the served explorer on a loaded machine:
one page in ten to thirty of the period-doubling scene kept its diagram and status line empty,
with one message in ``_WRITE_MSGS`` and no flag (``tests/test_app_writes.py`` builds that order).

``repair()`` wraps ``_dispatch_msgs`` so that messages still queued for a document are written
(the flag is set again first), whichever task comes first.  A page closed while its messages are
written ends the task quietly (Panel's own task would die with ``WebSocketClosedError``, an
exception nobody retrieves).  These are Panel internals: a Panel without them is left as it is,
with a warning, and the app runs unrepaired.
"""

from __future__ import annotations

import logging

import panel
from panel.io import document as _document
from tornado.iostream import StreamClosedError
from tornado.websocket import WebSocketClosedError

log = logging.getLogger(__name__)


#: The internals of ``panel.io.document`` that ``repair`` relies on.
INTERNALS = ("_dispatch_msgs", "_WRITE_MSGS", "_WRITE_BLOCK")


def repair() -> bool:
    """Wrap Panel's ``_dispatch_msgs`` (once per process); False, with a warning, if this Panel
    lacks the internals the wrapper needs."""
    missing = [name for name in INTERNALS if not hasattr(_document, name)]
    if missing:
        log.warning("panel %s has no panel.io.document.%s: its websocket writes are not "
                    "repaired (app/writes.py)", getattr(panel, "__version__", "?"),
                    ", ".join(missing))
        return False
    original = _document._dispatch_msgs
    if getattr(original, "repaired", False):
        return True

    async def dispatch_msgs(doc):
        if _document._WRITE_MSGS.get(doc) and doc not in _document._WRITE_BLOCK:
            _document._WRITE_BLOCK[doc] = True  # queued after the last writer cleared the flag
        try:
            await original(doc)
        except (WebSocketClosedError, StreamClosedError):
            log.debug("a page closed while its messages were written")

    dispatch_msgs.repaired = True
    _document._dispatch_msgs = dispatch_msgs
    return True
