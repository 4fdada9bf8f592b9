"""The CSV download holds the run."""

from __future__ import annotations

import numpy as np

from app.export import run_csv
from app.session import Session


def test_csv_holds_the_run():
    s = Session(scene="Fig. 1", taps=2, N=5)
    s.start()
    assert s.wait_idle(120)
    text = run_csv(s).splitlines()
    assert text[0].startswith("# tapcolumn Fig. 1:") and "N=5" in text[0]
    header = text[1].split(",")
    assert header == ["t_s", "ybar_over_d"] + [f"y{i}_over_d" for i in range(1, 6)]
    rows = np.array([[float(x) for x in line.split(",")] for line in text[2:]])
    dem = s.record.dem_series()
    np.testing.assert_allclose(rows[:, 0], dem["t"], rtol=1e-8)
    # the mass centre column is the mean of the sphere columns (over d)
    np.testing.assert_allclose(rows[:, 1], rows[:, 2:].mean(axis=1), rtol=1e-6)
    s.close()


def test_a_map_scene_exports_the_orbit():
    s = Session(scene="Period-doubling route")
    s.start()
    assert s.wait_idle(120)
    lines = run_csv(s).splitlines()
    assert lines[1] == "theta,v" and len(lines) - 2 == len(s.diagrams.map_data.v)
    s.close()
