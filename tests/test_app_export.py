"""The CSV download holds the run."""

from __future__ import annotations

import numpy as np

from app.export import run_csv
from app.session import Session


def csv_table(session) -> tuple[list[str], list[str], np.ndarray]:
    text = run_csv(session).splitlines()
    rows = np.array([[float(x) for x in line.split(",")] for line in text[2:]])
    return text[0], text[1].split(","), rows


def test_csv_holds_the_run():
    s = Session(scene="Fig. 1", taps=2, N=5)
    s.start()
    assert s.wait_idle(120)
    comment, header, rows = csv_table(s)
    assert comment.startswith("# tapcolumn Fig. 1:") and "N=5" in comment
    assert header == ["tap", "t_s", "floor_over_d", "ybar_over_d"] + [
        f"y{i}_over_d" for i in range(1, 6)]
    col = dict(zip(header, rows.T))
    dem, p = s.record.dem_series(), s.state.column_params()
    np.testing.assert_allclose(col["t_s"], dem["t"], rtol=1e-8)  # every sample recorded
    # the tap index: each sample within its tap [kT, (k + 1)T]
    assert set(col["tap"]) == {0, 1}
    assert np.all(col["tap"] * p.T <= col["t_s"] + 1e-8)  # (9 digits in the file)
    assert np.all(col["t_s"] <= (col["tap"] + 1) * p.T + 1e-8)
    # the floor: a half-sine of amplitude a at each tap start, 0 in the rest (eq. 1)
    u = col["t_s"] - col["tap"] * p.T
    pulse = u <= p.pulse_duration
    np.testing.assert_allclose(col["floor_over_d"][pulse],
                               p.a_over_d * np.sin(p.omega * u[pulse]), atol=1e-6)
    assert np.all(np.abs(col["floor_over_d"][~pulse]) < 1e-6)
    # the mass centre column is the mean of the sphere columns (over d)
    spheres = np.column_stack([col[f"y{i}_over_d"] for i in range(1, 6)])
    np.testing.assert_allclose(col["ybar_over_d"], spheres.mean(axis=1), rtol=1e-6)
    s.close()


def test_csv_carries_the_model_curves_the_overlay_shows():
    s = Session(scene="Explore", taps=2, N=5)
    s.start()
    assert s.wait_idle(180)
    _, header, rows = csv_table(s)
    col = dict(zip(header, rows.T))
    p = s.state.column_params()
    for kind, name in (("reduced", "reduced_z_over_d"), ("hard_ball", "hard_ball_over_d")):
        r = s.record.light[kind]
        np.testing.assert_allclose(col[name], np.interp(col["t_s"], r.t, r.ybar) / p.d,
                                   rtol=1e-7)
    np.testing.assert_allclose(col["N_y1_over_d"], p.N * col["y1_over_d"], rtol=1e-7)
    s.close()


def test_a_map_scene_exports_the_orbit():
    s = Session(scene="Period-doubling route")
    s.start()
    assert s.wait_idle(120)
    lines = run_csv(s).splitlines()
    assert lines[1] == "theta,v" and len(lines) - 2 == len(s.diagrams.map_data.v)
    s.close()
