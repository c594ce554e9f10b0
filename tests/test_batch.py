"""monte_carlo and sweep: rows equal simulate seed by seed, whatever the threads or executor."""

import concurrent.futures
import pickle

import numpy as np
import pytest

import ditsmpc
from ditsmpc import Controller, monte_carlo, scenarios, simulate, sweep

SC = scenarios.paper_main.replace(duration=5.0, torque_noise_sigma=1.0, settling_time=1.0)
FIELDS = ("mse", "iafv", "max_abs_error", "rms_torque", "chattering")


def assert_same(a, b):
    for f in ("seed", *FIELDS, "success", "failed_step", "steps"):
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f), err_msg=f)
    assert a.message == b.message


@pytest.mark.parametrize("method", ["ditsmc", "aditsmc", "ditsmpc"])
def test_threads_do_not_change_results_and_rows_equal_simulate(method):
    c = Controller.stable(method)
    # Enough seeds for lanes on two threads (a group is up to 8), with a group that is not full.
    seeds = [0, 5, 17, 2**40, 3, *range(100, 112)]
    one = monte_carlo(c, SC, seeds, n_threads=1, progress=False)
    two = monte_carlo(c, SC, seeds, n_threads=2, progress=False)
    assert_same(one, two)
    for k, s in enumerate(seeds):
        r = simulate(c, SC, seed=s)
        assert (r.mse, r.iafv, r.max_abs_error) == (one.mse[k], one.iafv[k], one.max_abs_error[k])


def test_divergent_seeds_are_counted_not_raised():
    res = monte_carlo(Controller.paper("ditsmpc"), SC, 4, progress=False)
    assert res.divergence_rate == 1.0 and np.all(res.failed_step >= 0)
    assert np.isnan(res.summary()["mse_median"])
    # Why each seed stopped is kept, as simulate reports it.
    for k in range(4):
        single = simulate(Controller.paper("ditsmpc"), SC, seed=k)
        assert res.message[k] == single.message and res.message[k].startswith(f"diverged at step {res.failed_step[k]} ")
    ok = monte_carlo(Controller.stable("ditsmpc"), SC, 2, progress=False)
    assert ok.message == [f"completed {SC.n_steps} steps"] * 2


def test_executor_matches_local_run():
    c = Controller.stable("ditsmpc")
    local = monte_carlo(c, SC, 10, progress=False)
    with concurrent.futures.ProcessPoolExecutor(max_workers=2) as ex:
        remote = monte_carlo(c, SC, 10, executor=ex, chunk_size=3, progress=False)
    assert_same(local, remote)


def test_dask_local_cluster_matches_local_run():
    distributed = pytest.importorskip("distributed")
    c = Controller.stable("aditsmc")
    local = monte_carlo(c, SC, 8, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True) as cluster:
        with distributed.Client(cluster) as client:
            remote = monte_carlo(c, SC, 8, executor=client.get_executor(), chunk_size=2, progress=False)
    assert_same(local, remote)


def test_progress_bar_and_pickle(capsys):
    res = monte_carlo(Controller.stable("ditsmpc"), SC, 3, progress=True)
    assert len(res.seed) == 3
    assert pickle.loads(pickle.dumps(res)).iafv.tolist() == res.iafv.tolist()
    # tqdm writes its bar to stderr, with the law, the scenario and the number of seeds.
    err = capsys.readouterr().err
    assert "ditsmpc on paper_main" in err and "/3 " in err

    class Counter:
        def __init__(self):
            self.n = 0

        def update(self, k):
            self.n += k

    counter = Counter()
    monte_carlo(Controller.stable("ditsmpc"), SC, 5, progress=counter)
    assert counter.n == 5 and capsys.readouterr().err == ""


@pytest.mark.parametrize("seeds", [-1, [1.5], ["a"], [-3]])
def test_bad_seeds(seeds):
    with pytest.raises(ditsmpc.ParameterError):
        monte_carlo(Controller.stable("ditsmpc"), SC, seeds, progress=False)


