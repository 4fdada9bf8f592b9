"""tapcore.sweep: a Dask sweep equals the points run directly, resumes without recomputing, and
refuses bad grids before any work is scheduled.

The cluster is a 2-worker LocalCluster of threads (processes=False): it starts in well under a
second and shares this process's compiled numba kernels, and the scheduling, batching and store
paths under test are the same as with worker processes.  Grids use the impact map (fast) and a
tiny DEM (the stepped path, its stats and ``ybar/d``).
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import xarray as xr

distributed = pytest.importorskip("distributed")

from tapcore import ColumnParams, models
from tapcore.analysis import classify_taps
from tapcore.analysis.lyapunov import benettin
from tapcore.impact_map import impact_map_lyapunov, impact_map_orbit
from tapcore.sweep import GridSpec, open_atlas, point_setup, regime_slice, run_sweep
from tapcore.sweep import cli as sweep_cli
from tapcore.sweep.points import FAILED, REGIME_CODES

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

MAP_GRID = {"model": "map", "axes": {"a_over_d": [0.1, 0.5, 1.0], "f": [5.0, 10.0, 15.0]},
            "taps": 64, "transient": 200, "batch_size": 2}


@pytest.fixture(scope="module")
def client():
    with (distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                   dashboard_address=None) as cluster,
          distributed.Client(cluster) as cl):
        yield cl


def _data(ds):
    """Every stored variable and attribute except the timings and the creation time."""
    ds = ds.drop_vars(["wall_s", "cpu_s"]).load()
    ds.attrs.pop("created")
    return ds


# -- a cluster run equals the points run directly ---------------------------------------------
def test_map_sweep_on_two_workers_equals_direct_runs(client, tmp_path):
    spec = GridSpec(**MAP_GRID)
    report = run_sweep(spec, tmp_path / "a.zarr", client=client, progress=False)
    assert sorted(report.computed) == list(range(5)) and report.skipped == 0
    ds = open_atlas(tmp_path / "a.zarr")
    assert ds.completed.all()
    for a in MAP_GRID["axes"]["a_over_d"]:
        for f in MAP_GRID["axes"]["f"]:
            p = ColumnParams(a_over_d=a, f=f)
            theta, v = impact_map_orbit(p.gamma, p.e_f, p.omega_T, 264)
            cell = ds.sel(a_over_d=a, f=f)
            np.testing.assert_array_equal(cell.theta.values, theta[-64:])
            np.testing.assert_array_equal(cell.v.values, v[-64:])
            l1, _ = impact_map_lyapunov(p.gamma, p.e_f, p.omega_T, 64, transient=200)
            assert cell.lyapunov.item() == l1
    assert set(np.unique(ds.regime.values)) <= set(REGIME_CODES) - {0, FAILED}


def test_cli_runs_against_a_scheduler_address(tmp_path, capsys):
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp", dashboard_address=":0") as cluster:
        address = cluster.scheduler_address
        assert address.startswith("tcp://")
        code = sweep_cli.main([str(tmp_path / "c.zarr"), "--model", "map", "--axis",
                               "gamma=1.5,2.5,3.5", "--taps", "8", "--scheduler", address,
                               "--no-progress"])
    out = capsys.readouterr().out
    assert code == 0 and "dashboard: http" in out and "3 points in 1 batches" in out
    ds = open_atlas(tmp_path / "c.zarr")
    for g in (1.5, 2.5, 3.5):
        np.testing.assert_array_equal(ds.v.sel(gamma=g).values,
                                      impact_map_orbit(g, 0.95, ColumnParams().omega_T, 8)[1])


def test_unreachable_scheduler_is_a_clear_error(tmp_path, capsys):
    import dask
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
        code = sweep_cli.main([str(tmp_path / "u.zarr"), "--model", "map", "--axis", "gamma=1",
                               "--scheduler", "tcp://127.0.0.1:1", "--no-progress"])
    assert code == 1 and "tcp://127.0.0.1:1" in capsys.readouterr().err


@pytest.mark.parametrize("workers", ["0", "-1", "two"])
def test_a_worker_count_below_one_is_refused_before_any_cluster(tmp_path, capsys, workers):
    with pytest.raises(SystemExit) as exit_:
        sweep_cli.main([str(tmp_path / "w.zarr"), "--model", "map", "--axis", "gamma=1",
                        "--workers", workers, "--no-progress"])
    assert exit_.value.code == 2
    assert f"argument --workers: {workers!r} is not a whole number of at least 1" in \
        capsys.readouterr().err
    assert not (tmp_path / "w.zarr").exists()


def test_both_workers_share_the_batches(client, tmp_path):
    spec = GridSpec(**{**MAP_GRID, "batch_size": 1})
    with distributed.get_task_stream(client) as ts:
        run_sweep(spec, tmp_path / "b.zarr", client=client, progress=False)
    workers = {t["worker"] for t in ts.data if t["key"].startswith("tapcore-batch-")}
    assert len(workers) == 2


def test_dem_sweep_equals_direct_runs(client, tmp_path):
    from tapcore.dem import simulate_dem
    from tapcore.presets import preset_dt
    spec = GridSpec("dem", {"N": [2, 3], "a_over_d": [0.5, 1.0]}, taps=4, transient=1,
                    lyapunov=False, batch_size=3, preset="interactive")
    run_sweep(spec, tmp_path / "d.zarr", client=client, progress=False)
    ds = open_atlas(tmp_path / "d.zarr")
    for N in (2, 3):
        for a in (0.5, 1.0):
            p = ColumnParams(N=N, a_over_d=a)
            r = simulate_dem(p, 5, record=(), dt=preset_dt(p, "interactive"))
            cell = ds.sel(N=N, a_over_d=a)
            np.testing.assert_array_equal(cell.ybar.values, r.tap_samples["ybar"][-4:] / p.d)
            np.testing.assert_array_equal(cell.w.values, r.tap_samples["w"][-4:])
            assert cell.stat_steps.item() == r.stats["steps"]
            assert cell.stat_max_overlap.item() == r.stats["max_overlap"]
            c = classify_taps("dem", p, r.tap_samples[-4:])  # the analysis verbs' own class
            assert (cell.regime.item(), cell.period.item()) == (1 + c.code, c.period)
            np.testing.assert_equal(cell.K01.item(), c.K)
    np.testing.assert_array_equal(ds.tap.values, [2, 3, 4, 5])
    assert np.isnan(ds.lyapunov.values).all()  # not asked for: NaN, never a made-up number


@pytest.mark.parametrize("model,options", [("hard_ball", {"gravity": "g"}),
                                           ("reduced", {"integrator": "exact"})])
def test_model_options_reach_the_model(client, tmp_path, model, options):
    from tapcore.hard_ball import simulate_hard_ball
    from tapcore.reduced import simulate_reduced
    run = {"hard_ball": simulate_hard_ball, "reduced": simulate_reduced}[model]
    spec = GridSpec(model, {"a_over_d": [0.5, 1.0]}, taps=4, transient=2, options=options,
                    base={"N": 5})
    run_sweep(spec, tmp_path / "o.zarr", client=client, progress=False)
    ds = open_atlas(tmp_path / "o.zarr")
    for a in (0.5, 1.0):
        p = ColumnParams(N=5, a_over_d=a)
        r = run(p, 6, record=(), **options)
        np.testing.assert_array_equal(ds.ybar.sel(a_over_d=a).values,
                                      r.tap_samples["ybar"][-4:] / p.d)
    # The exponent is Benettin's on the grid's own model (with its options), continuing the run.
    for a in (0.5, 1.0):
        m = models.model(model, ColumnParams(N=5, a_over_d=a), **options)
        lam = benettin(m, n=4, transient=0, state=m.simulate(6).final_state).largest
        np.testing.assert_allclose(ds.lyapunov.sel(a_over_d=a).item(), lam, rtol=1e-12)
    assert ds.attrs["lyapunov_method"].startswith("largest, per tap")


def test_failed_point_is_recorded_not_hidden(client, tmp_path):
    # Without the penalty, a tap of 20 d at 50 Hz on soft springs drives sphere 1 through the
    # floor: simulate_dem raises SimulationError there, and the sweep must say so per point.
    spec = GridSpec("dem", {"a_over_d": [0.5, 20.0]}, taps=4, lyapunov=False,
                    base={"N": 2, "K1": 1e3, "f": 50.0, "penalty": False})
    run_sweep(spec, tmp_path / "f.zarr", client=client, progress=False)
    ds = open_atlas(tmp_path / "f.zarr")
    bad, good = ds.sel(a_over_d=20.0), ds.sel(a_over_d=0.5)
    assert bad.regime.item() == FAILED and "passed through" in bad.error.item()
    assert np.isnan(bad.ybar.values).all() and bad.completed.item()
    assert good.regime.item() > 0 and good.error.item() == ""
    assert np.isfinite(good.ybar.values).all()


# -- interrupted sweeps resume without recomputing ------------------------------------------
def test_interrupted_sweep_resumes_computing_only_the_rest(client, tmp_path):
    spec = GridSpec(**MAP_GRID)
    run_sweep(spec, tmp_path / "ref.zarr", client=client, progress=False)

    def stop_after_two(b, report):
        if len(report.computed) == 2:
            raise KeyboardInterrupt

    store = tmp_path / "cut.zarr"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(spec, store, client=client, progress=False, on_batch=stop_after_two)
    first = xr.open_zarr(store, chunks=None).load()
    done = first.completed.values
    assert done.sum() == 4  # two whole batches of 2 points, nothing half-written
    resumed = run_sweep(None, store, client=client, progress=False)  # the store's own grid
    assert resumed.skipped == 2 and len(resumed.computed) == 3
    again = xr.open_zarr(store, chunks=None).load()
    # The points stored before the interrupt were not recomputed: their wall times are intact.
    np.testing.assert_array_equal(again.wall_s.values[done], first.wall_s.values[done])
    reference = xr.open_zarr(tmp_path / "ref.zarr", chunks=None)
    xr.testing.assert_identical(_data(again), _data(reference))
    assert run_sweep(spec, store, client=client, progress=False).computed == []


@pytest.mark.slow
def test_killed_sweep_process_resumes(client, tmp_path):
    """SIGKILL `tapcore sweep` mid-sweep (no cleanup at all), resume: nothing lost or redone."""
    store = tmp_path / "k.zarr"
    args = [sys.executable, "-m", "tapcore.cli", "sweep", str(store), "--model", "map",
            "--axis", "gamma=0.5:6:12", "--taps", "32", "--transient", "5000000",
            "--batch-size", "1", "--workers", "1", "--no-progress"]
    env = {**os.environ, "PYTHONPATH": ROOT}
    proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None and _n_done(store) == 0:
            time.sleep(0.02)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    before = xr.open_zarr(store, chunks=None, consolidated=True).load()
    done = before.completed.values
    assert 0 < done.sum() < 12, "the kill did not land mid-sweep"
    report = run_sweep(None, store, client=client, progress=False)
    assert sorted(report.computed) == list(np.flatnonzero(~done))  # batch i = point i here
    ds = xr.open_zarr(store, chunks=None).load()
    assert ds.completed.all()
    np.testing.assert_array_equal(ds.wall_s.values[done], before.wall_s.values[done])
    omega_T = ColumnParams().omega_T
    for i, g in enumerate(np.linspace(0.5, 6, 12)):
        assert ds.gamma.values[i] == g
        np.testing.assert_array_equal(ds.v.values[i],
                                      impact_map_orbit(g, 0.95, omega_T, 5_000_032)[1][-32:])


@pytest.mark.slow
def test_killed_worker_loses_only_its_batch(tmp_path):
    """Kill a worker process while it holds a batch: Dask reruns that batch elsewhere, every
    batch is stored exactly once, and the store equals the points run directly."""
    spec = GridSpec("map", {"gamma": np.linspace(0.5, 6, 8).tolist()}, taps=16,
                    transient=1_000_000, lyapunov=False, batch_size=1)
    killed, stop = [], threading.Event()

    def kill_the_first_busy_worker():  # polls from the start: a worker's first batch takes
        while not (killed or stop.wait(0.005)):  # seconds (imports, numba's cache)
            busy = [w for w, keys in cl.processing().items() if keys]
            if busy:
                killed.append(busy[0])
                os.kill(pids[busy[0]], signal.SIGKILL)

    with (distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=None) as cluster,
          distributed.Client(cluster) as cl):
        pids = cl.run(os.getpid)
        killer = threading.Thread(target=kill_the_first_busy_worker)
        killer.start()
        try:
            report = run_sweep(spec, tmp_path / "w.zarr", client=cl, progress=False)
        finally:
            stop.set()
            killer.join()
        assert killed and killed[0] not in cl.scheduler_info()["workers"]  # it died
    assert sorted(report.computed) == list(range(8))  # each batch once: none lost, none twice
    ds = xr.open_zarr(tmp_path / "w.zarr", chunks=None).load()
    assert ds.completed.all()
    omega_T = ColumnParams().omega_T
    for i, g in enumerate(ds.gamma.values):
        np.testing.assert_array_equal(ds.v.values[i],
                                      impact_map_orbit(g, 0.95, omega_T, 1_000_016)[1][-16:])


def _n_done(store):
    try:
        return int(xr.open_zarr(store, chunks=None, consolidated=True).completed.values.sum())
    except (OSError, KeyError, ValueError):  # store not fully created yet
        return 0


def test_cli_sweep_of_the_exact_dem_with_tangent_exponents(tmp_path, capsys):
    from tapcore.analysis.lyapunov import tangent
    from tapcore.dem import simulate_dem
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp", dashboard_address=":0") as cluster:
        code = sweep_cli.main([str(tmp_path / "x.zarr"), "--model", "dem", "--axis", "N=2,3",
                               "--taps", "4", "--transient", "1", "--option", "integrator=exact",
                               "--lyapunov-method", "tangent", "--scheduler",
                               cluster.scheduler_address, "--no-progress"])
    assert code == 0, capsys.readouterr().err
    ds = open_atlas(tmp_path / "x.zarr")
    assert ds.attrs["integrator"] == "exact" and "tangent dynamics" in ds.attrs["lyapunov_method"]
    for N in (2, 3):
        p = ColumnParams(N=N)
        r = simulate_dem(p, 5, record=(), integrator="exact")
        assert r.stats["integrator"] == "exact"
        np.testing.assert_array_equal(ds.ybar.sel(N=N).values, r.tap_samples["ybar"][-4:] / p.d)
        lam = tangent("dem", p, n=4, transient=0, state=r.final_state, integrator="exact")
        np.testing.assert_allclose(ds.lyapunov.sel(N=N).item(), lam.largest, rtol=1e-12)


def test_tangent_exponents_need_the_exact_dem_and_a_verlet_grid_says_so(tmp_path):
    with pytest.raises(ValueError, match="integrator = 'exact'"):
        GridSpec("dem", {"N": [2]}, lyapunov_method="tangent")
    from tapcore.sweep.store import provenance
    spec = GridSpec("dem", {"N": [2]}, options={"integrator": "verlet"}, preset="interactive")
    assert provenance(spec)["integrator"] == "verlet at preset 'interactive'"
    assert "Benettin" in provenance(spec)["lyapunov_method"]


def test_an_auto_dem_sweep_stores_which_integrator_ran_each_point(client, tmp_path):
    """``auto`` picks per point: the store says which ran, as a direct run's stats do."""
    from tapcore.dem import simulate_dem
    spec = GridSpec("dem", {"N": [3, 12]}, taps=3, transient=0, lyapunov=False)
    run_sweep(spec, tmp_path / "i.zarr", client=client, progress=False)
    ds = open_atlas(tmp_path / "i.zarr")
    ran = {N: simulate_dem(ColumnParams(N=N), 3, record=()).stats["integrator"] for N in (3, 12)}
    assert ran == {3: "exact", 12: "verlet"}  # the cost table's choice on each side
    assert {N: ds.integrator.sel(N=N).item() for N in (3, 12)} == ran
    assert open_atlas(tmp_path / "i.zarr").integrator.dtype.kind == "U"


