"""Mutation testing of the algorithm modules with cosmic-ray: `python -m mutation.run [NAME ...] [--jobs 2]`.

For each module of `mutation/modules.toml` (all, or those named): copy the working tree to
`<out>/trees/<name>/` (so that the mutants written to disk never touch the checkout others work in),
run the module's tests once unmutated (they must pass; their time sets the per-mutant timeout),
`cosmic-ray init`, skip the operators outside the selective set below and the accepted equivalents
of `mutation/equivalent.toml`, `cosmic-ray exec`, then write `<out>/<name>.txt` (every survivor with
its diff) and `<out>/report.md` + `<out>/scores.json` (the score per module).

Score = killed / (mutants run - accepted equivalents); a timeout counts as killed, a mutant whose
tests cannot start (incompetent) too. Modules run `--jobs` at a time, each session on one core.

By default each module runs a seeded sample of `--sample` (30) of its mutants in the selective set,
so that `make mutate` over every module fits about 30 minutes on 2 cores; `--all` runs every one.
The sample is the first N of the module's selected mutants in source order (line, column, operator,
occurrence) shuffled by `random.Random(f"{seed}:{path}")`, before the accepted equivalents are taken
out, so the same module source and seed give the same mutants (a run before new tests and one after
compare) and a larger sample holds every smaller one. A
sampled score comes with its 95 % Wilson interval (killed of the sampled non-equivalent mutants).
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import os
import random
import re
import shutil
import sqlite3
import subprocess
import sys
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MODULES = ROOT / "mutation" / "modules.toml"
EQUIVALENTS = ROOT / "mutation" / "equivalent.toml"

# The selective operator set (after Offutt et al.'s sufficient operators): each arithmetic operator
# replaced by its inverse, each comparison by its boundary neighbour and its negation, numbers +/- 1,
# boolean constants and `not`, loops that run zero times, and/or swapped, exception handlers that
# catch nothing. cosmic-ray's full cross product adds bitwise and identity operators on floats,
# which only raise TypeError, and removing decorators, which NUMBA_DISABLE_JIT makes a no-op.
BINARY = {"Add": "Sub", "Sub": "Add", "Mul": "Div", "Div": "Mul", "Pow": "Mul", "FloorDiv": "Div", "Mod": "FloorDiv"}
COMPARE = {
    "Lt": ("LtE", "GtE"), "LtE": ("Lt", "Gt"), "Gt": ("GtE", "LtE"), "GtE": ("Gt", "Lt"),
    "Eq": ("NotEq",), "NotEq": ("Eq",), "Is": ("IsNot",), "IsNot": ("Is",), "In": ("NotIn",), "NotIn": ("In",),
}
WHOLE = {
    "core/NumberReplacer", "core/AddNot", "core/ReplaceTrueWithFalse", "core/ReplaceFalseWithTrue",
    "core/ReplaceAndWithOr", "core/ReplaceOrWithAnd", "core/ZeroIterationForLoop", "core/ExceptionReplacer",
    "core/ReplaceUnaryOperator_USub_UAdd", "core/ReplaceUnaryOperator_Not_Delete", "core/ReplaceBreakWithContinue",
    "core/ReplaceContinueWithBreak",
}


def selected(operator: str) -> bool:
    """Whether `operator` (a cosmic-ray operator name) is in the selective set."""
    if operator in WHOLE:
        return True
    m = re.fullmatch(r"core/ReplaceBinaryOperator_(\w+?)_(\w+)", operator)
    if m:
        return BINARY.get(m[1]) == m[2]
    m = re.fullmatch(r"core/ReplaceComparisonOperator_(\w+?)_(\w+)", operator)
    if m:
        return m[2] in COMPARE.get(m[1], ())
    return False


@dataclass(frozen=True)
class Module:
    """One module to mutate: `path` relative to the repository, `tests` pytest arguments."""

    name: str
    path: str
    tests: tuple[str, ...]


@dataclass
class Outcome:
    """The result of one module's session."""

    name: str
    path: str
    total: int = 0
    killed: int = 0
    equivalent: int = 0
    survivors: list[dict] = field(default_factory=list)
    seconds: float = 0.0
    baseline_s: float = 0.0
    population: int = 0  # the module's mutants in the selective set
    sampled: bool = False  # whether only a sample of them ran
    unapplied: int = 0  # selected mutants that cosmic-ray cannot write (left out of the population)

    @property
    def score(self) -> float:
        """Killed share of the non-equivalent mutants (%)."""
        n = self.total - self.equivalent
        return 100.0 * self.killed / n if n else 100.0

    @property
    def interval(self) -> tuple[float, float]:
        """The score's 95 % Wilson interval (%)."""
        lo, hi = wilson(self.killed, self.total - self.equivalent)
        return 100.0 * lo, 100.0 * hi

    def score_text(self) -> str:
        """'93.3 %', with ' (95 % CI 78.7-98.2)' when sampled."""
        if not self.sampled:
            return f"{self.score:.1f} %"
        lo, hi = self.interval
        return f"{self.score:.1f} % (95 % CI {lo:.1f}-{hi:.1f})"


Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion k / n (0..1); (0, 1) when n = 0."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z / d * math.sqrt(p * (1.0 - p) / n + z * z / (4.0 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


