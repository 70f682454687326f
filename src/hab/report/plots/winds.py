"""Figures of the wind cubes: model variation by level (paper Appendix) and ERA5 / synthetic /
difference maps at one pressure level and date (paper Fig. 4)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from hab.core.io import atomic_path
from hab.winds.variation import compare_levels, snapshot_index, variation_stats


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | Path) -> None:
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)


def plot_model_variation(table: pd.DataFrame, path: str | Path) -> None:
    """Mean and SD of the angular difference (deg) and of the speed difference (m/s) by pressure
    level (hPa), one column of panels per month, to the PNG `path` (atomic)."""
    plt = _pyplot()
    months = list(dict.fromkeys(table["month"]))
    if not months:
        raise ValueError("model variation table is empty: nothing to plot")
    # One shared level axis (by decreasing pressure, upward); a level a month lacks stays empty.
    all_levels = sorted(set(table["level_hpa"]), reverse=True)
    position = {lv: i for i, lv in enumerate(all_levels)}
    labels = [f"{lv:g}" for lv in all_levels]
    ticks = np.arange(len(all_levels))
    fig, axes = plt.subplots(2, len(months), figsize=(3.6 * len(months), 6.4), squeeze=False, sharey=True)
    for j, month in enumerate(months):
        rows = table[table["month"] == month]
        y = np.array([position[lv] for lv in rows["level_hpa"]])
        ax = axes[0, j]
        ax.barh(y - 0.2, rows["mean_angle_deg"], height=0.4, color="tab:blue", label="mean")
        ax.barh(y + 0.2, rows["sd_angle_deg"], height=0.4, color="tab:orange", label="SD")
        ax.set_xlim(0, 180)
        ax.set_title(month)
        ax.set_xlabel("angular difference (deg)")
        ax = axes[1, j]
        ax.errorbar(rows["mean_speed_diff_ms"], y, xerr=rows["sd_speed_diff_ms"], fmt="o", color="black", capsize=3)
        ax.axvline(0.0, color="grey", lw=0.8)
        ax.set_xlabel("speed difference, synthetic - ERA5 (m/s)")
        for ax in axes[:, j]:
            ax.set_yticks(ticks, labels)
            ax.set_ylim(-0.6, len(all_levels) - 0.4)
            ax.grid(axis="x", alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("pressure level (hPa)")
    axes[0, 0].legend(loc="lower right", fontsize=8)
    fig.suptitle("ERA5 vs synthetic winds: mean and SD over each month's grid points and times")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def plot_level_maps(
    synthetic: xr.Dataset,
    forecast: xr.Dataset,
    real_time: str | pd.Timestamp,
    level_hpa: float,
    path: str | Path,
    stride: int = 4,
) -> dict[str, float | int]:
    """ERA5, synthetic (at the level's true altitude) and their angular difference as maps at
    `level_hpa` on `real_time` (UTC), to the PNG `path`; returns that snapshot's statistics.

    Colour: wind speed (m/s) for the two models, angle between them (deg) for the difference;
    arrows every `stride` cells. Points where the level lies outside the synthetic altitude range
    are greyed out and left out of the statistics.
    """
    plt = _pyplot()
    levels = forecast["level"].values
    k = int(np.flatnonzero(np.isclose(levels, level_hpa))[0]) if np.isclose(levels, level_hpa).any() else None
    if k is None:
        raise ValueError(f"forecast cube has no {level_hpa:g} hPa level (has {levels.tolist()})")
    t = snapshot_index(forecast, real_time)
    cmp = compare_levels(synthetic.isel(time=[t]), forecast.isel(time=[t]))
    sel = (0, k)
    inside = cmp.inside[sel]
    stats = variation_stats(cmp.angle_deg[sel], cmp.speed_diff_ms[sel], inside)
    lat = forecast["latitude"].values
    lon = forecast["longitude"].values
    fields = [
        ("ERA5", cmp.u_fc[sel], cmp.v_fc[sel]),
        ("synthetic", np.where(inside, cmp.u_syn[sel], np.nan), np.where(inside, cmp.v_syn[sel], np.nan)),
    ]
    vmax = float(np.nanmax([np.nanmax(np.hypot(u, v)) for _, u, v in fields]))
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.6), sharey=True)
    sl = (slice(None, None, stride), slice(None, None, stride))
    lon2, lat2 = np.meshgrid(lon, lat)
    for ax, (name, u, v) in zip(axes[:2], fields, strict=True):
        mesh = ax.pcolormesh(lon, lat, np.hypot(u, v), cmap="viridis", vmin=0.0, vmax=vmax, shading="nearest")
        ax.quiver(lon2[sl], lat2[sl], u[sl], v[sl], color="white", scale_units="inches", scale=40.0, width=0.003)
        ax.set_title(f"{name} at {level_hpa:g} hPa")
        fig.colorbar(mesh, ax=ax, label="wind speed (m/s)")
    angle = np.where(inside, cmp.angle_deg[sel], np.nan)
    mesh = axes[2].pcolormesh(lon, lat, angle, cmap="magma", vmin=0.0, vmax=180.0, shading="nearest")
    fig.colorbar(mesh, ax=axes[2], label="angle between the winds (deg)")
    axes[2].set_title(
        f"angle {stats['mean_angle_deg']:.1f} +/- {stats['sd_angle_deg']:.1f} deg; "
        f"speed diff {stats['mean_speed_diff_ms']:+.1f} +/- {stats['sd_speed_diff_ms']:.1f} m/s",
        fontsize=10,
    )
    for ax in axes:
        ax.set_facecolor("0.8")
        ax.set_xlabel("longitude (deg E)")
        ax.set_aspect(1.0 / np.cos(np.radians(lat.mean())))
    axes[0].set_ylabel("latitude (deg N)")
    when = pd.Timestamp(forecast["real_time"].values[t]).strftime("%Y-%m-%d %H:%M UTC")
    fig.suptitle(f"ERA5 and synthetic winds at {level_hpa:g} hPa on {when}")
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)
    return stats