# -- bad grids are refused before any work -------------------------------------------------
BAD_GRIDS = [
    (["--model", "dem", "--axis", "alpha=1,2"], "axis 'alpha' is not a parameter"),
    (["--model", "dem", "--axis", "f="], "axis f is empty"),
    (["--model", "dem", "--axis", "f=1:5:0"], "axis f is empty"),
    (["--model", "dem", "--axis", "e_p=0.5,1.5"], "e_p = 1.5 is outside the allowed range [0.01, 1]"),
    (["--model", "dem", "--axis", "N=1,2.5"], "N = 2.5 is not an integer"),
    (["--model", "dem", "--axis", "tau_r=-0.1"], "tau_r = -0.1 is outside"),
    (["--model", "dem", "--axis", "f=5,5"], "repeats a value"),
    (["--model", "dem", "--axis", "gamma=1,2"], "axis 'gamma' is not a parameter"),
    (["--model", "dem", "--axis", "e=0.5", "--set", "e_f=0.9"], "given both"),
    (["--model", "dem", "--axis", "f=5", "--set", "K1=-1"], "K1 = -1"),
    (["--model", "dem", "--axis", "f=5", "--preset", "fast"], "preset = 'fast'"),
    (["--model", "dem", "--axis", "f=5", "--taps", "0"], "taps = 0"),
    (["--model", "map", "--axis", "f=5", "--taps", "2"], "taps = 2 is outside the allowed range [3"),
    (["--model", "hard_ball", "--axis", "f=5", "--option", "gravity=2g"], "gravity = '2g'"),
    (["--model", "dem", "--axis", "f=5", "--option", "dt=1e-7"], "its step is the preset's"),
    (["--model", "reduced", "--axis", "f=5", "--preset", "interactive", "--option",
      "integrator=exact"], "exact integrator takes no step"),
    (["--model", "ball", "--axis", "f=5"], None),  # argparse refuses the model name
    (["--axis", "f=5"], "needs --model"),
]