def test_bad_threads():
    with pytest.raises(ditsmpc.ParameterError):
        monte_carlo(Controller.stable("ditsmpc"), SC, 2, n_threads=0, progress=False)


def test_sweep_over_controller_scenario_and_plant_parameters():
    pd = pytest.importorskip("pandas")
    table = sweep(
        Controller.stable("ditsmpc"), SC.replace(duration=2.0),
        {"kappa": [0.01, 0.03], "torque_noise_sigma": [0.1, 1.0], "plant_scale.q01": [1.0, 1.2]},
        seeds=3, progress=False,
    )
    assert isinstance(table, pd.DataFrame) and len(table) == 8
    assert {"kappa", "torque_noise_sigma", "plant_scale.q01", "iafv_median", "iafv_p5", "iafv_p95", "divergence_rate"} <= set(table.columns)
    # More noise means more torque variation.
    low = table[(table.torque_noise_sigma == 0.1)].iafv_median.to_numpy()
    high = table[(table.torque_noise_sigma == 1.0)].iafv_median.to_numpy()
    assert np.all(high > low)


def test_trajectories_on_request_equal_simulate():
    c = Controller.stable("ditsmpc")
    res = monte_carlo(c, SC, [4, 9], trajectories=True, progress=False)
    assert monte_carlo(c, SC, [4, 9], progress=False).trajectories is None
    for seed, r in zip([4, 9], res.trajectories):
        s = simulate(c, SC, seed=seed)
        np.testing.assert_array_equal(r.tau, s.tau)
        np.testing.assert_array_equal(r.q, s.q)
        assert (r.iafv, r.success, r.message, r.seed) == (s.iafv, s.success, s.message, s.seed)


# Seeds in SIMD lanes (issue 18, docs/SIMD.md): every path gives the same rows, and says so.



def _runs(path):
    try:
        ditsmpc._core._lane_math("sin", np.zeros(1), path=path)
        return True
    except ditsmpc.ParameterError:
        return False


LANE_PATHS = [p for p in ("scalar", "sse2", "avx2", "avx512") if _runs(p)]


def _every_lane_path_equals_off(c, sc, seeds):
    """Every lane path this CPU runs gives the rows of ``lanes="off"``, whole and bit for bit
    (NaN included), and says which path ran; returns the ``"off"`` result."""
    off = monte_carlo(c, sc, seeds, n_threads=1, progress=False, lanes="off")
    assert off.lanes == "off"
    for path in LANE_PATHS:
        got = monte_carlo(c, sc, seeds, n_threads=1, progress=False, lanes=path)
        assert got.lanes == path
        assert_same(got, off)
        for f in (*FIELDS, "estimate_error"):
            assert getattr(got, f).tobytes() == getattr(off, f).tobytes(), (path, f)
    return off


@pytest.mark.parametrize("method, sigma, bound", [("ditsmc", 30.0, 2.5), ("aditsmc", 100.0, 2.0), ("ditsmpc", 150.0, 2.0), ("ctc", 100.0, 2.0)])
def test_every_lane_path_gives_the_rows_of_one_seed_at_a_time(method, sigma, bound):
    c = Controller.stable(method)
    # Noise and a bound such that some seeds diverge inside their lane group (their rows end
    # alone, the neighbours go on).
    sc = SC.replace(torque_noise_sigma=sigma, divergence_bound=bound)
    seeds = list(range(16))
    off = _every_lane_path_equals_off(c, sc, seeds)
    assert 0 < off.divergence_rate < 1, off.divergence_rate
    auto = monte_carlo(c, sc, seeds, n_threads=1, progress=False)
    assert auto.lanes == next((p for p in ("avx512", "avx2", "sse2") if p in LANE_PATHS), "off")
    assert_same(auto, off)


