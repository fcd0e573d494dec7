"""A campaign's figures as PNG: the survival map over fault size x onset per law, and the cross-track
distributions per law (matplotlib's Agg backend, no display)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_survival", "plot_xtrack"]


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _fault_kinds(rows: Sequence[dict[str, Any]]) -> list[str]:
    return list(dict.fromkeys(r["fault_kind"] for r in rows if r["fault_kind"] != "none"))


def _onset_bins(onsets: np.ndarray) -> np.ndarray:
    """The onset cells: each grid onset its own, or 6 equal bins for drawn (random) onsets."""
    values = np.unique(onsets)
    if len(values) <= 8:
        return values
    return np.linspace(values.min(), values.max(), 7)


def plot_survival(rows: Sequence[dict[str, Any]], laws: Sequence[str], out_png: Path, title: str) -> Path:
    """Per fault kind (rows of panels) and law (columns): the fraction of cases that survived in each
    (size, onset) cell, as colour; the fraction that completed the mission is written in the cell."""
    plt = _pyplot()
    ran = [r for r in rows if not r["error"]]
    kinds = _fault_kinds(ran) or ["none"]
    fig, axes = plt.subplots(len(kinds), len(laws), figsize=(3.2 * len(laws) + 0.8, 2.6 * len(kinds) + 0.6),
                             squeeze=False)
    image = None
    for i, kind in enumerate(kinds):
        mine = [r for r in ran if r["fault_kind"] == kind]
        sizes = np.unique([r["fault_value"] for r in mine if math.isfinite(r["fault_value"])]) if mine else []
        sizes = sizes if len(sizes) else np.array([math.nan])
        onsets = np.array([r["fault_start_s"] for r in mine], dtype=float)
        bins = _onset_bins(onsets[np.isfinite(onsets)]) if np.isfinite(onsets).any() else np.array([math.nan])
        drawn = len(bins) == 7 and len(np.unique(onsets)) > 8
        n_on = len(bins) - 1 if drawn else len(bins)
        for j, law in enumerate(laws):
            ax = axes[i][j]
            surv = np.full((len(sizes), n_on), math.nan)
            comp = np.full((len(sizes), n_on), math.nan)
            for a, size in enumerate(sizes):
                for b in range(n_on):
                    cell = [r for r in mine if r["law"] == law
                            and (r["fault_value"] == size or (math.isnan(size) and math.isnan(r["fault_value"])))
                            and (_in_bin(r["fault_start_s"], bins, b) if drawn else
                                 r["fault_start_s"] == bins[b] or math.isnan(bins[b]))]
                    if cell:
                        surv[a, b] = np.mean([bool(r["survived"]) for r in cell])
                        comp[a, b] = np.mean([bool(r["completed"]) for r in cell])
            image = ax.imshow(surv, origin="lower", aspect="auto", vmin=0.0, vmax=1.0, cmap="RdYlGn")
            for a in range(len(sizes)):
                for b in range(n_on):
                    if math.isfinite(comp[a, b]):
                        ax.text(b, a, f"{comp[a, b]:.2f}", ha="center", va="center", fontsize=7)
            labels = ([f"{(bins[b] + bins[b + 1]) / 2:.0f}" for b in range(n_on)] if drawn
                      else [f"{x:g}" for x in bins])
            ax.set_xticks(range(n_on), labels, fontsize=7)
            ax.set_yticks(range(len(sizes)), [f"{s:.3g}" for s in sizes], fontsize=7)
            ax.set_title(f"{law}: {kind}", fontsize=9)
            ax.set_xlabel("fault onset [s]", fontsize=8)
            if j == 0:
                ax.set_ylabel("fault size (value)", fontsize=8)
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.8, label="survived (colour); completed (text)")
    fig.suptitle(title, fontsize=10)
    return _save(plt, fig, out_png)


def _in_bin(x: float, bins: np.ndarray, b: int) -> bool:
    last = b == len(bins) - 2
    return bins[b] <= x < bins[b + 1] or (last and x == bins[b + 1])


def plot_xtrack(rows: Sequence[dict[str, Any]], laws: Sequence[str], out_png: Path, title: str) -> Path:
    """Box plots per law of the cases' cross-track RMS and maximum, m."""
    plt = _pyplot()
    ran = [r for r in rows if not r["error"]]
    fig, axes = plt.subplots(1, 2, figsize=(3.0 + 1.2 * len(laws), 3.2))
    for ax, key, label in ((axes[0], "xtrack_rms_m", "cross-track RMS [m]"),
                           (axes[1], "xtrack_max_m", "cross-track max [m]")):
        data = [np.array([r[key] for r in ran if r["law"] == law and math.isfinite(r[key])]) for law in laws]
        ax.boxplot([d if d.size else np.array([math.nan]) for d in data], showfliers=True)
        ax.set_xticks(range(1, len(laws) + 1), list(laws), fontsize=8)
        ax.set_ylabel(label, fontsize=8)
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(plt, fig, out_png)


def _save(plt: Any, fig: Any, out_png: Path) -> Path:
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=80)
    plt.close(fig)
    return out_png
