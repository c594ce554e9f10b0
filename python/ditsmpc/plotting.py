"""Plots of results (matplotlib). Long series are decimated for drawing only."""

from __future__ import annotations

from typing import Any

import numpy as np

MAX_POINTS = 4000


def decimate(*arrays: np.ndarray, max_points: int = MAX_POINTS) -> tuple:
    """Every k-th row so that at most ``max_points`` are drawn (drawing only, never metrics)."""
    n = len(arrays[0])
    k = max(1, int(np.ceil(n / max_points)))
    return tuple(a[::k] for a in arrays)


def plot_result(result: Any, ax: Any = None) -> Any:
    import matplotlib.pyplot as plt

    if ax is None:
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(8, 5), constrained_layout=True)
    else:
        fig = ax[0].figure
    n = result.tau.shape[0]
    t, e, tau = decimate(result.t[:n], result.e, result.tau)
    for i in range(e.shape[1]):
        ax[0].plot(t, e[:, i], label=f"joint {i + 1}")
        ax[1].plot(t, tau[:, i], label=f"joint {i + 1}")
    ax[0].set_ylabel("error q - q_r (rad)")
    ax[1].set_ylabel("torque (N m)")
    ax[1].set_xlabel("time (s)")
    ax[0].legend()
    ax[0].set_title(f"{result.method} on {result.scenario or 'scenario'} (seed {result.seed})")
    return fig