def test_an_uncovered_batch_runs_one_seed_at_a_time_and_says_so():
    c = Controller.stable("ditsmpc", model="measured")
    res = monte_carlo(c, SC, 16, n_threads=1, progress=False, lanes="sse2" if "sse2" in LANE_PATHS else "scalar")
    assert res.lanes == "off"
    # One lane takes any number of seeds.
    assert monte_carlo(Controller.stable("ditsmpc"), SC, 1, n_threads=1, progress=False, lanes="scalar").lanes == "scalar"


def test_a_lane_path_takes_a_batch_from_one_full_group_per_thread():
    for path in LANE_PATHS:
        width = ditsmpc._core._lane_width(path)  # the path's lane type's count (Rust)
        assert width == 1 if path == "scalar" else width >= 2 and width & (width - 1) == 0
        if width > 1:
            assert monte_carlo(Controller.stable("ditsmpc"), SC, width - 1, n_threads=1, progress=False, lanes=path).lanes == "off"
        assert monte_carlo(Controller.stable("ditsmpc"), SC, width, n_threads=1, progress=False, lanes=path).lanes == path
        # Two threads take the path from two full groups on.
        assert monte_carlo(Controller.stable("ditsmpc"), SC, 2 * width - 1, n_threads=2, progress=False, lanes=path).lanes == "off"
        assert monte_carlo(Controller.stable("ditsmpc"), SC, 2 * width, n_threads=2, progress=False, lanes=path).lanes == path


@pytest.mark.parametrize("lanes", ["avx9", "best", "", 4, None])
def test_bad_lanes(lanes):
    with pytest.raises(ditsmpc.ParameterError, match="lanes"):
        monte_carlo(Controller.stable("ditsmpc"), SC, 2, progress=False, lanes=lanes)


def test_lanes_with_an_executor_and_a_store(tmp_path):
    c = Controller.stable("ditsmpc")
    local = monte_carlo(c, SC, 12, n_threads=1, progress=False, lanes="off")
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as ex:
        # Chunks of 5, 5 and 2 seeds on one thread each: each decides its own path.
        remote = monte_carlo(c, SC, 12, n_threads=1, executor=ex, chunk_size=5, progress=False, lanes="scalar")
    assert_same(local, remote)
    assert remote.lanes == "scalar"
    stored = monte_carlo(c, SC, 12, n_threads=1, store=tmp_path / "s", chunk_size=5, progress=False, lanes="scalar")
    for f in ("seed", *FIELDS, "success", "failed_step", "steps"):  # a store keeps no messages
        np.testing.assert_array_equal(getattr(stored, f), getattr(local, f), err_msg=f)
    assert stored.lanes is None
    # A bad value is refused before anything is stored or submitted.
    with pytest.raises(ditsmpc.ParameterError, match="lanes"):
        monte_carlo(c, SC, 12, store=tmp_path / "s", progress=False, lanes="avx9")
    with pytest.raises(ditsmpc.ParameterError, match="lanes"):
        monte_carlo(c, SC, 12, store=tmp_path / "t", progress=False, lanes="avx9")
    assert not (tmp_path / "t").exists()


@pytest.mark.parametrize("method", ["ditsmc", "aditsmc", "ditsmpc", "ctc"])
def test_a_serial_arm_batch_in_lanes_gives_the_rows_of_one_seed_at_a_time(method):
    # Serial arms take the lane loop too (docs/SIMD.md, item 7): the Panda (no joint friction;
    # the Rust test rust/monte_carlo.rs adds friction and armature), a true plant 10 % heavier
    # than the controller's, torque and sensor noise.
    from ditsmpc import Scenario, Sinusoids, robots

    arm = robots.panda()
    home = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
    sc = Scenario(Sinusoids([[(0.2, 0.5 + 0.1 * i, 0.3 * i)] for i in range(7)], offset=home), duration=2.0,
                  torque_noise_sigma=0.5, sensor_noise_q=1e-4, settling_time=0.5, plant_scale={"mass": 1.1})
    off = _every_lane_path_equals_off(Controller.stable(method, plant=arm), sc, list(range(10)))
    assert off.success.sum() >= 5, off.message
