"""Readable HTML views of the results tables for `snakemake --report`, the paper's values beside.

Snakemake shows an `.html` report item inline, a `.csv` only as a download; so each
`results/tables/{name}.csv` becomes one self-contained HTML page (`render_table`). The rendering
is generic, so new or renamed columns need no change here:

- columns named `X_mean`, `X_sd`, `X_ci_lo`, `X_ci_hi`, `X_n` form one group `X`, shown as one
  cell "mean ± sd [ci_lo, ci_hi] (n = n)"; every other column is a group of its own;
- with `month` and `policy` columns, each group is pivoted month x policy (one table per group);
  otherwise one table with the identifier columns (`month`, `seed`, `level_hpa`) first, turned
  (one column per month, one row per group) when it is wide and short;
- the paper's value (`src/hab/data/paper_values.yaml`, by the paper's table number) goes in a
  "paper" column beside the measured group it matches, per month.

The page also carries the CSV itself as a download link, so nothing of the table is lost.
"""

from __future__ import annotations

import base64
import html
import importlib.resources
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from hab.core.io import write_text_atomic

PAPER_VALUES = Path(str(importlib.resources.files("hab") / "data" / "paper_values.yaml"))
ID_COLUMNS = ("month", "seed", "level_hpa")
PIVOT_COLUMN = "policy"
PARTS = ("mean", "sd", "ci_lo", "ci_hi", "n")
# A table with more displayed columns than this, and no more rows, is shown turned (rows <-> columns).
WIDE_COLUMNS = 8


@dataclass(frozen=True)
class PaperTable:
    """One table of the paper: its number, title, the results CSV it matches, and its values.

    `beside` maps a paper value key to the measured column groups it may stand beside (the first
    one present is used); `values` maps month (YYYY-MM) -> key -> a number or {mean, sd}.
    """

    number: int
    title: str
    csv: str
    beside: dict[str, tuple[str, ...]]
    values: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass(frozen=True)
class Group:
    """A displayed column: `name` and the CSV column of each part (`value`, or some of PARTS)."""

    name: str
    parts: dict[str, str]


def read_paper_values(path: str | Path = PAPER_VALUES) -> dict[str, PaperTable]:
    """The paper's tables by results-table name (e.g. "twr50"); ValueError naming the file and key if malformed."""
    p = Path(path)
    try:
        data = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ValueError(f"paper values {p}: cannot be read ({exc})") from None
    tables = data.get("tables") if isinstance(data, dict) else None
    if not isinstance(tables, dict):
        raise ValueError(f"paper values {p}: expected a mapping 'tables' of table number -> table")
    out: dict[str, PaperTable] = {}
    for number, t in tables.items():
        where = f"paper values {p}: tables.{number}"
        if not isinstance(t, dict):
            raise ValueError(f"{where}: expected a mapping")
        missing = [k for k in ("title", "csv", "beside", "values") if k not in t]
        if missing:
            raise ValueError(f"{where}: missing key(s) {missing}")
        beside = {str(k): tuple(v) for k, v in t["beside"].items()}
        for month, row in t["values"].items():
            unknown = sorted(set(row) - set(beside))
            if unknown:
                raise ValueError(f"{where}.values.{month}: key(s) {unknown} are not in 'beside' {sorted(beside)}")
        out[str(t["csv"])] = PaperTable(int(number), str(t["title"]), str(t["csv"]), beside,
                                        {str(m): dict(v) for m, v in t["values"].items()})
    return out


def column_groups(columns: Sequence[str], skip: Sequence[str] = ()) -> list[Group]:
    """The displayed groups of `columns` in CSV order (see the module docstring), leaving out `skip`."""
    groups: dict[str, dict[str, str]] = {}
    for c in columns:
        if c in skip:
            continue
        base, part = c, "value"
        for suffix in PARTS:
            if c.endswith(f"_{suffix}") and len(c) > len(suffix) + 1:
                base, part = c[: -len(suffix) - 1], suffix
                break
        groups.setdefault(base, {})[part] = c
    out = []
    for name, parts in groups.items():
        if "value" in parts and len(parts) > 1:
            if "mean" in parts:  # a column named like a group's base stays apart
                out.append(Group(parts["value"], {"value": parts.pop("value")}))
            else:  # `x` with `x_ci_lo`, `x_ci_hi` (or `x_sd`): `x` is the estimate
                parts["mean"] = parts.pop("value")
        if len(parts) == 1 and "mean" not in parts and "value" not in parts:
            (part, col), = parts.items()  # e.g. a lone `x_sd` or `x_n`: show it as its own column
            out.append(Group(col, {"value": col}))
        elif parts:
            out.append(Group(name, parts))
    return out


