"""The plan of the raw downloads: what `snakemake raw` would ask of each service, and what is on disk.

No network: everything follows from the config (months, region, levels, hours, stations, service)
and from the files under the working directory. Per month: the CDS request and its size in
fields (levels x variables x hours x days) against the CDS limit per request, an estimate of the
netCDF size, and whether the month is already downloaded, held (`era5.files`) or still to get;
per sounding service: how many requests the months cost (uwyo: stations x ascents; iastate:
ascent times, all stations in one request; igra2: one period-of-record file per station, for all
months at once), how many ascents are already on disk, and the time the requests take at the
configured spacing (`soundings.request_delay_s`; a lower bound: it leaves out response times).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hab.core.config import Config
from hab.core.months import month_times
from hab.sources import era5, soundings, store

# The CDS refuses a request whose cost exceeds a limit; for ERA5 the cost is the number of fields
# (one variable at one level and one time). The new CDS (2024-) reports "Request too large. Cost
# 64512 over 60000 limit" (a 2025 user report quoted in daniloceano/ATMOS-BUD issue 7 on GitHub);
# the legacy CDS said "Requesting 975024 items, limit is 120000" (eWaterCycle/era5cli issue 46).
# We assume the smaller, current one. The CDS "live limits" page is the authority and may change.
CDS_FIELD_LIMIT = 60_000
BYTES_PER_VALUE = 4  # float32 values in the CDS netCDF (before its compression: an upper bound)
SERVICES = ("uwyo", "iastate", "igra2")
# A period-of-record zip of a long-running US station is tens of MB: the recorded response for
# USM00070026 (Utqiagvik) announces 84 079 727 bytes (tests/fixtures/igra2/igra2_sounding.yaml).
IGRA2_POR_MB = 84.0


@dataclass(frozen=True)
class Era5Month:
    """One month's CDS request: fields, grid points, estimated MB, and what is on disk."""

    month: str
    fields: int
    points: int
    megabytes: float
    state: str  # "held <path>", "on disk", "in store", "to download"
    key: str


@dataclass(frozen=True)
class ServicePlan:
    """The requests a sounding service needs for all months, and their time at the spacing."""

    service: str
    requests: int
    per_month: int  # mean over the months (0: one download serves every month)
    hours: float
    note: str


@dataclass
class RawPlan:
    """The whole plan (see `raw_plan`)."""

    months: list[str]
    stations: int
    ascents_per_month: dict[str, int]
    era5: list[Era5Month]
    services: list[ServicePlan]
    service: str
    request_delay_s: float
    soundings_on_disk: dict[str, int] = field(default_factory=dict)
    igra2_in_store: int = 0


def grid_points(cfg: Config) -> int:
    """Grid points of the region on the configured ERA5 grid (inclusive edges)."""
    r, g = cfg.region, cfg.era5.grid_deg
    n_lat = int(np.floor((r.lat_max - r.lat_min) / g + 1e-9)) + 1
    n_lon = int(np.floor((r.lon_max - r.lon_min) / g + 1e-9)) + 1
    return n_lat * n_lon


def request_fields(request: dict) -> int:
    """The number of fields of a CDS request: levels x variables x hours x days (x months, years)."""
    n = 1
    for key in ("variable", "pressure_level", "time", "day", "month", "year"):
        n *= len(request.get(key, [None]))
    return n


def _era5_state(cfg: Config, month: str, root: Path) -> str:
    from hab.sources.raw import era5_store_entry

    if month in cfg.era5.files:
        return f"held {cfg.era5.files[month]}"
    out = root / f"data/raw/era5/{month}.nc"
    if cfg.source != "real":
        return "on disk (offline)" if out.is_file() else "to build (offline)"
    if era5_store_entry(cfg, month, root / store.STORE_DIR).is_file():
        return "in store"
    if out.is_file():  # not derived from this request's entry: offline, or downloaded before the store
        return "to download (data/raw/era5 holds another file: hab raw adopt-era5 if it is this request's)"
    return "to download"


def _ascents_on_disk(cfg: Config, month: str, root: Path) -> int:
    """Ascents of `month` on disk that this config's source made (another source's do not count)."""
    from hab.sources.raw import PROVENANCE, provenance

    folder = root / f"data/raw/soundings/{month}"
    marker = folder / PROVENANCE
    if marker.is_file() and marker.read_text() != provenance(cfg):
        return 0
    n = 0
    for t in month_times(month, cfg.soundings.hours_utc):
        for s in cfg.stations:
            done = (soundings.ascent_path(folder, s.id, t), soundings.missing_path(folder, s.id, t),
                    soundings.rejected_path(folder, s.id, t))
            if any(p.exists() for p in done):
                n += 1
    return n


