"""Robustness studies: ``monte_carlo`` over many noise seeds and ``sweep`` over parameter grids.

The work runs in the Rust core on all cores (rayon), with the GIL released; Ctrl-C stops it
within about 0.1 s. Row ``k`` of a batch equals ``simulate(controller, scenario, seeds[k])``
whatever the thread count, and whether it ran here or on an executor (e.g. a Dask
``distributed`` client's ``get_executor()``): seeds go out in chunks, results come back in order.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from ditsmpc import _core
from ditsmpc import _validate as check
from ditsmpc.scenario import Scenario

#: Metric names (the core's ``METRICS``, name -> unit), in the core's order.
METRICS = tuple(_core.METRICS)

#: Largest number of seeds in one call (a larger study is several calls, or a sweep).
MAX_SEEDS = 10_000_000

#: Largest number of recorded steps (seeds x steps) of ``monte_carlo(..., trajectories=True)``.
MAX_RECORDED_STEPS = 20_000_000
Seeds = Union[int, Sequence[int], np.ndarray]


@dataclass
class MonteCarloResult:
    """Per-seed metrics of a batch as arrays, one row per seed in the order of ``seed``; row
    ``k`` equals ``simulate(controller, scenario, seed=seed[k])``.

    Attributes
    ----------
    seed : numpy.ndarray
        The seeds, shape ``(K,)`` (uint64).
    mse, iafv, max_abs_error, rms_torque, chattering : numpy.ndarray
        The metrics, shape ``(K,)`` (units: ``ditsmpc.METRICS``).
    steps : numpy.ndarray
        Steps completed per seed.
    success : numpy.ndarray
        Boolean, False where the run diverged.
    failed_step : numpy.ndarray
        The step at which a seed failed (-1 on success).
    method, scenario : str
        The law's name and the scenario's.
    config : dict
        The controller's configuration.
    trajectories : list of SimulationResult or None
        Every seed's time series with ``monte_carlo(..., trajectories=True)``.
    estimate_error : numpy.ndarray or None
        Per seed, the RMS of the disturbance estimate's own error after the settling time
        (``SimulationResult.estimate_error``: NaN for a law without an estimate); None for a
        result read from a ``store`` (not stored).
    message : list of str or None
        Per seed, the run's message as ``SimulationResult.message`` gives it: why a failed
        seed stopped (``"diverged at step ..."``, ``"controller failed at step ..."``), or
        ``"completed N steps"``; None for a result read from a ``store`` (not stored).
    lanes : str or None
        The SIMD path the batch ran on (``"avx2"``, ...; ``"off"``: one seed at a time;
        comma-separated when chunks differed); None for a result read from a ``store``.

    Examples
    --------
    >>> res = monte_carlo(Controller.stable("ditsmpc"), scenarios.paper_main.replace(duration=1.0), 8, progress=False)
    >>> res.seed.tolist(), res.divergence_rate
    ([0, 1, 2, 3, 4, 5, 6, 7], 0.0)
    >>> round(res.summary()["seeds"])
    8
    """

    seed: np.ndarray
    mse: np.ndarray
    iafv: np.ndarray
    max_abs_error: np.ndarray
    rms_torque: np.ndarray
    chattering: np.ndarray
    steps: np.ndarray
    success: np.ndarray
    failed_step: np.ndarray
    method: str = ""
    scenario: str = ""
    config: Dict[str, Any] = field(default_factory=dict)
    #: One ``SimulationResult`` per seed when ``monte_carlo(..., trajectories=True)``.
    trajectories: Optional[List[Any]] = None
    estimate_error: Optional[np.ndarray] = None
    message: Optional[List[str]] = None
    lanes: Optional[str] = None

    @property
    def divergence_rate(self) -> float:
        """Share of seeds whose run failed, in ``[0, 1]`` (NaN for no seed)."""
        return float(1.0 - np.mean(self.success)) if len(self.success) else math.nan

    def summary(self) -> Dict[str, float]:
        """Median, 5 and 95 percentiles and mean of each metric over the seeds that succeeded,
        the number of seeds and the divergence rate.

        Returns
        -------
        dict
            ``seeds``, ``divergence_rate`` and ``NAME_mean``, ``NAME_median``, ``NAME_p5``,
            ``NAME_p95`` for each metric (NaN when no seed succeeded); units: the metric's.
        """
        out: Dict[str, float] = {"seeds": float(len(self.seed)), "divergence_rate": self.divergence_rate}
        ok = self.success
        for m in METRICS:
            v = getattr(self, m)[ok]
            for name, fn in (("mean", np.mean), ("median", np.median)):
                out[f"{m}_{name}"] = float(fn(v)) if v.size else math.nan
            for p in (5, 95):
                out[f"{m}_p{p}"] = float(np.percentile(v, p)) if v.size else math.nan
        return out

    def to_pandas(self) -> Any:
        """One row per seed: ``seed``, the metrics, ``steps``, ``success``, ``failed_step``
        (needs pandas). ``DataFrame.attrs["units"]`` maps each metric column to its unit
        (``ditsmpc.METRICS``).

        Examples
        --------
        >>> res = monte_carlo(Controller.stable("ditsmpc"), scenarios.paper_main.replace(duration=1.0), 4, progress=False)
        >>> df = res.to_pandas()
        >>> df.shape, df.attrs["units"]["iafv"]
        ((4, 9), 'N m')
        """
        import pandas as pd

        df = pd.DataFrame({k: getattr(self, k) for k in ("seed", *METRICS, "steps", "success", "failed_step")})
        df.attrs["units"] = dict(_core.METRICS)
        return df


def _seed_list(seeds: Seeds) -> List[int]:
    if isinstance(seeds, (int, np.integer)) and not isinstance(seeds, bool):
        if not 0 <= seeds <= MAX_SEEDS:
            raise _core.ParameterError(f"seeds: a count must lie in [0, {MAX_SEEDS}], got {seeds}")
        return list(range(int(seeds)))
    if isinstance(seeds, np.ndarray):
        if seeds.dtype.kind not in "iu":
            raise _core.ParameterError(f"seeds: expected an array of integers, got dtype {seeds.dtype}")
        if seeds.ndim == 0:  # a 0-d array is a count, like the NumPy integer it holds
            return _seed_list(seeds[()])
        if seeds.ndim != 1:
            raise _core.ShapeError(f"seeds: expected a count or a 1-D sequence of seeds, got shape {seeds.shape}")
        items = seeds.tolist()
    else:
        try:
            size = len(seeds) if hasattr(seeds, "__len__") else 0
        except OverflowError:  # len(range(10**30))
            size = MAX_SEEDS + 1
        if size > MAX_SEEDS:
            raise _core.ParameterError(f"seeds: at most {MAX_SEEDS} seeds per call")
        items = check.not_text_sequence("seeds", seeds)
    if len(items) > MAX_SEEDS:
        raise _core.ParameterError(f"seeds: at most {MAX_SEEDS} seeds per call, got {len(items)}")
    # Python ints are exact at any size (NumPy would turn [0, 2**63] into floats).
    ok = all(isinstance(s, (int, np.integer)) and not isinstance(s, (bool, np.bool_)) for s in items)
    out = [int(s) for s in items] if ok else []
    if not ok or any(s < 0 or s >= 2**64 for s in out):
        raise _core.ParameterError("seeds: expected a count or a sequence of integers in [0, 2**64)")
    return out


def _run_chunk(controller: _core.Controller, scenario_json: str, seeds: List[int], n_threads: Optional[int], record: bool = False, lanes: str = "auto") -> Dict[str, Any]:
    """One chunk of seeds (module level, so executors can pickle it)."""
    return _core.monte_carlo(controller, scenario_json, seeds, n_threads, None, record, lanes)


def _submit(executor: Any, controller: _core.Controller, text: str, seeds: List[int], n_threads: Optional[int], record: bool, lanes: str = "auto") -> Any:
    """``executor.submit`` of one chunk, checked to give a future (misuse is a ``ParameterError``)."""
    try:
        fut = executor.submit(_run_chunk, controller, text, seeds, n_threads, record, lanes)
    except (TypeError, AttributeError) as err:
        raise _core.ParameterError(f"executor: submit failed ({type(err).__name__}: {err}); expected a concurrent.futures.Executor instance") from None
    if not (callable(getattr(fut, "result", None)) and callable(getattr(fut, "cancel", None))):
        raise _core.ParameterError(f"executor: submit returned {type(fut).__name__}, not a future (with result() and cancel())")
    return fut


def _merge(parts: Iterable[Mapping[str, Any]]) -> Dict[str, np.ndarray]:
    parts = list(parts)
    # Fixed dtypes, so that an empty batch (no seeds) has a boolean `success` like any other.
    dtypes = {"seed": np.uint64, **{m: np.float64 for m in METRICS}, "steps": np.int64, "success": bool, "failed_step": np.int64}
    if not parts:
        return {k: np.array([], dtype=t) for k, t in dtypes.items()}
    merged: Dict[str, Any] = {k: np.concatenate([np.asarray(p[k], dtype=t) for p in parts]) for k, t in dtypes.items()}
    if all("trajectories" in p for p in parts):
        merged["trajectories"] = [t for p in parts for t in p["trajectories"]]
    if all("estimate_error" in p for p in parts):
        merged["estimate_error"] = np.concatenate([np.asarray(p["estimate_error"], dtype=np.float64) for p in parts])
    if all("message" in p for p in parts):
        merged["message"] = [str(m) for p in parts for m in p["message"]]
    if all("lanes" in p for p in parts):
        # Chunks decide on their own (a short chunk may run one seed at a time).
        merged["lanes"] = ",".join(sorted({str(p["lanes"]) for p in parts}))
    return merged


def monte_carlo(
    controller: _core.Controller,
    scenario: Scenario,
    seeds: Seeds,
    n_threads: Optional[int] = None,
    executor: Any = None,
    progress: Any = True,
    chunk_size: Optional[int] = None,
    trajectories: bool = False,
    store: Any = None,
    lanes: str = "auto",
) -> MonteCarloResult:
    """Runs ``controller`` on ``scenario`` for every seed, on all cores with the GIL released.

    Row ``k`` equals ``simulate(controller, scenario, seed=seeds[k])`` whatever the thread
    count or executor. Divergent seeds are reported in ``success`` and ``failed_step``; they
    never fail the batch. Memory grows with the number of seeds only (unless
    ``trajectories=True``).

    Parameters
    ----------
    controller : Controller
        The law and its configuration (copied; never changed).
    scenario : Scenario
        The experiment.
    seeds : int or sequence of int
        A count ``K`` for the seeds ``0..K-1``, or the seeds themselves (each in
        ``[0, 2**64)``; at most 1e7 per call).
    n_threads : int, optional
        Threads here, or per chunk on an executor's worker (1 to ``MAX_THREADS``); default
        one per core.
    executor : concurrent.futures.Executor, optional
        Chunks of ``chunk_size`` seeds are submitted to it (e.g. a Dask client's
        ``get_executor()``); results come back in order.
    progress : bool or object with update(n), default True
        A tqdm bar, none, or your own bar.
    chunk_size : int, optional
        Seeds per chunk: with an executor (default ``ceil(K / 32)``) and with ``store``
        (default 1000).
    trajectories : bool, default False
        Also keep every seed's time series as ``SimulationResult`` objects (equal to
        ``simulate``'s); at most 2e7 seed-steps.
    store : str or os.PathLike, optional
        A folder: results are written there chunk by chunk, and a second call computes only
        what is missing (docs/STORE.md).
    lanes : str, default "auto"
        Several seeds per core in SIMD lanes where the batch allows it (docs/SIMD.md): ``"auto"``
        (the widest registers the CPU has: AVX-512, AVX2, else SSE2 on x86-64), ``"off"`` (one seed at a time), or a path this CPU runs
        (``"scalar"``, ``"sse2"``, ``"avx2"``, ``"avx512"``). Rows are the same bits on every
        path; ``MonteCarloResult.lanes`` says which ran.

    Returns
    -------
    MonteCarloResult

    Raises
    ------
    ParameterError
        A bad argument (naming it), a batch beyond the work budget (naming ``seeds``), an
        executor without ``submit``, or a store holding another study.
    KeyboardInterrupt
        Ctrl-C, within 0.1 s (with ``store``, every completed chunk is kept).

    Examples
    --------
    >>> ctrl, sc = Controller.stable("ditsmpc"), scenarios.paper_main.replace(duration=1.0)
    >>> res = monte_carlo(ctrl, sc, seeds=[5, 9], progress=False)
    >>> bool(res.iafv[1] == simulate(ctrl, sc, seed=9).iafv)
    True
    """
    _check_inputs(controller, scenario)
    if n_threads is not None:
        n_threads = check.integer("n_threads", n_threads, 1, MAX_THREADS)
    if executor is not None and (isinstance(executor, type) or not callable(getattr(executor, "submit", None))):
        raise _core.ParameterError(f"executor: expected a concurrent.futures.Executor or None, got {type(executor).__name__}")
    if not callable(getattr(progress, "update", None)):
        progress = check.boolean("progress", progress)
    if chunk_size is not None:
        chunk_size = check.integer("chunk_size", chunk_size, 1)
    trajectories = check.boolean("trajectories", trajectories)
    if not isinstance(lanes, str):
        raise _core.ParameterError(f"lanes: expected a string (\"auto\", \"off\" or a path's name), got {type(lanes).__name__}")
    _core._lane_path(lanes)  # refused here, before a batch is split, submitted or stored
    seed_list = _seed_list(seeds)
    text = scenario.to_json()
    # The whole batch's work, before it is split into chunks or stored (the core's rule and bound).
    _core.check_batch_work(text, len(seed_list))
    if store is not None:
        from ditsmpc import store as _store

        return _store.monte_carlo(store, controller, scenario, seed_list, n_threads, executor, progress, chunk_size, trajectories, lanes)
    if trajectories and len(seed_list) * scenario.n_steps > MAX_RECORDED_STEPS:
        raise _core.ParameterError(
            f"trajectories: seeds x steps = {len(seed_list) * scenario.n_steps} exceeds {MAX_RECORDED_STEPS} "
            f"({48 * controller.n_joints} bytes each: six series of n_joints floats); "
            "record fewer seeds or a shorter scenario"
        )
    own_bar = not hasattr(progress, "update")
    bar = _progress_bar(len(seed_list), progress, f"{controller.method} on {scenario.name or 'scenario'}") if own_bar else progress
    try:
        if executor is None:
            last = [0]

            def report(done: int) -> None:
                bar.update(done - last[0])
                last[0] = done

            raw = _core.monte_carlo(controller, text, seed_list, n_threads, report if bar is not None else None, trajectories, lanes)
            if bar is not None:
                report(len(seed_list))
            merged = _merge([raw])
        else:
            size = chunk_size or max(1, math.ceil(len(seed_list) / 32))
            chunks = [seed_list[i : i + size] for i in range(0, len(seed_list), size)]
            futures: List[Any] = []
            try:
                for c in chunks:
                    futures.append(_submit(executor, controller, text, c, n_threads, trajectories, lanes))
                parts = []
                for fut, c in zip(futures, chunks):
                    parts.append(fut.result())
                    if bar is not None:
                        bar.update(len(c))
            except BaseException:
                # Ctrl-C or a failed chunk: the chunks not started yet are dropped, and none is
                # waited for (a chunk already running on a worker finishes there).
                for fut in futures:
                    fut.cancel()
                raise
            merged = _merge(parts)
    finally:
        if bar is not None and own_bar:
            bar.close()
    series = merged.pop("trajectories", None)
    result = MonteCarloResult(**merged, method=controller.method, scenario=scenario.name, config=controller.config)
    if series is not None:
        from ditsmpc.simulate import result_from_core

        result.trajectories = [
            result_from_core(raw, raw["metrics"], controller, scenario, int(seed)) for raw, seed in zip(series, result.seed)
        ]
    return result


#: Largest thread count (the core's limit; rows do not depend on it).
MAX_THREADS = _core.MAX_THREADS


def _check_inputs(controller: Any, scenario: Any) -> None:
    if not isinstance(controller, _core.Controller):
        raise _core.ParameterError(f"controller: expected a ditsmpc.Controller, got {type(controller).__name__}")
    if not isinstance(scenario, Scenario):
        raise _core.ParameterError(f"scenario: expected a ditsmpc.Scenario, got {type(scenario).__name__}")


def _progress_bar(total: int, enabled: bool, desc: str) -> Any:
    if not enabled:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="seed", leave=False)


_SCENARIO_FIELDS = set(Scenario.__dataclass_fields__)


def sweep(
    controller: _core.Controller,
    scenario: Scenario,
    grid: Mapping[str, Sequence[Any]],
    seeds: Seeds,
    n_threads: Optional[int] = None,
    executor: Any = None,
    progress: bool = True,
    store: Any = None,
    chunk_size: Optional[int] = None,
) -> Any:
    """A Monte Carlo batch for every combination of ``grid`` (the Cartesian product).

    The controller is rebuilt for each configuration with ``Controller.replace`` (same plant,
    preset and its rules, model source).

    Parameters
    ----------
    controller : Controller
        The base controller.
    scenario : Scenario
        The base scenario.
    grid : mapping of str to sequence
        Name -> values. A name is a controller keyword (``lambda1``, ``kappa``, ``Y``, ``N``,
        ...), a scenario field (``torque_noise_sigma``, ...; ``Ts`` changes both), or
        ``plant_scale.NAME`` for a parameter of the true plant against the controller's model
        (``plant_scale.q01 = 1.2``: 20 % more inertia).
    seeds : int or sequence of int
        The seeds of every configuration, as for ``monte_carlo``.
    n_threads, executor, progress, chunk_size
        As for ``monte_carlo``.
    store : str or os.PathLike, optional
        A folder holding one resumable Monte Carlo store per configuration.

    Returns
    -------
    pandas.DataFrame or list of dict
        One row per configuration: the grid's values, ``method``, and
        ``MonteCarloResult.summary()``'s columns (a list of dicts without pandas).
        ``DataFrame.attrs["units"]`` gives the unit of each statistic column (from
        ``ditsmpc.METRICS``; ``"1"`` for ``seeds`` and ``divergence_rate``); the column
        names are those of ``summary()``.

    Raises
    ------
    ParameterError
        A grid name that is neither a keyword of the law nor a scenario field nor
        ``plant_scale.NAME``, or a bad value (naming it).

    Examples
    --------
    >>> table = sweep(Controller.stable("ditsmpc"), scenarios.paper_main.replace(duration=1.0),
    ...               {"kappa": [0.01, 0.02]}, seeds=2, progress=False)
    >>> table[["kappa", "seeds", "divergence_rate"]].values.tolist()
    [[0.01, 2.0, 0.0], [0.02, 2.0, 0.0]]
    >>> table.attrs["units"]["iafv_median"]
    'N m'
    """
    _check_inputs(controller, scenario)
    if not isinstance(grid, Mapping):
        raise _core.ParameterError(f"grid: expected a mapping of name -> values, got {type(grid).__name__}")
    names = list(grid)
    known = set(_core.METHODS[controller.method]) | _SCENARIO_FIELDS
    for name in names:
        check.string("grid key", name)
        if name in ("reference", "sources", "plant_scale") or not (name in known or name.startswith("plant_scale.")):
            raise _core.ParameterError(f"grid: {name!r} is not a controller keyword, a scenario field or plant_scale.NAME")
    columns = [list(check.not_text_sequence(f"grid[{n}]", grid[n])) for n in names]
    keywords = set(_core.METHODS[controller.method])
    rows = []
    combos = list(itertools.product(*columns))
    if store is not None:
        from ditsmpc import store as _store

        store = _store.sweep_store(store, controller, scenario, names, columns, seeds, chunk_size)
    for i, values in enumerate(combos):
        ctrl_over: Dict[str, Any] = {}
        sc_over: Dict[str, Any] = {}
        scale = dict(scenario.plant_scale)
        for name, value in zip(names, values):
            if name.startswith("plant_scale."):
                scale[name.split(".", 1)[1]] = check.real(name, value)
            else:
                # `Ts` is both: the controller and the scenario must share the period.
                if name in _SCENARIO_FIELDS:
                    sc_over[name] = value
                if name in keywords:
                    ctrl_over[name] = value
        # The core rebuilds the controller: same plant, preset (and its rules) and model source.
        ctrl = controller.replace(**ctrl_over)
        sc = scenario.replace(**sc_over, plant_scale=tuple(sorted(scale.items())))
        res = monte_carlo(ctrl, sc, seeds, n_threads=n_threads, executor=executor, progress=progress, chunk_size=chunk_size,
                          store=None if store is None else store.config(i))
        rows.append({**dict(zip(names, values)), "method": controller.method, **res.summary()})
    try:
        import pandas as pd
    except ImportError:
        return rows
    table = pd.DataFrame(rows)
    table.attrs["units"] = summary_units()
    return table


def summary_units() -> Dict[str, str]:
    """The unit of each column of ``MonteCarloResult.summary()`` and of a ``sweep`` table that
    is a statistic of a metric (``NAME_mean``, ``_median``, ``_p5``, ``_p95``: the unit of
    ``NAME`` in ``ditsmpc.METRICS``), and ``"1"`` for ``seeds`` and ``divergence_rate``
    (a count and a fraction)."""
    units = {"seeds": "1", "divergence_rate": "1"}
    for m, unit in _core.METRICS.items():
        for stat in ("mean", "median", "p5", "p95"):
            units[f"{m}_{stat}"] = unit
    return units
