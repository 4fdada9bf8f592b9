"""tapcore.accuracy.plot: the shipped report's figure is drawn."""

from tapcore.accuracy.lookup import load_report
from tapcore.accuracy.plot import plot


def test_the_shipped_report_plots_to_a_png(tmp_path):
    path = tmp_path / "accuracy.png"
    plot(load_report(), path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 20_000
