"""``tapcore accuracy``: run the work-precision report, or rebuild its verdict, table and plot
from a saved one (``--replot``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .lookup import REPORT_DIR


def parser(prog="tapcore accuracy") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description="Work-precision report: error against "
                                "run time for the DEM and the reduced model.")
    p.add_argument("--quick", action="store_true",
                   help="CI-size run (N = 5, seconds) instead of the full report (minutes)")
    p.add_argument("--out", type=Path, default=None,
                   help="output directory (default: assets/accuracy for the full report, "
                        "./accuracy-quick for --quick)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG")
    p.add_argument("--replot", type=Path, metavar="JSON",
                   help="no simulation: rebuild presets, verdict, table and plot from a report")
    return p


def main(argv=None, prog="tapcore accuracy") -> int:
    args = parser(prog).parse_args(argv)
    from .report import build_report, choose_presets, exact_speedup, table, verdict, write_report
    from .studies import FULL, QUICK

    s = QUICK if args.quick else FULL
    out = args.out or (Path("accuracy-quick") if args.quick else REPORT_DIR)
    if args.replot:
        report = json.loads(args.replot.read_text())
        report["presets"] = choose_presets(report)
        report["exact_speedup"] = exact_speedup(report)
        report["verdict"] = verdict(report)
    else:
        report = build_report(s, log=lambda m: print(m, file=sys.stderr, flush=True))
    print(table(report))
    print()
    print(report["verdict"])
    for path in write_report(report, out, with_plot=not args.no_plot):
        print(f"wrote {path}", file=sys.stderr)
    return 0
