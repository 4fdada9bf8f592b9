"""``tapcore accuracy``: run the work-precision report, or rebuild its verdict, table and plot
from a saved one (``--replot``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..cli import output_dir, read_report
from .lookup import REPORT_DIR

#: What ``--replot`` reads: the report's JSON, with these keys and types.
REPORT_KEYS = {"settings": dict, "dem": list, "reduced": list}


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


def load_report(path: Path) -> dict:
    """A report written by ``tapcore accuracy``; ``ValueError`` saying what was expected."""
    want = (f"expected a `tapcore accuracy` report: a JSON object with {list(REPORT_KEYS)} "
            "(e.g. assets/accuracy/accuracy.json)")
    report = read_report(path, want)
    if not isinstance(report, dict) or not all(isinstance(report.get(k), kind)
                                               for k, kind in REPORT_KEYS.items()):
        raise ValueError(f"{path}: not a tapcore accuracy report; {want}")
    return report


def rejudge(report: dict) -> dict:
    """The presets, speed-up and verdict of a stored report derived again from its runs;
    ``ValueError`` if its runs are not what ``tapcore accuracy`` writes."""
    from .report import choose_presets, exact_speedup, verdict

    try:
        report["presets"] = choose_presets(report)
        report["exact_speedup"] = exact_speedup(report)
        report["verdict"] = verdict(report)
    except (KeyError, TypeError, AttributeError, IndexError) as err:
        raise ValueError(f"its runs are not a `tapcore accuracy` report's "
                         f"({type(err).__name__}: {err})") from err
    return report


def main(argv=None, prog="tapcore accuracy") -> int:
    args = parser(prog).parse_args(argv)
    from .report import build_report, table, write_report
    from .studies import FULL, QUICK

    s = QUICK if args.quick else FULL
    out = args.out or (Path("accuracy-quick") if args.quick else REPORT_DIR)
    try:
        output_dir(out)
        if args.replot:
            report = rejudge(load_report(args.replot))
        else:
            report = build_report(s, log=lambda m: print(m, file=sys.stderr, flush=True))
    except ValueError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 2
    print(table(report))
    print()
    print(report["verdict"])
    for path in write_report(report, out, with_plot=not args.no_plot):
        print(f"wrote {path}", file=sys.stderr)
    return 0
