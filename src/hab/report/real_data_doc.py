"""The generated block of docs/real-data.md: the real-data check's tables as markdown.

``python -m hab.report.real_data_doc`` (after ``snakemake -c2 real_check``) rewrites the part of
docs/real-data.md between ``<!-- real-check:begin -->`` and ``<!-- real-check:end -->`` from
results/tables/{real_pages,offline_vs_real,era5_vs_radiosonde}.csv, naming the commit.
"""

from __future__ import annotations

import argparse
import subprocess
from pathlib import Path

import pandas as pd

from hab.core.io import write_bytes_atomic
from hab.report.readme import replace_block
from hab.score.climatology import STATISTICS
from hab.score.era5_check import tolerance_check

BEGIN = "<!-- real-check:begin -->"
END = "<!-- real-check:end -->"
MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")


def _fmt(x: float) -> str:
    return "" if pd.isna(x) else (f"{x:.2f}" if abs(x) < 10 else f"{x:.1f}")


def pages_markdown(pages: pd.DataFrame) -> str:
    """One row per page: ascents on it, used, rejected (with reasons) and skipped (with reasons)."""
    lines = ["| page | ascents | used | rejected | skipped |", "|---|---|---|---|---|"]
    for r in pages.itertuples():
        rej = f"{r.rejected}" + (f" ({r.rejected_reasons})" if isinstance(r.rejected_reasons, str) else "")
        skip = f"{r.skipped}" + (f" ({r.skipped_reasons})" if isinstance(r.skipped_reasons, str) else "")
        lines.append(f"| {r.page} | {r.ascents} | {r.used} | {rej} | {skip} |")
    lines.append(f"| all | {pages['ascents'].sum()} | {pages['used'].sum()} | {pages['rejected'].sum()} | "
                 f"{pages['skipped'].sum()} |")
    return "\n".join(lines)


def compare_markdown(compare: pd.DataFrame) -> str:
    """Statistic x month: the real range over the years [min, max] (median) and the offline value,
    marked "out" where it lies outside the range."""
    out = []
    for station, g in compare.groupby("station"):
        months = sorted(g["month"].astype(int).unique())
        head = "| statistic | " + " | ".join(f"{MONTHS[m - 1]} real [min, max] (median) | offline" for m in months) + " |"
        lines = [f"Station {station}, {int(g['real_years'].max())} years:", "", head,
                 "|---|" + "---|---|" * len(months)]
        for stat in [s for s in STATISTICS if s in set(g["statistic"])]:
            cells = []
            for m in months:
                r = g[(g["statistic"] == stat) & (g["month"].astype(int) == m)]
                if r.empty:
                    cells += ["", ""]
                    continue
                r = r.iloc[0]
                cells.append(f"[{_fmt(r.real_min)}, {_fmt(r.real_max)}] ({_fmt(r.real_median)})")
                cells.append(_fmt(r.offline) + ("" if bool(r.inside) else " **out**"))
            lines.append(f"| {stat} | " + " | ".join(cells) + " |")
        inside = int(g["inside"].astype(bool).sum())
        lines += ["", f"{inside} of {len(g)} offline values inside the real range."]
        out.append("\n".join(lines))
    return "\n\n".join(out)


def era5_markdown(era5: pd.DataFrame) -> str:
    """Per station (real, and offline where there is one): the mean |direction difference| (deg) per
    band and the zero-score shares, by month."""
    keep = era5[era5["statistic"].isin(["angle_mean", "score_zero_era5", "score_zero_radiosonde"])].copy()
    keep["row"] = keep["statistic"].where(keep["statistic"] != "angle_mean", "angle " + keep["band"])
    keep["m"] = pd.to_datetime(keep["month"]).dt.month
    months = sorted(keep["m"].unique())
    order = list(dict.fromkeys(keep["row"]))
    lines = ["| station | source | statistic | " + " | ".join(MONTHS[m - 1] for m in months) + " |",
             "|---|---|---|" + "---|" * len(months)]
    for (station, source), g in keep.groupby(["station", "source"], sort=True):
        table = g.pivot_table(index="row", columns="m", values="value")
        for row in [r for r in order if r in table.index]:
            lines.append(f"| {station} | {source} | {row} | "
                         + " | ".join(_fmt(table.loc[row].get(m)) for m in months) + " |")
    return "\n".join(lines)


def tolerance_markdown(era5: pd.DataFrame, months: tuple[int, ...] = (1, 4, 7, 10)) -> str:
    """The offline counterpart against the real values within tolerance (`tolerance_check`), per station,
    over `months` (the demo's): counts, and the misses."""
    check = tolerance_check(era5)
    check = check[pd.to_datetime(check["month"]).dt.month.isin(months)]
    lines = []
    for station, g in check.groupby("station"):
        tol = ", ".join(f"{s} {t:.3g}" for s, t in g.groupby("statistic")["tolerance"].first().items())
        lines.append(f"{station}, months {', '.join(MONTHS[m - 1] for m in months)}: {int(g['within'].sum())} of "
                     f"{len(g)} offline values within tolerance ({tol}).")
        miss = g[~g["within"]]
        if len(miss):
            lines += ["", "| month | statistic | band | real | offline | tolerance |", "|---|---|---|---|---|---|"]
            lines += [f"| {r.month} | {r.statistic} | {r.band} | {_fmt(r.real)} | {_fmt(r.offline)} | {_fmt(r.tolerance)} |"
                      for r in miss.itertuples()]
    return "\n".join(lines)


def doc_block(tables_dir: str | Path, commit: str) -> str:
    """The whole generated block, markers included."""
    t = Path(tables_dir)
    pages = pd.read_csv(t / "real_pages.csv")
    compare = pd.read_csv(t / "offline_vs_real.csv")
    era5 = pd.read_csv(t / "era5_vs_radiosonde.csv")
    return "\n".join([
        BEGIN,
        f"*Written by `python -m hab.report.real_data_doc` from `snakemake -c2 real_check` at commit `{commit}`; "
        "do not edit by hand.*", "",
        "### Every ascent of the pages", "", pages_markdown(pages), "",
        "### The offline source against the real soundings", "", compare_markdown(compare), "",
        "### ERA5 against radiosonde, 2023", "", era5_markdown(era5), "",
        "### The offline counterpart within tolerance", "", tolerance_markdown(era5),
        END,
    ])


def main(argv: list[str] | None = None) -> None:
    """Rewrite docs/real-data.md's generated block from results/tables/."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--tables", default="results/tables")
    p.add_argument("--doc", default="docs/real-data.md")
    args = p.parse_args(argv)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    doc = Path(args.doc)
    text = replace_block(doc.read_text(), doc_block(args.tables, commit or "unknown"), str(doc), BEGIN, END)
    write_bytes_atomic(doc, text.encode())
    print(f"rewrote the real-check block of {doc}")


if __name__ == "__main__":
    main()
