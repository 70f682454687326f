"""The paper's Figure 1 view of an episode (matplotlib, Agg): 3D trajectory over the arena with the
station circle, altitude over time, and the forecast and synthetic wind columns at the balloon.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from hab.core.config import SimConfig
from hab.core.geo import KM_PER_DEG_LAT
from hab.core.io import atomic_path
from hab.winds.lookup import ForecastWinds, SyntheticWinds


def local_km(lat: NDArray, lon: NDArray, lat0: float, lon0: float) -> tuple[NDArray, NDArray]:
    """East and north offsets (km) from (lat0, lon0), equirectangular (for drawing only)."""
    east = (np.asarray(lon) - lon0) * KM_PER_DEG_LAT * np.cos(np.radians(lat0))
    north = (np.asarray(lat) - lat0) * KM_PER_DEG_LAT
    return east, north


def columns_at(synthetic: SyntheticWinds, forecast: ForecastWinds, t_s: float, lat: float, lon: float) -> dict[str, NDArray]:
    """The forecast column (per level) and the synthetic column (per 250 m bin) at one point:
    altitude (m), speed (m/s) and the direction the wind blows toward (deg from north)."""
    fu, fv, fa = (a[0] for a in forecast.column(t_s, lat, lon))
    z = synthetic.alt_m
    su, sv = synthetic.wind(np.full(z.size, t_s), z, np.full(z.size, lat), np.full(z.size, lon))
    return {
        "forecast_alt": fa, "forecast_speed": np.hypot(fu, fv), "forecast_dir": np.degrees(np.arctan2(fu, fv)) % 360,
        "synthetic_alt": z, "synthetic_speed": np.hypot(su, sv), "synthetic_dir": np.degrees(np.arctan2(su, sv)) % 360,
    }


def draw_episode(
    fig: Figure,
    traj: NDArray[np.float64],
    target: tuple[float, float],
    synthetic: SyntheticWinds,
    forecast: ForecastWinds,
    cfg: SimConfig,
    title: str = "",
) -> Figure:
    """Draw an episode on `fig` (cleared). `traj` rows are (t s, lat deg, lon deg, alt m), first row the start."""
    fig.clf()
    t, lat, lon, alt = traj.T
    east, north = local_km(lat, lon, *target)
    hours = (t - t[0]) / 3600.0
    d = np.hypot(east, north)
    gs = fig.add_gridspec(2, 3, width_ratios=[1.6, 1, 1])
    ax3 = fig.add_subplot(gs[:, 0], projection="3d")
    half = cfg.arena_km / 2
    ring = np.linspace(0, 2 * np.pi, 181)
    zlo = cfg.altitude_min_m / 1000
    ax3.plot(cfg.radius_km * np.cos(ring), cfg.radius_km * np.sin(ring), zlo, color="tab:green", lw=1.5,
             label=f"{cfg.radius_km:.0f} km station")
    sq = np.array([[-half, -half], [half, -half], [half, half], [-half, half], [-half, -half]])
    ax3.plot(sq[:, 0], sq[:, 1], zlo, color="0.5", lw=0.8, ls="--", label=f"{cfg.arena_km:.0f} km arena")
    inside = d <= cfg.radius_km
    ax3.scatter(east, north, alt / 1000, c=np.where(inside, "tab:blue", "tab:red"), s=2, depthshade=False)
    ax3.plot(east, north, alt / 1000, color="0.3", lw=0.5)
    ax3.plot(east, north, np.full_like(east, zlo), color="0.7", lw=0.6)
    ax3.scatter([0], [0], [zlo], marker="*", s=120, color="gold", edgecolor="k", label="target")
    ax3.scatter(east[-1:], north[-1:], alt[-1:] / 1000, marker="o", s=40, color="k", label="balloon")
    lim = max(half, float(np.nanmax(np.abs(np.r_[east, north]))) * 1.05)
    ax3.set(xlim=(-lim, lim), ylim=(-lim, lim), zlim=(zlo, cfg.altitude_max_m / 1000),
            xlabel="east (km)", ylabel="north (km)", zlabel="altitude (km)")
    ax3.legend(loc="upper left", fontsize=7)
    twr = float(np.mean(inside[1:])) if len(inside) > 1 else float(inside[0])
    ax3.set_title(f"{title}\nTWR50 {twr:.0%} over {hours[-1]:.1f} h".strip(), fontsize=9)

    axa = fig.add_subplot(gs[0, 1:])
    axa.plot(hours, alt / 1000, color="tab:blue", lw=1)
    axa.fill_between(hours, zlo, cfg.altitude_max_m / 1000, where=inside, color="tab:green", alpha=0.15,
                     step="mid", label=f"within {cfg.radius_km:.0f} km")
    axa.set(xlabel="time (h)", ylabel="altitude (km)", ylim=(zlo - 0.3, cfg.altitude_max_m / 1000 + 0.3))
    axa.legend(fontsize=7, loc="upper right")
    axa.set_title("altitude profile", fontsize=9)

    col = columns_at(synthetic, forecast, float(t[-1]), float(lat[-1]), float(lon[-1]))
    axd = fig.add_subplot(gs[1, 1])
    axs = fig.add_subplot(gs[1, 2], sharey=axd)
    axd.plot(col["synthetic_dir"], col["synthetic_alt"] / 1000, ".", ms=3, color="tab:orange", label="synthetic")
    axd.plot(col["forecast_dir"], col["forecast_alt"] / 1000, "o-", ms=4, color="tab:purple", label="forecast")
    home = (np.degrees(np.arctan2(-east[-1], -north[-1])) % 360) if d[-1] > 0 else np.nan
    axd.axvline(home, color="tab:green", lw=1, ls=":", label="home")
    axd.set(xlim=(0, 360), xticks=[0, 90, 180, 270, 360], xlabel="wind toward (deg)", ylabel="altitude (km)")
    axs.plot(col["synthetic_speed"], col["synthetic_alt"] / 1000, ".", ms=3, color="tab:orange")
    axs.plot(col["forecast_speed"], col["forecast_alt"] / 1000, "o-", ms=4, color="tab:purple")
    axs.set(xlabel="wind speed (m/s)")
    for ax in (axd, axs):
        ax.axhline(alt[-1] / 1000, color="k", lw=0.8)
    axd.legend(fontsize=7, loc="lower right")
    axd.set_title("wind columns at the balloon", fontsize=9, loc="left")
    fig.tight_layout()
    return fig


def new_figure(size: tuple[float, float] = (12.0, 6.0), dpi: int = 80) -> Figure:
    """An Agg-backed figure (no display needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig


def episode_figure(traj: NDArray[np.float64], sim: object, i: int, cfg: SimConfig, fig: Figure | None = None) -> Figure:
    """Draw balloon `i` of a `BatchSimulator` (its recorded `traj`) on `fig` (a new Agg figure if None)."""
    fig = fig if fig is not None else new_figure()
    target = (float(sim.target_lat[i]), float(sim.target_lon[i]))
    return draw_episode(fig, traj, target, sim.synthetic, sim.forecast, cfg)


def figure_rgb(fig: Figure) -> NDArray[np.uint8]:
    """The figure as an (H, W, 3) uint8 array."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def save_frames(frames: list[NDArray[np.uint8]], path: str | Path, fps: float = 10.0) -> None:
    """Write frames as an animated GIF (or the last frame as PNG when `path` ends in .png), atomically."""
    from PIL import Image

    p = Path(path)
    if not frames:
        raise ValueError(f"{p}: no frames to write")
    with atomic_path(p) as tmp:
        images = [Image.fromarray(f) for f in frames]
        if p.suffix.lower() == ".gif":
            images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                           duration=int(1000 / fps), loop=0)
        else:
            images[-1].save(tmp, format="PNG")
