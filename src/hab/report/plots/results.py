"""Figures of the evaluation: TWR50 against forecast score (paper Fig. 6) and trajectories (Fig. 7).

Pure binning is separate from drawing so that it can be tested on synthetic frames. Drawing uses
matplotlib's Agg backend and writes PNGs atomically.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from hab.core import geo
from hab.core.config import Config

if TYPE_CHECKING:
    from hab.evaluation.episodes import MonthData
from hab.core.io import atomic_path


@dataclass(frozen=True)
class Heatmap:
    """Episode counts on a (TWR50 bin, forecast score bin) grid; hidden bins are masked."""

    counts: np.ma.MaskedArray  # (n_twr_bins, n_fs_bins), rows = TWR50, columns = score
    fs_edges: NDArray[np.float64]
    twr_edges: NDArray[np.float64]
    n_used: int  # episodes in the shown bins
    n_scored: int  # episodes with a score above 0


def heatmap_counts(
    twr50: ArrayLike, fs: ArrayLike, n_bins: int = 10, min_count: int = 5
) -> Heatmap:
    """Bin episodes by forecast score (x) and TWR50 (y), both on [0, 1] in `n_bins` equal bins
    (the last bin closed), leaving out score-0 (and NaN) episodes and masking bins with fewer
    than `min_count` episodes."""
    twr = np.asarray(twr50, dtype=np.float64)
    score = np.asarray(fs, dtype=np.float64)
    keep = np.isfinite(score) & (score > 0) & np.isfinite(twr)
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    counts, _, _ = np.histogram2d(twr[keep], score[keep], bins=[edges, edges])
    masked = np.ma.masked_less(counts, min_count)
    return Heatmap(masked, edges, edges.copy(), int(masked.sum()) if masked.count() else 0, int(keep.sum()))


def _save(fig, path: str | Path) -> None:  # noqa: ANN001
    import matplotlib.pyplot as plt

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=130, bbox_inches="tight")
    plt.close(fig)


def _grid(n: int, ncols: int = 4):  # noqa: ANN202
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ncols = max(1, min(ncols, n))
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.2 * ncols + 1.0, 4.2 * nrows), squeeze=False,
                             layout="constrained")
    for ax in axes.ravel()[n:]:
        ax.set_visible(False)
    return fig, axes.ravel()[:n]


def plot_twr50_vs_score(
    frames: Mapping[str, pd.DataFrame],
    path: str | Path,
    n_bins: int = 10,
    min_count: int = 5,
    source: str = "offline",
) -> dict[str, Heatmap]:
    """One heatmap per month of the DQN episodes' TWR50 against forecast score (ERA5 / forecast
    cube), score-0 episodes left out and bins with fewer than `min_count` episodes hidden."""
    fig, axes = _grid(len(frames))
    maps: dict[str, Heatmap] = {}
    vmax = 1
    for df in frames.values():
        hm = heatmap_counts(df["twr50"], df["fs_forecast"], n_bins, min_count)
        vmax = max(vmax, int(hm.counts.max()) if hm.counts.count() else 1)
    mesh = None
    for ax, (month, df) in zip(axes, frames.items(), strict=True):
        hm = heatmap_counts(df["twr50"], df["fs_forecast"], n_bins, min_count)
        maps[month] = hm
        mesh = ax.pcolormesh(hm.fs_edges, hm.twr_edges, hm.counts, cmap="viridis", vmin=0, vmax=vmax)
        for i in range(hm.counts.shape[0]):
            for j in range(hm.counts.shape[1]):
                if not np.ma.is_masked(hm.counts[i, j]):
                    x = 0.5 * (hm.fs_edges[j] + hm.fs_edges[j + 1])
                    y = 0.5 * (hm.twr_edges[i] + hm.twr_edges[i + 1])
                    ax.text(x, y, int(hm.counts[i, j]), ha="center", va="center", fontsize=7, color="w")
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xlabel("forecast score (forecast cube)")
        ax.set_ylabel("TWR50")
        ax.set_title(f"{month}: {hm.n_used} of {len(df)} episodes shown", fontsize=10)
        ax.set_aspect("equal")
    if mesh is not None:
        fig.colorbar(mesh, ax=list(axes), shrink=0.8, label="episodes")
    fig.suptitle(f"DQN: TWR50 against forecast score (score 0 left out, bins < {min_count} hidden; {source} data)")
    _save(fig, path)
    return maps


def choose_trajectories(df: pd.DataFrame, k: int) -> NDArray[np.int64]:
    """Row positions of the `k` episodes with the highest TWR50 (ties: higher TWR25, then the
    lower seed), for the trajectory figure."""
    order = df.assign(_pos=np.arange(len(df))).sort_values(
        ["twr50", "twr25", "seed"], ascending=[False, False, True], kind="stable"
    )
    return order["_pos"].to_numpy()[:k].astype(np.int64)


def local_xy_km(lat: ArrayLike, lon: ArrayLike, lat0: ArrayLike, lon0: ArrayLike) -> tuple[NDArray, NDArray]:
    """East and north offsets (km) of (lat, lon) from (lat0, lon0): great-circle distance along
    the initial bearing (an azimuthal-equidistant view centred on the target)."""
    d = geo.haversine_km(lat0, lon0, lat, lon)
    b = np.radians(geo.bearing_deg(lat0, lon0, lat, lon))
    return d * np.sin(b), d * np.cos(b)


@dataclass(frozen=True)
class Trajectory:
    """One recorded flight: time (s since cube start) and position (deg, deg, m) per step, row 0
    the start, and its target and TWR50."""

    t_s: NDArray[np.float64]
    lat: NDArray[np.float64]
    lon: NDArray[np.float64]
    alt_m: NDArray[np.float64]
    target_lat: float
    target_lon: float
    twr50: float
    seed: int


def plot_trajectories(
    trajectories: Mapping[str, Sequence[Trajectory]],
    path: str | Path,
    radius_km: float = 50.0,
    arena_km: float = 150.0,
    alt_range_m: tuple[float, float] = (15000.0, 25000.0),
    source: str = "offline",
) -> None:
    """Per month, the chosen flights around their target (km east/north), coloured by altitude,
    with the `radius_km` circle and the arena square."""
    from matplotlib.collections import LineCollection

    fig, axes = _grid(len(trajectories))
    import matplotlib.pyplot as plt

    norm = plt.Normalize(alt_range_m[0] / 1000.0, alt_range_m[1] / 1000.0)
    lc = None
    half = arena_km / 2.0
    for ax, (month, flights) in zip(axes, trajectories.items(), strict=True):
        for tr in flights:
            x, y = local_xy_km(tr.lat, tr.lon, tr.target_lat, tr.target_lon)
            pts = np.stack([x, y], axis=1)
            segs = np.stack([pts[:-1], pts[1:]], axis=1)
            lc = LineCollection(segs, cmap="plasma", norm=norm, linewidths=1.2)
            lc.set_array(0.5 * (tr.alt_m[:-1] + tr.alt_m[1:]) / 1000.0)
            ax.add_collection(lc)
            ax.plot(x[0], y[0], "o", ms=4, color="k")
            ax.plot(x[-1], y[-1], "s", ms=4, color="k", mfc="w")
        th = np.linspace(0, 2 * np.pi, 200)
        ax.plot(radius_km * np.cos(th), radius_km * np.sin(th), "--", color="tab:green", lw=1, label=f"{radius_km:g} km")
        ax.plot([-half, half, half, -half, -half], [-half, -half, half, half, -half], ":", color="0.5", lw=0.8)
        ax.plot(0, 0, "*", ms=10, color="tab:red", label="target")
        ax.set_xlim(-half * 1.1, half * 1.1)
        ax.set_ylim(-half * 1.1, half * 1.1)
        ax.set_aspect("equal")
        ax.set_xlabel("east (km)")
        ax.set_ylabel("north (km)")
        twrs = ", ".join(f"{tr.twr50:.2f}" for tr in flights)
        ax.set_title(f"{month} (TWR50 {twrs})", fontsize=9)
        ax.legend(loc="lower right", fontsize=7)
    if lc is not None:
        fig.colorbar(lc, ax=list(axes), shrink=0.8, label="altitude (km)")
    fig.suptitle(f"DQN flights with high TWR50 (start o, end \u25a1; {source} data)")
    _save(fig, path)


# ---------------------------------------------------------------------------------------------
# Stage entry points
# ---------------------------------------------------------------------------------------------


def run_heatmaps(
    months: Sequence[str], eval_paths: Sequence[str | Path], out_path: str | Path, cfg: Config
) -> dict[str, Heatmap]:
    """Fig. 6 from one DQN evaluation file per month (in the order of `months`)."""
    from hab.evaluation.episodes import read_eval

    frames = {m: read_eval(p) for m, p in zip(months, eval_paths, strict=True)}
    return plot_twr50_vs_score(frames, out_path, cfg.eval.heatmap_bins, cfg.eval.heatmap_min_count, cfg.source)


def month_trajectories(
    data: MonthData, df: pd.DataFrame, cfg: Config, model_path: str | Path, rows: Sequence[int]
) -> list[Trajectory]:
    """Rerun the DQN on episodes `rows` (positions in the month's eval frame `df`) recording
    positions; the rerun reproduces the evaluated flights (a mismatch is an error)."""
    from hab.evaluation.episodes import record_flights

    month = data.month
    rows = np.asarray(rows, dtype=np.int64)
    tracks, metrics = record_flights("dqn", data, cfg, rows, model_path)
    want = df["twr50"].to_numpy()[rows]
    if not np.allclose(metrics["twr50"], want, atol=1e-6):
        raise ValueError(f"{month}: rerun TWR50 {metrics['twr50']} differs from the evaluation's {want}; "
                         "was the eval CSV made with another model or config?")
    return [
        Trajectory(tr.t, tr.lat, tr.lon, tr.alt, float(df["lat"].iloc[r]), float(df["lon"].iloc[r]),
                   float(df["twr50"].iloc[r]), int(df["seed"].iloc[r]))
        for tr, r in zip(tracks, rows, strict=True)
    ]


def run_trajectories(
    months: Sequence[str],
    eval_paths: Sequence[str | Path],
    model_paths: Sequence[str | Path],
    synthetic_paths: Sequence[str | Path],
    forecast_paths: Sequence[str | Path],
    out_path: str | Path,
    cfg: Config,
) -> dict[str, list[Trajectory]]:
    """Fig. 7: per month the DQN flights with the highest TWR50, drawn around their targets."""
    from hab.evaluation.episodes import MonthData, read_eval

    flights = {}
    for m, e, mp, s, f in zip(months, eval_paths, model_paths, synthetic_paths, forecast_paths, strict=True):
        df = read_eval(e)
        data = MonthData.load(m, s, f, cfg.winds.time_interpolation)
        flights[m] = month_trajectories(data, df, cfg, mp, choose_trajectories(df, cfg.eval.trajectories))
    s = cfg.sim
    plot_trajectories(flights, out_path, s.radius_km, s.arena_km, (s.altitude_min_m, s.altitude_max_m), cfg.source)
    return flights


def run_snapshot(
    months: Sequence[str],
    eval_paths: Sequence[str | Path],
    model_paths: Sequence[str | Path],
    synthetic_paths: Sequence[str | Path],
    forecast_paths: Sequence[str | Path],
    out_path: str | Path,
    cfg: Config,
) -> Trajectory:
    """Fig. 1: the simulator's renderer (`hab.sim.render.draw_episode`) on the DQN episode with
    the highest TWR50 over all months (rerun with its seed)."""
    from hab.evaluation.episodes import MonthData, read_eval

    frames = [read_eval(e) for e in eval_paths]
    best = max(
        ((m, int(choose_trajectories(df, 1)[0]), df) for m, df in zip(months, frames, strict=True)),
        key=lambda x: (x[2]["twr50"].iloc[x[1]], x[2]["twr25"].iloc[x[1]]),
    )
    month, row, df = best
    k = list(months).index(month)
    data = MonthData.load(month, synthetic_paths[k], forecast_paths[k], cfg.winds.time_interpolation)
    (tr,) = month_trajectories(data, df, cfg, model_paths[k], [row])
    draw_snapshot(data, tr, cfg, out_path, f"DQN, {month}, episode {tr.seed} ({cfg.source} data)")
    return tr


def draw_snapshot(data: MonthData, tr: Trajectory, cfg: Config, out_path: str | Path, title: str = "") -> None:
    """Draw one recorded flight with the simulator's Figure-1 renderer and write a PNG."""
    from hab.sim.render import draw_episode, new_figure

    fig = new_figure(size=(13.0, 6.0), dpi=110)
    traj = np.stack([tr.t_s, tr.lat, tr.lon, tr.alt_m], axis=1)
    draw_episode(fig, traj, (tr.target_lat, tr.target_lon), data.synthetic, data.forecast, cfg.sim, title=title)
    with atomic_path(out_path) as tmp:
        fig.savefig(tmp, format="png")


def plot_policies(table: pd.DataFrame, out_path: str | Path, source: str = "",
                  title: str = "Station keeping per month and policy") -> None:
    """TWR50 per month and policy on the counted episodes (the paper's protocol), with the 95 %
    intervals of `hab.evaluation.tables.policies_table` (or `other_years_table`), to the PNG `out_path`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    months = list(dict.fromkeys(table["month"]))
    policies = list(dict.fromkeys(table["policy"]))
    fig, ax = plt.subplots(figsize=(1.6 + 1.5 * len(months), 3.8))
    width = 0.8 / max(len(policies), 1)
    for j, pol in enumerate(policies):
        sub = table[table["policy"] == pol].set_index("month").reindex(months)
        x = np.arange(len(months)) + (j - (len(policies) - 1) / 2) * width
        mean = sub["counted_twr50_mean"].to_numpy(dtype=float)
        lo = mean - sub["counted_twr50_ci_lo"].to_numpy(dtype=float)
        hi = sub["counted_twr50_ci_hi"].to_numpy(dtype=float) - mean
        ax.bar(x, mean, width, label=pol, yerr=np.vstack([np.nan_to_num(lo), np.nan_to_num(hi)]), capsize=2)
    ax.set_xticks(np.arange(len(months)), months)
    ax.set_ylim(0.0, 1.05)
    ax.set_ylabel("mean TWR50, episodes with forecast score > 0")
    ax.grid(axis="y", alpha=0.3)
    # below the axes: inside, it hides July's bars, which reach 1
    label_lines = max(str(m).count("\n") for m in months) + 1  # below multi-line month labels
    ax.legend(fontsize=7, ncols=min(len(policies), 6), loc="upper center", bbox_to_anchor=(0.5, -0.08 * label_lines))
    if source:
        ax.set_title(f"{title} ({source} data; 95 % intervals)", fontsize=9)
    _save(fig, out_path)


def plot_policies_file(table_csv: str | Path, out_path: str | Path, source: str = "",
                       title: str = "Station keeping per month and policy") -> None:
    """Read `results/tables/policies.csv` (or `other_years.csv`) and draw `plot_policies`."""
    plot_policies(pd.read_csv(table_csv), out_path, source, title)


def plot_region_transfer(table: pd.DataFrame, out_path: str | Path, source: str = "") -> None:
    """`hab.evaluation.transfer.region_transfer_table` drawn as `plot_policies` draws Table 5, one group
    per month and flown region."""
    groups = table.assign(month=table["month"] + "\nin " + table["flown_in"])
    plot_policies(groups, out_path, source, title="Each region's models in every region")
