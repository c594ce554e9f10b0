"""A robustness study: monte_carlo over noise seeds and sweep over a grid, here and on a Dask
cluster (docs/tutorials/robustness.md). Durations are short so that the page builds quickly;
a real study uses the full 300 s and thousands of seeds."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")

# The script runs under this guard: the worker processes of the Dask cluster import the
# main module, and must not run the study again.
if __name__ == "__main__":
    # --8<-- [start:mc]
    from ditsmpc import Controller, monte_carlo, scenarios, simulate

    scenario = scenarios.paper_main.replace(duration=20.0)  # 2000 steps per seed
    ctrl = Controller.stable("ditsmpc")
    res = monte_carlo(ctrl, scenario, seeds=200, progress=False)
    print(f"{len(res.seed)} seeds, divergence rate {res.divergence_rate:.0%}")
    print(
        f"IAFV median {res.summary()['iafv_median']:.4g} N m,"
        f" MSE median {res.summary()['mse_median']:.3g} rad^2"
    )

    # Row k is simulate(ctrl, scenario, seed=seeds[k]), whatever the thread count:
    one = simulate(ctrl, scenario, seed=int(res.seed[17]))
    assert one.iafv == res.iafv[17] and one.mse == res.mse[17]

    df = res.to_pandas()  # one row per seed
    units = df.attrs["units"]  # from ditsmpc.METRICS
    print(", ".join(f"{name}: {unit}" for name, unit in units.items()))
    # --8<-- [end:mc]

    # --8<-- [start:sweep]
    from ditsmpc import sweep

    table = sweep(
        ctrl,
        scenario,
        {"kappa": [0.01, 0.02, 0.05], "torque_noise_sigma": [0.0, 0.025, 0.05]},
        seeds=20,
        progress=False,
    )
    print(
        table[
            [
                "kappa",
                "torque_noise_sigma",
                "iafv_median",
                "mse_median",
                "divergence_rate",
            ]
        ].to_string(index=False)
    )
    print(
        {
            k: table.attrs["units"][k]
            for k in ("iafv_median", "mse_median", "divergence_rate")
        }
    )
    # --8<-- [end:sweep]

    fig, ax = plt.subplots(1, 2, figsize=(8, 3.4), constrained_layout=True)
    ax[0].hist(res.iafv, bins=30, color="C0")
    ax[0].set_xlabel(f"IAFV ({df.attrs['units']['iafv']})")
    ax[0].set_ylabel("seeds")
    ax[0].set_title(f"DITSMPC, {len(res.seed)} seeds, 20 s")
    for sigma, grp in table.groupby("torque_noise_sigma"):
        ax[1].plot(
            grp["kappa"], grp["iafv_median"], "o-", label=f"sigma = {sigma:g} N m"
        )
    ax[1].set_xlabel("kappa (s)")
    ax[1].set_ylabel("IAFV median (N m)")
    ax[1].set_yscale("log")
    ax[1].legend(fontsize=8)
    fig.savefig(OUT / "robustness_mc_sweep.png", dpi=110)

    # --8<-- [start:dask]
    from dask.distributed import Client, LocalCluster

    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           host="127.0.0.1", dashboard_address=None)
    with cluster, Client(cluster) as client:
        # Chunks of seeds go to the workers; each runs on one thread of its worker.
        remote = monte_carlo(ctrl, scenario, seeds=200, executor=client.get_executor(),
                             chunk_size=50, n_threads=1, progress=False)
    # The same rows, bit for bit, as the local run:
    assert np.array_equal(remote.iafv, res.iafv) and np.array_equal(remote.mse, res.mse)
    print("Dask LocalCluster: the 200 rows equal the local ones bit for bit")
    # --8<-- [end:dask]
