"""tapcore accuracy: --replot rebuilds the verdict, table and files from a saved report;
--quick runs the CI-size report end to end."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tapcore import accuracy
from tapcore.accuracy import cli

ROOT = Path(__file__).resolve().parents[1]


def test_replot_rebuilds_the_committed_reports_text(tmp_path, capsys):
    assert cli.main(["--replot", str(accuracy.REPORT_DIR / "accuracy.json"), "--out",
                     str(tmp_path), "--no-plot"]) == 0
    out = capsys.readouterr().out
    assert "interactive preset: dt = 0.02 dt_stable" in out
    assert (tmp_path / "accuracy.txt").read_text() == \
        (accuracy.REPORT_DIR / "accuracy.txt").read_text()
    assert not (tmp_path / "accuracy.png").exists()


def test_help_tells_the_options_and_no_history():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-m", "tapcore.accuracy", "--help"], env=env,
                         capture_output=True, text=True, check=True).stdout
    assert "--quick" in out and "--replot" in out and "issue" not in out


@pytest.mark.slow
def test_quick_report_runs_end_to_end(tmp_path):
    assert cli.main(["--quick", "--out", str(tmp_path), "--no-plot"]) == 0
    rep = json.loads((tmp_path / "accuracy.json").read_text())
    assert rep["settings"]["name"] == "quick" and len(rep["dem"]) == 4
    assert "interactive preset" in rep["verdict"]
