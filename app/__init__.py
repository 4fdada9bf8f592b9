"""The tapcolumn explorer (Panel) on top of ``tapcore``.

Its modules are rooms, each importing only rooms below it (``tests/test_app_rooms.py``):

1. ``limits``: the server's run limits, a value handed to each session.
2. ``workers``: the compute pool, its fair slots, each session's job runner.
3. ``models``: the app's one door into tapcore's models.
4. ``events``: what runs tell views (typed events) and the outbox that delivers them.
5. ``scenes``: the classroom scenes (data).
6. ``state``: one session's controls (``param``, no Panel).
7. ``urlstate``: the controls as URL parameters and back.
8. ``diagrams``: the impact map's orbit and the orbit diagram.
9. ``runs``: a session's runs and what they produced.
10. ``session``: one session's parts, wired.
11. ``export``: the CSV and HTML downloads.
12. ``stats``: the ``/tapcolumn-stats`` route.
13. ``testing``: helpers for tests and benchmarks that serve the explorer.
14. the views (``plotting`` and ``*_view``; ``status_view``: the status line and the panels'
    failure messages), then ``explorer`` (the page), then ``launch``.
"""

from pathlib import Path

from tapcore import assets

#: The page's own files (style, icon), installed with the package.
STATIC = Path(__file__).resolve().parent / "assets"
#: The project's shipped data (the atlas stores, the reports): ``tapcore.assets``.
ASSETS = assets.ROOT