OUTSIDE_SAMPLE = "outside the sample"
UNAPPLIED = "cosmic-ray cannot apply this mutation"
# Mutants per module by default: 11 modules at 6 to 14 s a mutant (a simulator module's tests run its
# kernels as plain Python) is about 45 core-minutes, so `make mutate` on 2 cores takes about 30 minutes.
DEFAULT_SAMPLE = 30


def sample_items(items: list, n: int | None, seed: int, path: str) -> set[str]:
    """The job ids of a seeded sample of `n` of `items` (cosmic-ray work items; all when `n` is None).

    The items are put in source order first (cosmic-ray's job ids are random), so the sample depends
    only on the module's mutants, `seed` and `path`."""
    key = [(tuple(i.mutations[0].start_pos), i.mutations[0].operator_name, i.mutations[0].occurrence, i.job_id)
           for i in items]
    key.sort()
    ids = [k[-1] for k in key]
    if n is None or n >= len(ids):
        return set(ids)
    random.Random(f"{seed}:{path}").shuffle(ids)
    return set(ids[:n])  # the first n of one seeded shuffle: a larger sample holds every smaller one


def load_modules(path: Path = MODULES) -> list[Module]:
    """The modules of `path` (mutation/modules.toml)."""
    data = tomllib.loads(path.read_text())
    return [Module(m["name"], m["path"], tuple(m["tests"])) for m in data["module"]]


def load_equivalents(path: Path = EQUIVALENTS) -> list[dict]:
    """The accepted equivalent mutants: module, operator, before, after (source lines, stripped), reason."""
    if not path.exists():
        return []
    entries = tomllib.loads(path.read_text()).get("equivalent", [])
    for e in entries:
        missing = {"module", "operator", "before", "after", "reason"} - set(e)
        if missing:
            raise ValueError(f"{path}: an equivalent mutant lacks {sorted(missing)}: {e}")
    return entries


def copy_tree(dest: Path, source: Path | None = None) -> None:
    """Copy the working tree's tracked and unignored files (or all of `source`) to `dest` (replacing it)."""
    if dest.exists():
        shutil.rmtree(dest)
    if source is not None:
        shutil.copytree(source, dest, symlinks=True, ignore=shutil.ignore_patterns("__pycache__"))
        return
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "-z"], cwd=ROOT, check=True,
                           capture_output=True).stdout.decode().split("\0")
    for rel in filter(None, files):
        src = ROOT / rel
        if src.is_file() or src.is_symlink():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            try:
                shutil.copy2(src, dest / rel, follow_symlinks=False)
            except FileNotFoundError:  # removed since git listed it (others work in the same tree)
                continue