def raw_plan(cfg: Config, root: str | Path = ".") -> RawPlan:
    """The plan of `cfg`'s raw downloads, with what is already under `root` (the working directory)."""
    from hab.sources.igra2 import igra2_id
    from hab.sources.raw import era5_request

    root = Path(root)
    points = grid_points(cfg)
    months = list(cfg.months)
    per_month = {m: len(month_times(m, cfg.soundings.hours_utc)) for m in months}
    rows = []
    for m in months:
        req = era5.request_for_month(cfg, m)
        n = request_fields(req)
        rows.append(Era5Month(m, n, points, n * points * BYTES_PER_VALUE / 1e6, _era5_state(cfg, m, root),
                              store.request_key(era5_request(cfg, m))))
    n_st = len(cfg.stations)
    times = sum(per_month.values())
    d = cfg.soundings.request_delay_s
    n_months = max(len(months), 1)
    services = [
        ServicePlan("uwyo", n_st * times, round(n_st * times / n_months), n_st * times * d / 3600,
                    "one request per station and ascent"),
        ServicePlan("iastate", times, round(times / n_months), times * d / 3600,
                    "one request per ascent time, all stations in it"
                    + ("" if n_st > 1 else " (the station's own request: one station configured)")),
        ServicePlan("igra2", n_st, 0, n_st * d / 3600,
                    f"one period-of-record zip per station for every month (~{IGRA2_POR_MB:.0f} MB each "
                    f"for a long record: ~{n_st * IGRA2_POR_MB / 1000:.1f} GB to download)"),
    ]
    on_disk = {m: _ascents_on_disk(cfg, m, root) for m in months}
    in_store = 0
    for s in cfg.stations:
        try:
            sid = igra2_id(s, cfg.soundings.igra2_ids)
        except ValueError:
            continue
        if store.entry_path("igra2", f"{sid}-data", ".txt.zip", root / store.STORE_DIR).is_file():
            in_store += 1
    return RawPlan(months, n_st, per_month, rows, services, cfg.soundings.service, d, on_disk, in_store)


def format_plan(plan: RawPlan) -> str:
    """The plan as text tables (what `hab raw plan` prints and the raw_plan rule writes)."""
    lines = [f"raw data plan: {len(plan.months)} month(s) {', '.join(plan.months)}; {plan.stations} station(s); "
             f"soundings service {plan.service}; request spacing {plan.request_delay_s:g} s", "",
             f"ERA5 (one CDS request per month; limit assumed {CDS_FIELD_LIMIT:,} fields per request)",
             f"{'month':8} {'fields':>7} {'of limit':>8} {'points':>7} {'est. MB':>8}  state"]
    for r in plan.era5:
        flag = "" if r.fields <= CDS_FIELD_LIMIT else "  OVER THE LIMIT: split the request"
        lines.append(f"{r.month:8} {r.fields:7d} {r.fields / CDS_FIELD_LIMIT:8.1%} {r.points:7d} {r.megabytes:8.1f}  "
                     f"{r.state}{flag}")
    total_mb = sum(r.megabytes for r in plan.era5)
    todo = sum(r.state.startswith("to download") for r in plan.era5)
    lines.append(f"fields = levels x variables x hours x days; est. MB = fields x points x {BYTES_PER_VALUE} B "
                 f"(float32, before compression). Total {total_mb:.0f} MB; {todo} month(s) to download "
                 "(CDS queue time is not estimated)")
    lines += ["", "Soundings (requests for all months; time at the configured spacing, response times excluded)",
              f"{'service':8} {'requests':>9} {'mean/month':>10} {'hours':>7}  how"]
    for s in plan.services:
        mark = " *" if s.service == plan.service else ""
        per = f"{s.per_month:10d}" if s.per_month else f"{'-':>10}"
        lines.append(f"{s.service:8} {s.requests:9d} {per} {s.hours:7.2f}  {s.note}{mark}")
    lines.append("(* the configured service)")
    wanted = {m: n * plan.stations for m, n in plan.ascents_per_month.items()}
    lines += ["", "Ascents on disk (.csv, .missing or .rejected, made by the configured source) of those the months need"]
    lines += [f"  {m}: {plan.soundings_on_disk.get(m, 0)} of {wanted[m]}" for m in plan.months]
    lines.append(f"  IGRA2 period-of-record files in the store: {plan.igra2_in_store} of {plan.stations}")
    return "\n".join(lines) + "\n"
