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


@pytest.mark.parametrize("content,fragment", [
    (None, "no such file"), ("{not json", "not JSON"), ("[1]", "not a tapcore accuracy report"),
    (ROOT / "assets" / "paper" / "paper.json", "not a tapcore accuracy report"),
    (json.dumps({"settings": {}, "dem": [{}], "reduced": []}), "its runs are not"),
])
def test_replot_of_a_missing_or_foreign_file_says_what_it_expected(tmp_path, capsys, content,
                                                                   fragment):
    path = content if isinstance(content, Path) else tmp_path / "report.json"
    if isinstance(content, str):
        path.write_text(content)
    assert cli.main(["--replot", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "tapcore accuracy: error: " in err
    assert not (tmp_path / "out").exists()


def test_an_output_path_that_is_a_file_is_refused(tmp_path, capsys):
    (tmp_path / "out").write_text("")
    assert cli.main(["--replot", str(accuracy.REPORT_DIR / "accuracy.json"), "--out",
                     str(tmp_path / "out")]) == 2
    assert "a file is there" in capsys.readouterr().err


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
