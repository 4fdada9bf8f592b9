"""tapcore.paper: the paper's claims C1-C8 tested on this DEM (``tapcore paper``).

``plan`` (settings, the paper's points, merged run requests), ``runs`` (running them on a
thread pool, with progress), ``claims`` (what each claim runs and measures), ``measures``,
``verdicts`` (evidence -> verdict), ``page`` and ``figures`` (the Markdown page and PNGs, from
the JSON alone) and ``report`` (the command).
"""

from .report import build_report, load_report, main

__all__ = ["build_report", "load_report", "main"]
