"""Look at the built Snakemake report in a real headless browser: one PNG per view.

    python -m benchmarks.report_screenshots results/report.html --out results/report-screenshots

Needs Chromium (Debian: `apt-get install -y chromium`). The report is a single-page app; for each
view this writes a copy of the report with a short script that opens that category and result
(through the report's own global `app`), then has Chromium screenshot it. Views: the start page,
every HTML table and PNG figure of the report (its caption and provenance in the left panel), and
every subcategory's list of entries. The
screenshots show what a reviewer sees; nothing leaves the machine (no network is used).
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars")


def report_categories(report: str) -> dict[str, dict[str, list[str]]]:
    """Category -> subcategory -> result paths, from a Snakemake report's `var categories`."""
    m = re.search(r"var categories = (\{.*?\});\s*</script>", report, re.S)
    if m is None:
        raise ValueError("not a Snakemake report: no `var categories` block")
    return json.loads(m.group(1))


def report_results(report: str) -> dict[str, str]:
    """Result path -> category name of every item in the report."""
    return {p: category for category, subs in report_categories(report).items()
            for paths in subs.values() for p in paths}


def menu_script(category: str, subcategory: str) -> str:
    """JavaScript that opens the list of `subcategory` of `category` (each entry with its caption)."""
    view = json.dumps({"navbarMode": "subcategory", "category": category, "subcategory": subcategory})
    return f"<script>setTimeout(function () {{ app.setView({view}); }}, 300);</script>"


def view_script(category: str | None, result: str | None) -> str:
    """JavaScript that opens `category` in the menu and shows `result` (run after the app mounted)."""
    steps = []  # one state change per timeout: React merges changes made in one tick
    if category is not None:
        steps.append(f"setTimeout(function () {{ app.showCategory({json.dumps(category)}); }}, 300);")
    if result is not None:
        r = json.dumps(result)
        kind = "html" if result.endswith(".html") else "img"
        steps.append(f"setTimeout(function () {{ app.setView({{content: {json.dumps(kind)}, "
                     f"contentPath: results[{r}].data_uri, resultPath: {r}}}); }}, 600);")
        steps.append(f"setTimeout(function () {{ app.showResultInfo({r}); }}, 900);")  # the caption, left
    return "<script>" + " ".join(steps) + "</script>"


def screenshot(chromium: str, html_path: Path, png: Path, size: tuple[int, int]) -> None:
    """Render `html_path` with Chromium and save the viewport to `png`."""
    cmd = [chromium, *CHROMIUM_FLAGS, f"--window-size={size[0]},{size[1]}", "--virtual-time-budget=8000",
           f"--screenshot={png}", html_path.as_uri()]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if done.returncode != 0 or not png.exists():
        raise RuntimeError(f"chromium failed on {html_path}: {done.stderr[-2000:]}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report", type=Path, help="the report built by snakemake --report")
    parser.add_argument("--out", type=Path, default=Path("results/report-screenshots"), help="folder of PNGs")
    parser.add_argument("--size", default="1600x1000", help="window size WxH (px)")
    args = parser.parse_args(argv)
    chromium = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if chromium is None:
        print("report_screenshots: no chromium on PATH (Debian: apt-get install -y chromium)", file=sys.stderr)
        return 2
    text = args.report.read_text()
    items = report_results(text)
    w, h = (int(v) for v in args.size.split("x"))
    args.out.mkdir(parents=True, exist_ok=True)
    views = [("start", None, None)] + [(f"{Path(p).stem}_{Path(p).suffix[1:]}", c, p) for p, c in items.items()
                                       if p.endswith((".html", ".png"))]
    scripts = [(name, view_script(category, result), f"{category or 'start page'}: {result or '-'}")
               for name, category, result in views]
    scripts += [(re.sub(r"\W+", "_", f"menu {c} {sub}").strip("_"), menu_script(c, sub), f"{c} / {sub}: captions")
                for c, subs in report_categories(text).items() for sub in subs]
    with tempfile.TemporaryDirectory() as tmp:
        for name, script, what in scripts:
            page = Path(tmp) / f"{name}.html"
            end = text.rindex("</body>")  # the last one: bundled scripts hold the string too
            page.write_text(text[:end] + script + text[end:])
            png = args.out / f"{name}.png"
            screenshot(chromium, page, png, (w, h))
            print(f"{png}  ({what})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