def format_number(value: Any, column: str = "") -> str:
    """A number as a short readable string ("–" for missing); percent columns get a % sign."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, str):
        return value
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, (int, np.integer)):  # counts (pandas reads integer columns as int64)
        return f"{int(value):,}" if abs(int(value)) >= 10000 else str(int(value))
    v = float(value)
    if column.endswith("_pct"):
        return f"{v:.1f} %" if abs(v) >= 10 else f"{v:.2f} %"
    if abs(v) >= 1000:
        return f"{v:,.0f}"
    if abs(v) >= 10:
        return f"{v:.1f}"
    return f"{v:.3f}"


def format_cell(row: Mapping[str, Any], group: Group) -> str:
    """One group's cell: "mean ± sd [ci_lo, ci_hi] (n = n)" from the parts present in `row`."""
    p = group.parts
    if "value" in p:
        return format_number(row.get(p["value"]), p["value"])
    text = format_number(row.get(p["mean"]), p["mean"]) if "mean" in p else ""
    if "sd" in p:
        text += f" ± {format_number(row.get(p['sd']), p['sd'])}"
    if "ci_lo" in p or "ci_hi" in p:
        lo = format_number(row.get(p.get("ci_lo", "")), p.get("ci_lo", ""))
        hi = format_number(row.get(p.get("ci_hi", "")), p.get("ci_hi", ""))
        if not (lo == "–" and hi == "–"):
            text += f" [{lo}, {hi}]"
    if "n" in p:
        text += f" (n = {format_number(row.get(p['n']), p['n'])})"
    return text.strip()


def format_paper(value: Any, key: str) -> str:
    """A paper value (a number or {mean, sd}) as printed in the paper's table."""
    if isinstance(value, dict):
        sd = f" ± {value['sd']:g}" if "sd" in value else ""
        return f"{value['mean']:g}{sd}"
    return f"{value:g} %" if key.endswith("_pct") else f"{value:g}"


def paper_columns(groups: Sequence[Group], paper: PaperTable | None) -> dict[str, str]:
    """Measured group name -> the paper value key to show beside it (the first listed group present)."""
    if paper is None:
        return {}
    names = [g.name for g in groups]
    out = {}
    for key, candidates in paper.beside.items():
        for c in candidates:
            if c in names:
                out[c] = key
                break
    return out


def _th(text: str, cls: str = "") -> str:
    return f'<th{f" class={chr(34)}{cls}{chr(34)}" if cls else ""}>{html.escape(text)}</th>'


def _td(text: str, cls: str = "") -> str:
    return f'<td{f" class={chr(34)}{cls}{chr(34)}" if cls else ""}>{html.escape(text)}</td>'


def _plain_table(df: pd.DataFrame, ids: list[str], groups: list[Group], beside: dict[str, str],
                 paper: PaperTable | None) -> str:
    head = [_th(c) for c in ids]
    for g in groups:
        head.append(_th(g.name))
        if g.name in beside:
            head.append(_th(f"paper (Table {paper.number})", "paper"))
    rows = []
    for rec in df.to_dict("records"):
        cells = [_td(format_number(rec[c], c), "id") for c in ids]
        for g in groups:
            cells.append(_td(format_cell(rec, g)))
            if g.name in beside:
                value = paper.values.get(str(rec.get("month")), {}).get(beside[g.name])
                cells.append(_td(format_paper(value, beside[g.name]) if value is not None else "–", "paper"))
        rows.append(f"<tr>{''.join(cells)}</tr>")
    return f"<table><thead><tr>{''.join(head)}</tr></thead><tbody>{''.join(rows)}</tbody></table>"