@pytest.mark.parametrize("argv,message", BAD_GRIDS)
def test_bad_grids_are_refused_before_any_work(argv, message, tmp_path, monkeypatch, capsys):
    def no_cluster(*a, **k):
        raise AssertionError("a cluster was started for a bad grid")
    monkeypatch.setattr(distributed, "LocalCluster", no_cluster)
    monkeypatch.setattr(distributed, "Client", no_cluster)
    store = tmp_path / "bad.zarr"
    try:
        code = sweep_cli.main([str(store), *argv])
    except SystemExit as exit_:  # argparse's own refusal
        code = exit_.code
    assert code == 2
    if message is not None:
        assert message in capsys.readouterr().err
    assert not store.exists()


def test_resuming_with_a_different_grid_is_refused(client, tmp_path):
    store = tmp_path / "s.zarr"
    spec = GridSpec("map", {"gamma": [1.0, 2.0]}, taps=4)
    run_sweep(spec, store, client=client, progress=False)
    other = GridSpec("map", {"gamma": [1.0, 3.0]}, taps=4)
    with pytest.raises(ValueError, match=r"different grid \(differs in \['axes'\]\)"):
        run_sweep(other, store, client=client, progress=False)


# -- grid files, layout, loader ------------------------------------------------------------
def test_toml_file_and_command_line_give_the_same_grid(tmp_path):
    path = tmp_path / "grid.toml"
    path.write_text('model = "dem"\ntaps = 50\ntransient = 10\npreset = "paper"\n'
                    '[base]\nN = 20\n[axes]\na_over_d = [0.25, 0.5]\n'
                    'f = {start = 5, stop = 30, num = 6}\n')
    from_file = GridSpec.from_toml(path)
    args = sweep_cli.parser().parse_args(
        ["x.zarr", "--model", "dem", "--taps", "50", "--transient", "10", "--preset", "paper",
         "--set", "N=20", "--axis", "a_over_d=0.25,0.5", "--axis", "f=5:30:6"])
    assert sweep_cli.spec_from_args(args) == from_file
    assert from_file.axes["f"] == [5.0, 10.0, 15.0, 20.0, 25.0, 30.0]
    assert from_file.shape == (2, 6) and from_file.n_batches == 2


