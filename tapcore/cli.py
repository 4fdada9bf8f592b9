"""The ``tapcore`` console script: a dispatcher to subcommands, each in its own module.

A subcommand module provides ``main(argv, prog) -> int``; it is imported only when its command
runs, so ``tapcore --help`` stays fast and one command's dependencies do not load for another.
To add one, add a line to ``COMMANDS``.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

#: name -> (module with ``main(argv, prog)``, one-line help)
COMMANDS = {
    "sweep": ("tapcore.sweep.cli", "run a parameter sweep on Dask into a resumable Zarr store"),
    "accuracy": ("tapcore.accuracy.cli",
                 "work-precision report: error against run time of the stepped models"),
    "paper": ("tapcore.paper.report", "the paper's claims C1-C8 tested on the DEM, with verdicts"),
    "compile": ("tapcore.precompile",
                "compile every numba kernel into the cache, once per machine (70-85 s on 2 cores)"),
}


def positive_int(text: str) -> int:
    """An argparse ``type``: a whole number of at least 1 (a count of workers or threads)."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number of at least 1")
    return value


def output_dir(path: Path) -> Path:
    """``path`` if a report can be written there (a directory, or nothing yet), checked before
    any work; else ``ValueError``."""
    if path.exists() and not path.is_dir():
        raise ValueError(f"--out {path}: a file is there; give a directory for the report")
    return path


def read_report(path, want: str):
    """The JSON a ``--replot`` reads, or ``ValueError`` saying ``want`` (what was expected) when
    ``path`` is missing or not JSON."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file; {want}")
    try:
        return json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: not JSON ({err}); {want}") from err


def usage() -> str:
    lines = ["usage: tapcore COMMAND [ARGS...]", "", "commands:"]
    lines += [f"  {name:<10} {help_}" for name, (_, help_) in COMMANDS.items()]
    lines += ["", "`tapcore COMMAND --help` for a command's arguments."]
    return "\n".join(lines)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(usage())
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name not in COMMANDS:
        print(f"tapcore: unknown command {name!r}\n\n{usage()}", file=sys.stderr)
        return 2
    module = importlib.import_module(COMMANDS[name][0])
    return module.main(rest, prog=f"tapcore {name}")


if __name__ == "__main__":
    sys.exit(main())
