"""The generated block of docs/deviations.md, rendered from the record `results/tables/deviations.csv`.

`doc_block` writes every element (paper, authors' code, hab's default, why, its toggle or why there
is none) and then each toggle's measured effect per month, from the CSV's rows as
`hab.experiments.deviations.element_table` writes them; `splice_block` puts it between the
markers of the doc. Pure text in, text out.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import pandas as pd

from hab.evaluation.stats import column_name

DOC_BEGIN = "<!-- deviations:begin -->"
DOC_END = "<!-- deviations:end -->"
COMMAND = "hab deviations --table-only --doc docs/deviations.md"


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _effect_cell(row: pd.Series, month: str) -> str:
    eff, lo, hi, toggled, default = (row[column_name("", metric, statistic, month)] for metric, statistic in
                                     (("effect", "value"), ("effect", "lo"), ("effect", "hi"),
                                      ("toggled", "value"), ("default", "value")))
    if pd.isna(eff):
        return "-"
    interval = "" if pd.isna(lo) else f" [{lo:+.3f}, {hi:+.3f}]"
    return f"{eff:+.3f}{interval} ({toggled:.3f} vs {default:.3f})"


def doc_block(table: pd.DataFrame, months: Sequence[str]) -> str:
    """The generated part of docs/deviations.md: every element, then the measured effects, from
    deviations.csv's rows (`table`), between the DOC_BEGIN and DOC_END markers."""
    head = ["| element | paper | authors' code (file @ commit) | hab default | why | toggle (the other value) |",
            "|---|---|---|---|---|---|"]
    rows = [f"| {_cell(r.element)} | {_cell(r.paper)} | {_cell(r.authors)} | {_cell(r.hab_default)} | {_cell(r.why)} | "
            f"{_cell('`' + r.toggle + '`' if r.toggle else r.status)} |" for r in table.itertuples()]
    effects = ["| element | metric | seeds (default / toggled) | measured at | " + " | ".join(months) + " |",
               "|---|---|---|---|" + "---|" * len(months)]
    for _, r in table[table["toggle_name"] != ""].iterrows():
        if r["status"] != "measured":
            effects.append(f"| {_cell(r['element'])} | {r['metric']} | - | {_cell(r['status'])} |" + " - |" * len(months))
            continue
        effects.append(f"| {_cell(r['element'])} | {r['metric']} | {r['seeds_default']} / {r['seeds_toggled']} | "
                       f"{r['measured_at']} | " + " | ".join(_effect_cell(r, m) for m in months) + " |")
    note = f"*Written by `{COMMAND}` from `results/tables/deviations.csv`; do not edit by hand.*"
    return "\n".join([DOC_BEGIN, note, "", *head, *rows, "", "**Measured effects** (toggled minus hab's default; "
                      "[95 % seed interval]; (toggled vs default)):", "", *effects, DOC_END])


def splice_block(text: str, block: str, where: str) -> str:
    """`text` with its DOC_BEGIN ... DOC_END part (markers included) replaced by `block`."""
    if text.count(DOC_BEGIN) != 1 or text.count(DOC_END) != 1 or text.index(DOC_BEGIN) > text.index(DOC_END):
        raise ValueError(f"{where}: expected one '{DOC_BEGIN}' ... '{DOC_END}' block")
    head, rest = text.split(DOC_BEGIN)
    return head + block + rest.split(DOC_END, 1)[1]
