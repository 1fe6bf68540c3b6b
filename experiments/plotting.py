"""Plot pieces the studies share: saving a figure, the raw-vs-filtered static record, the filters' adaptation."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["save", "static_pair", "adaptation"]


def save(fig, path: Path, show: bool = False) -> Path:
    """Lay out, write ``path`` (PNG, 110 dpi), optionally show, close; returns ``path``."""
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    if show:
        plt.show()
    plt.close(fig)
    return path


def static_pair(ax, zoom, t, raw, filters: dict, labels: dict, colors: dict, truth=None) -> None:
    """The raw record and each filter's estimate (``filters``: arm → FilterResult) on ``ax`` and on ``zoom``."""
    for a in (ax, zoom):
        a.plot(t, raw, color=colors["raw"], lw=0.4, label=labels["raw"])
        for arm, res in filters.items():
            a.plot(t, res.estimate, color=colors[arm], lw=0.7, label=labels[arm])
        if truth is not None:
            a.plot(t, truth, color="k", lw=0.7, label="true attitude θ")
        a.set_ylabel("angle [deg]")
        a.grid(True)


def adaptation(t, filters: dict, runs: dict, labels: dict, colors: dict, titles: tuple[str, str]):
    """R̂_k, b_k, λ_k offline (``filters``: arm → FilterResult on times ``t``) and in a loop (``runs``: arm → record).

    Returns the figure and its 3 × 2 axes (rows R̂, b, λ; columns offline, in the loop).
    """
    fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex="col")
    for arm, res in filters.items():
        axes[0, 0].semilogy(t, res.r_hat, color=colors[arm], lw=0.6, label=labels[arm])
        axes[1, 0].plot(t, res.b, color=colors[arm], lw=0.6, label=labels[arm])
        axes[2, 0].semilogy(t, res.fading, color=colors[arm], lw=0.6, label=labels[arm])
    for arm, df in runs.items():
        if "sensor.r_hat" in df:
            ti = df.index.to_numpy()
            axes[0, 1].semilogy(ti, df["sensor.r_hat"], color=colors[arm], lw=0.8, label=labels[arm])
            axes[1, 1].plot(ti, df["sensor.b_k"], color=colors[arm], lw=0.8, label=labels[arm])
            lam = df["sensor.lambda"] if "sensor.lambda" in df else np.ones(len(df))
            axes[2, 1].semilogy(ti, lam, color=colors[arm], lw=0.8, label=labels[arm])
    axes[0, 0].set_title(titles[0])
    axes[0, 1].set_title(titles[1])
    for row, label in enumerate(("R̂_k [deg²]", "forgetting factor b_k", "fading factor λ_k")):
        axes[row, 0].set_ylabel(label)
    for ax in axes[2]:
        ax.set_xlabel("time [s]")
    return fig, axes