def test_store_layout_units_provenance_and_chunks(client, tmp_path):
    spec = GridSpec("map", {"e": [0.8, 0.9, 0.95], "tau_r": [0.2, 0.4]}, taps=16,
                    batch_size=4, base={"f": 10.0})
    run_sweep(spec, tmp_path / "l.zarr", client=client, progress=False)
    raw = xr.open_zarr(tmp_path / "l.zarr", chunks=None)
    assert raw.v.encoding["chunks"] == (4, 16) and raw.completed.encoding["chunks"] == (4,)
    assert raw.tau_r.attrs["units"] == "s" and raw.e.attrs["units"] == "1"
    assert raw.attrs["tapcore_version"] == __import__("tapcore").__version__
    assert json.loads(raw.attrs["params"])["f"] == 10.0 and raw.attrs["preset"] == "default"
    assert GridSpec.from_json(raw.attrs["grid"]) == spec
    from tapcore.analysis import KINDS  # stored codes are 1 + the analysis' own kind index
    assert [REGIME_CODES[1 + i] for i in range(len(KINDS))] == list(KINDS)
    ds = open_atlas(tmp_path / "l.zarr")
    assert ds.v.dims == ("e", "tau_r", "tap")
    # The flat point order is C order over the axes: check one cell against a direct run.
    p = ColumnParams(e_p=0.9, e_f=0.9, tau_r=0.2, f=10.0)
    np.testing.assert_array_equal(ds.v.sel(e=0.9, tau_r=0.2).values,
                                  impact_map_orbit(p.gamma, 0.9, p.omega_T, 16)[1])