def _transposed_table(df: pd.DataFrame, ids: list[str], groups: list[Group], beside: dict[str, str],
                      paper: PaperTable | None) -> str:
    """One column per row of `df` (labelled by its ids), one row per group, the paper's row under its group."""
    records = df.to_dict("records")
    head = _th(" / ".join(ids)) + "".join(_th(" ".join(format_number(r[c], c) for c in ids)) for r in records)
    body = []
    for g in groups:
        body.append(f"<tr>{_td(g.name, 'id')}{''.join(_td(format_cell(r, g)) for r in records)}</tr>")
        if g.name in beside:
            cells = []
            for r in records:
                value = paper.values.get(str(r.get("month")), {}).get(beside[g.name])
                cells.append(_td(format_paper(value, beside[g.name]) if value is not None else "–", "paper"))
            body.append(f"<tr>{_td(f'paper (Table {paper.number})', 'id paper')}{''.join(cells)}</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _pivot_tables(df: pd.DataFrame, ids: list[str], groups: list[Group]) -> str:
    policies = list(dict.fromkeys(df[PIVOT_COLUMN].astype(str)))
    keys = list(dict.fromkeys(tuple(r) for r in df[ids].astype(str).itertuples(index=False)))
    by_key = {(tuple(str(rec[c]) for c in ids), str(rec[PIVOT_COLUMN])): rec for rec in df.to_dict("records")}
    out = []
    for g in groups:
        head = "".join(_th(c) for c in ids) + "".join(_th(p) for p in policies)
        body = []
        for k in keys:
            cells = [_td(v, "id") for v in k]
            for p in policies:
                rec = by_key.get((k, p))
                cells.append(_td(format_cell(rec, g) if rec is not None else "–"))
            body.append(f"<tr>{''.join(cells)}</tr>")
        out.append(f"<h3>{html.escape(g.name)}</h3><table><thead><tr>{head}</tr></thead>"
                   f"<tbody>{''.join(body)}</tbody></table>")
    return "\n".join(out)


STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 1.2em; color: #1d2430; }
h2 { font-size: 1.15em; margin: 0 0 .3em; } h3 { font-size: 1em; margin: 1.2em 0 .3em; font-family: monospace; }
p.caption { max-width: 60em; margin: .2em 0 .8em; color: #3b4452; }
table { border-collapse: collapse; margin: .3em 0 .6em; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid #c9ced6; padding: .25em .6em; text-align: right; white-space: nowrap; }
th { background: #eef1f5; font-weight: 600; } td.id { text-align: left; font-weight: 600; }
td.id.paper { font-weight: 400; }
.paper { background: #fbf6e6; color: #6b5a1e; font-style: italic; }
p.note { font-size: .85em; color: #5c6573; }
"""


def table_html(df: pd.DataFrame, name: str, title: str, caption: str = "", paper: PaperTable | None = None,
               csv_text: str | None = None) -> str:
    """The HTML page of one results table (see the module docstring)."""
    ids = [c for c in ID_COLUMNS if c in df.columns]
    pivot = PIVOT_COLUMN in df.columns and "month" in df.columns
    skip = [*ids, PIVOT_COLUMN] if pivot else ids
    groups = column_groups(list(df.columns), skip=skip)
    beside = {} if pivot else paper_columns(groups, paper)
    if pivot:
        body = _pivot_tables(df, ids, groups)
    elif len(groups) + len(beside) > WIDE_COLUMNS and len(df) <= WIDE_COLUMNS:
        body = _transposed_table(df, ids, groups, beside, paper)  # wide and short (e.g. Table 5): turned
    else:
        body = _plain_table(df, ids, groups, beside, paper)
    notes = []
    if beside:
        notes.append(f'<span class="paper">Shaded italic</span>: the paper\'s Table {paper.number} '
                     f'("{html.escape(paper.title)}", real SW USA data, 2023) beside the measured values.')
    notes.append("Cells read mean ± SD [95 % CI] (n = count) where the CSV has those columns.")
    if csv_text is not None:
        data = base64.b64encode(csv_text.encode()).decode()
        notes.append(f'<a download="{html.escape(name)}.csv" href="data:text/csv;base64,{data}">'
                     f"Download {html.escape(name)}.csv</a> (every column, full precision).")
    return (f"<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{STYLE}</style></head><body><h2>{html.escape(title)}</h2>"
            + (f'<p class="caption">{html.escape(caption)}</p>' if caption else "")
            + body + "".join(f'<p class="note">{n}</p>' for n in notes) + "</body></html>\n")


def render_table(csv_path: str | Path, out_path: str | Path, title: str, caption: str = "",
                 paper_values: str | Path = PAPER_VALUES) -> None:
    """Write the HTML page of the table at `csv_path` to `out_path` (atomically); the paper's
    table with the same name (`csv` in `paper_values`), if any, goes beside the measured values."""
    csv_path = Path(csv_path)
    try:
        text = csv_path.read_text()
        df = pd.read_csv(csv_path, dtype={"month": str})
    except (OSError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise ValueError(f"results table {csv_path}: cannot be read ({exc})") from None
    paper = read_paper_values(paper_values).get(csv_path.stem)
    write_text_atomic(out_path, table_html(df, csv_path.stem, title, caption, paper, text))