def changed_lines(before: str, after: str) -> tuple[str, str]:
    """The lines a mutation changed: (removed, added), each stripped and joined by ' / '."""
    minus, plus = [], []
    for line in difflib.unified_diff(before.splitlines(), after.splitlines(), lineterm="", n=0):
        if line.startswith(("---", "+++", "@@")):
            continue
        (minus if line.startswith("-") else plus).append(line[1:].strip())
    return " / ".join(minus), " / ".join(plus)


def mutant_lines(tree: Path, spec) -> tuple[str, str]:  # noqa: ANN001
    """(before, after) lines of one cosmic-ray mutation spec, computed from the copy's source."""
    from cosmic_ray.mutating import mutate_code
    from cosmic_ray.plugins import get_operator

    code = (tree / spec.module_path).read_text()
    mutated = mutate_code(code, get_operator(spec.operator_name)(**(spec.operator_args or {})), spec.occurrence)
    return changed_lines(code, mutated) if mutated is not None else ("", "")


def _env(tree: Path) -> dict[str, str]:
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(tree / "src"), PYTHONDONTWRITEBYTECODE="1")
    env.pop("PYTEST_ADDOPTS", None)
    return env


def run_module(mod: Module, out: Path, equivalents: list[dict], source: Path | None = None,
               resume: bool = False, retest: bool = False, sample: int | None = None, seed: int = 0) -> Outcome:
    """Mutate one module in its own copy of the tree; the outcome (also written to `<out>/<name>.txt`).

    With `resume`, a session left by an interrupted run (its tree, config and database) goes on
    where it stopped instead of starting again; with `retest` too, its survivors run again against
    the tests as they are now (the mutated module's copy is kept). With `sample`, only a seeded sample
    of that many of the selected mutants runs (`sample_items`); the others are skipped."""
    from cosmic_ray.work_db import WorkDB, use_db
    from cosmic_ray.work_item import TestOutcome, WorkerOutcome, WorkResult

    start = time.monotonic()
    tree = out / "trees" / mod.name
    cfg = out / f"{mod.name}.toml"
    session = out / f"{mod.name}.sqlite"
    env = _env(tree)
    cosmic = [sys.executable, "-m", "cosmic_ray.cli"]
    mine = [e for e in equivalents if e["module"] == mod.path]
    used: set[int] = set()
    baseline_s = 0.0
    if not (resume and session.exists() and tree.exists() and cfg.exists()):
        copy_tree(tree, source)
        test_cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                    *mod.tests]
        t0 = time.monotonic()
        base = subprocess.run(test_cmd, cwd=tree, env=env, capture_output=True, text=True)
        baseline_s = time.monotonic() - t0
        if base.returncode != 0:
            raise RuntimeError(f"{mod.name}: the unmutated tests fail ({' '.join(mod.tests)}):\n{base.stdout[-3000:]}")
        cmd = " ".join(f"'{a}'" if " " in a else a for a in test_cmd)
        cfg.write_text(
            "[cosmic-ray]\n"
            f'module-path = "{mod.path}"\n'
            f"timeout = {max(30.0, 5.0 * baseline_s):.0f}\n"
            "excluded-modules = []\n"
            f'test-command = "{cmd.replace(chr(34), chr(92) + chr(34))}"\n'
            '[cosmic-ray.distributor]\nname = "local"\n'
        )
        session.unlink(missing_ok=True)
        subprocess.run([*cosmic, "init", str(cfg), str(session)], cwd=tree, env=env, check=True)
        with use_db(str(session), WorkDB.Mode.open) as db:
            items = list(db.pending_work_items)
            changed: dict[str, tuple[str, str]] = {}
            for item in items:
                spec = item.mutations[0]
                if not selected(spec.operator_name):
                    db.set_result(item.job_id, WorkResult(output="outside the selective set",
                                                          worker_outcome=WorkerOutcome.SKIPPED))
                    continue
                try:
                    changed[item.job_id] = mutant_lines(tree, spec)
                except Exception as exc:  # noqa: BLE001  cosmic-ray 8.7 fails on some (an except of a tuple)
                    db.set_result(item.job_id, WorkResult(output=f"{UNAPPLIED}: {exc!r}",
                                                          worker_outcome=WorkerOutcome.SKIPPED))
            chosen = sample_items([i for i in items if i.job_id in changed], sample, seed, mod.path)
            for item in items:
                if item.job_id not in changed:
                    continue
                spec = item.mutations[0]
                before, after = changed[item.job_id]
                inside = item.job_id in chosen
                if not inside:
                    db.set_result(item.job_id, WorkResult(output=OUTSIDE_SAMPLE,
                                                          worker_outcome=WorkerOutcome.SKIPPED))
                for k, e in enumerate(mine):
                    if (e["operator"], e["before"], e["after"]) == (spec.operator_name, before, after):
                        used.add(k)  # an entry still matching a mutant is not stale, sampled or not
                        if inside:
                            db.set_result(item.job_id, WorkResult(output=f"equivalent: {e['reason']}",
                                                                  worker_outcome=WorkerOutcome.SKIPPED))
                        break
    else:
        used = set(range(len(mine)))  # checked when the session was made
        if retest:  # tests only added since: the killed stay killed, the survivors run against the new tests
            shutil.rmtree(tree / "tests")
            shutil.copytree((source or ROOT) / "tests", tree / "tests", symlinks=True,
                            ignore=shutil.ignore_patterns("__pycache__"))
            with use_db(str(session), WorkDB.Mode.open) as db:
                again = [item.job_id for item, res in db.completed_work_items
                         if res.test_outcome == TestOutcome.SURVIVED
                         and not any((e["operator"], e["before"], e["after"]) ==
                                     (item.mutations[0].operator_name, *mutant_lines(tree, item.mutations[0]))
                                     for e in mine)]
            with sqlite3.connect(session) as con:
                con.executemany("DELETE FROM work_results WHERE job_id = ?", [(j,) for j in again])
    result = Outcome(mod.name, mod.path, baseline_s=baseline_s)
    subprocess.run([*cosmic, "exec", str(cfg), str(session)], cwd=tree, env=env, check=True,
                   stdout=subprocess.DEVNULL)
    with use_db(str(session), WorkDB.Mode.open) as db:
        for item, res in db.completed_work_items:
            if res.worker_outcome == WorkerOutcome.SKIPPED:
                result.equivalent += (res.output or "").startswith("equivalent:")
                result.population += not (res.output or "").startswith(("outside the selective set", UNAPPLIED))
                result.unapplied += (res.output or "").startswith(UNAPPLIED)
                result.sampled |= res.output == OUTSIDE_SAMPLE
                continue
            result.population += 1
            spec = item.mutations[0]
            result.total += 1
            if res.worker_outcome == WorkerOutcome.NO_TEST:
                result.total -= 1
            elif res.test_outcome == TestOutcome.SURVIVED:
                before, after = mutant_lines(tree, spec)
                known = [k for k, e in enumerate(mine)
                         if (e["operator"], e["before"], e["after"]) == (spec.operator_name, before, after)]
                if known:  # accepted after the session was made (a resumed session)
                    used.update(known)
                    result.equivalent += 1
                    result.total -= 1  # counted once, with the equivalents below
                    continue
                result.survivors.append({"line": spec.start_pos[0], "operator": spec.operator_name,
                                         "before": before, "after": after})
            else:
                result.killed += 1
    result.total += result.equivalent
    result.seconds = time.monotonic() - start
    stale = [e for k, e in enumerate(mine) if k not in used]
    of = f" (a sample of {result.population}, seed {seed})" if result.sampled else ""
    lines = [f"{mod.path}: {result.killed} killed of {result.total} mutants{of}, {result.equivalent} accepted "
             f"equivalent, {len(result.survivors)} survived: score {result.score_text()} "
             f"({result.seconds:.0f} s, tests {baseline_s:.1f} s unmutated)", ""]
    if result.unapplied:
        lines += [f"{result.unapplied} selected mutant(s) left out: cosmic-ray cannot apply them", ""]
    for s in result.survivors:
        lines += [f"line {s['line']} {s['operator']}", f"  - {s['before']}", f"  + {s['after']}"]
    for e in stale:
        lines.append(f"stale equivalent (no such mutant now): {e['operator']}: {e['before']!r} -> {e['after']!r}")
    (out / f"{mod.name}.txt").write_text("\n".join(lines) + "\n")
    shutil.rmtree(tree)
    return result