def test_regime_slice_and_point_setup(client, tmp_path):
    spec = GridSpec("map", {"a_over_d": [0.5, 1.0], "f": [10.0, 15.0], "tau_r": [0.2, 0.4]},
                    taps=32, transient=100)
    run_sweep(spec, tmp_path / "r.zarr", client=client, progress=False)
    ds = open_atlas(tmp_path / "r.zarr")
    sl = regime_slice(ds, "a_over_d", "f", tau_r=0.41)  # a slider value: nearest grid value
    assert sl["regime"].shape == (2, 2) and sl["fixed"] == {"tau_r": 0.4}
    assert sl["regime"][1, 0] == ds.regime.sel(a_over_d=0.5, f=15.0, tau_r=0.4).item()
    setup = point_setup(ds, a_over_d=1.0, f=15.0, tau_r=0.2)
    assert setup["model"] == "map" and setup["params"].a_over_d == 1.0
    assert setup["params"].tau_r == 0.2 and setup["taps"] == 32
    with pytest.raises(ValueError, match="not an axis"):
        regime_slice(ds, "a_over_d", "N")


def test_shipped_atlas_of_the_papers_studies():
    """assets/atlas_paper_dem.zarr: complete, from its grid file, and it shows docs/physics.md's
    findings at d = 0.01 m: Fig. 1 (f = 15, a/d = 0.5) settles to the same state every tap,
    Figs. 2 (a/d = 1.5) and 4 (f = 30, a/d = 1) are irregular."""
    store = os.path.join(ROOT, "assets", "atlas_paper_dem.zarr")
    ds = open_atlas(store)
    assert ds.completed.all() and (ds.error == "").all()
    assert GridSpec.from_json(ds.attrs["grid"]) == GridSpec.from_toml(
        os.path.join(ROOT, "assets", "atlas_paper_dem.toml"))
    fig1 = ds.sel(f=15.0, a_over_d=0.5)
    assert REGIME_CODES[fig1.regime.item()] == "rest" and fig1.period.item() == 1
    for f, a in ((15.0, 1.5), (30.0, 1.0)):
        assert REGIME_CODES[ds.regime.sel(f=f, a_over_d=a).item()] in ("quasi-periodic",
                                                                         "chaotic")


def test_shipped_reduced_atlas_over_N_and_tau_r():
    """assets/atlas_reduced_N_tau.zarr (4 axes, for the Atlas scene's sliders): complete, from
    its grid file; a point that failed says why and has no samples."""
    ds = open_atlas(os.path.join(ROOT, "assets", "atlas_reduced_N_tau.zarr"))
    assert ds.completed.all() and ds.regime.dims == ("a_over_d", "f", "N", "tau_r")
    assert GridSpec.from_json(ds.attrs["grid"]) == GridSpec.from_toml(
        os.path.join(ROOT, "assets", "atlas_reduced_N_tau.toml"))
    failed = (ds.regime == FAILED).values
    exponent_failed = np.char.startswith(ds.error.values.astype(str), "lyapunov:")
    assert (ds.error.values[failed] != "").all() and not exponent_failed[failed].any()
    assert (ds.error.values[~failed & ~exponent_failed] == "").all()
    assert np.isnan(ds.ybar.values[failed]).all() and np.isfinite(ds.ybar.values[~failed]).all()
    assert np.isnan(ds.lyapunov.values[exponent_failed]).all()


@pytest.mark.slow
def test_shipped_exact_atlas_is_the_exact_dem_on_the_atlas_grid():
    """assets/atlas_paper_dem_exact.zarr: complete, from its grid file, which is the DEM atlas's
    grid run by the exact integrator; its cheapest cell is a direct exact run's samples."""
    ds = open_atlas(os.path.join(ROOT, "assets", "atlas_paper_dem_exact.zarr"))
    spec = GridSpec.from_json(ds.attrs["grid"])
    assert ds.completed.all() and (ds.error == "").all() and (ds.integrator == "exact").all()
    assert spec == GridSpec.from_toml(os.path.join(ROOT, "assets", "atlas_paper_dem_exact.toml"))
    verlet = GridSpec.from_toml(os.path.join(ROOT, "assets", "atlas_paper_dem.toml"))
    assert spec.to_dict() == {**verlet.to_dict(), "options": {"integrator": "exact"},
                              "lyapunov": False}
    cells = [ds.sel(**spec.point_coords(i)) for i in range(spec.n_points)]
    i = int(np.argmin([c.wall_s.item() for c in cells]))
    cell, p = cells[i], spec.point_model(i).params
    from tapcore.dem import simulate_dem
    r = simulate_dem(p, spec.transient + spec.taps, record=(), integrator="exact")
    np.testing.assert_array_equal(cell.ybar.values, r.tap_samples["ybar"][-spec.taps:] / p.d)


@pytest.mark.parametrize("name", ["atlas_paper_dem", "atlas_paper_dem_exact",
                                  "atlas_reduced_N_tau"])
def test_shipped_atlas_classes_are_the_analysis_verbs_classes(name):
    """Every stored class is ``classify_taps`` of the stored tap samples: an atlas cell and
    ``tapcore.analysis`` never disagree on the same run."""
    ds = open_atlas(os.path.join(ROOT, "assets", f"{name}.zarr"))
    spec = GridSpec.from_json(ds.attrs["grid"])
    for i in range(spec.n_points):
        coords = spec.point_coords(i)
        cell = ds.sel(**coords)
        if cell.regime.item() == FAILED:
            continue
        m = spec.point_model(i)
        samples = np.zeros(spec.taps, dtype=[("ybar", float), ("w", float)])
        samples["ybar"], samples["w"] = cell.ybar.values * m.params.d, cell.w.values
        c = classify_taps(m, m.params, samples)
        assert (cell.regime.item(), cell.period.item()) == (1 + c.code, c.period), coords