def write_report(results: list[Outcome], out: Path) -> None:
    """`<out>/report.md` (a table of scores and every survivor) and `<out>/scores.json`."""
    rows = ["| module | mutants (of) | killed | equivalent | survived | score (95 % Wilson interval if sampled) | time |",
            "|---|---|---|---|---|---|---|"]
    for r in results:
        rows.append(f"| `{r.path}` | {r.total} ({r.population}) | {r.killed} | {r.equivalent} | {len(r.survivors)} | "
                    f"{r.score_text()} | {r.seconds:.0f} s |")
    body = ["# Mutation testing: surviving mutants", "", *rows, ""]
    for r in results:
        body += [f"## {r.path}", ""]
        body += [f"- line {s['line']} `{s['operator']}`: `{s['before']}` -> `{s['after']}`" for s in r.survivors]
        body.append("")
    (out / "report.md").write_text("\n".join(body))
    old = json.loads((out / "scores.json").read_text()) if (out / "scores.json").exists() else {}
    old.update({r.name: {"path": r.path, "mutants": r.total, "killed": r.killed, "equivalent": r.equivalent,
                         "survived": len(r.survivors), "score": round(r.score, 1), "seconds": round(r.seconds),
                         "population": r.population, "sampled": r.sampled,
                         "interval": [round(x, 1) for x in r.interval] if r.sampled else None}
                for r in results})
    (out / "scores.json").write_text(json.dumps(old, indent=1, sort_keys=True) + "\n")


def main(argv: list[str] | None = None) -> int:
    """Mutate the named modules (all by default); exit 1 when a module scores below `--min-score`."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="module names of mutation/modules.toml (default: all)")
    ap.add_argument("--jobs", type=int, default=2, help="modules mutated at once (one core each)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "mutation")
    ap.add_argument("--modules", type=Path, default=MODULES, help="the module list (default mutation/modules.toml)")
    ap.add_argument("--source", type=Path, help="mutate a copy of this tree instead of the working tree")
    ap.add_argument("--resume", action="store_true", help="go on with the sessions an interrupted run left")
    ap.add_argument("--retest", action="store_true",
                    help="with --resume: run the survivors again against the current tests")
    ap.add_argument("--min-score", type=float, default=0.0, help="fail below this score (%%) in any module")
    how = ap.add_mutually_exclusive_group()
    how.add_argument("--sample", type=int, default=DEFAULT_SAMPLE,
                     help=f"mutants run per module, a seeded sample of the selected ones (default {DEFAULT_SAMPLE})")
    how.add_argument("--all", action="store_true", help="run every selected mutant (core-hours)")
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    args = ap.parse_args(argv)
    if not args.all and args.sample < 1:
        ap.error("--sample must be at least 1 (or --all)")
    sample = None if args.all else args.sample
    modules = load_modules(args.modules)
    unknown = set(args.names) - {m.name for m in modules}
    if unknown:
        ap.error(f"unknown module(s) {sorted(unknown)}; mutation/modules.toml has {[m.name for m in modules]}")
    todo = [m for m in modules if not args.names or m.name in args.names]
    equivalents = load_equivalents()
    args.out = args.out.resolve()  # the sessions run in the copies, so a relative --out would not be found
    args.out.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(lambda m: run_module(m, args.out, equivalents, args.source, args.resume, args.retest,
                                                     sample, args.seed), todo))
    write_report(results, args.out)
    for r in results:
        print(f"{r.name:12s} {r.score_text()}  {r.killed}/{r.total - r.equivalent} killed of {r.population}, "
              f"{r.equivalent} equivalent, {len(r.survivors)} survived, {r.seconds:.0f} s")
    print(f"survivors: {args.out / 'report.md'}")
    return 1 if any(r.score < args.min_score for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
