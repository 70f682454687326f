"""Mutation testing of the algorithm modules with cosmic-ray: `python -m mutation.run [NAME ...] [--jobs 2]`.

For each module of `mutation/modules.toml` (all, or those named): copy the working tree to
`<out>/trees/<name>/` (so that the mutants written to disk never touch the checkout others work in),
run the module's tests once unmutated (they must pass; their time sets the per-mutant timeout),
`cosmic-ray init`, skip the operators outside the selective set below and the accepted equivalents
of `mutation/equivalent.toml`, `cosmic-ray exec`, then write `<out>/<name>.txt` (every survivor with
its diff) and `<out>/report.md` + `<out>/scores.json` (the score per module).

Score = killed / (mutants run - accepted equivalents); a timeout counts as killed, a mutant whose
tests cannot start (incompetent) too. Modules run `--jobs` at a time, each session on one core.
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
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

    @property
    def score(self) -> float:
        """Killed share of the non-equivalent mutants (%)."""
        n = self.total - self.equivalent
        return 100.0 * self.killed / n if n else 100.0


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
               resume: bool = False, retest: bool = False) -> Outcome:
    """Mutate one module in its own copy of the tree; the outcome (also written to `<out>/<name>.txt`).

    With `resume`, a session left by an interrupted run (its tree, config and database) goes on
    where it stopped instead of starting again; with `retest` too, its survivors run again against
    the tests as they are now (the mutated module's copy is kept)."""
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
            for item in list(db.pending_work_items):
                spec = item.mutations[0]
                if not selected(spec.operator_name):
                    db.set_result(item.job_id, WorkResult(output="outside the selective set",
                                                          worker_outcome=WorkerOutcome.SKIPPED))
                    continue
                before, after = mutant_lines(tree, spec)
                for k, e in enumerate(mine):
                    if (e["operator"], e["before"], e["after"]) == (spec.operator_name, before, after):
                        used.add(k)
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
                continue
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
    lines = [f"{mod.path}: {result.killed} killed of {result.total} mutants, {result.equivalent} accepted "
             f"equivalent, {len(result.survivors)} survived: score {result.score:.1f} % "
             f"({result.seconds:.0f} s, tests {baseline_s:.1f} s unmutated)", ""]
    for s in result.survivors:
        lines += [f"line {s['line']} {s['operator']}", f"  - {s['before']}", f"  + {s['after']}"]
    for e in stale:
        lines.append(f"stale equivalent (no such mutant now): {e['operator']}: {e['before']!r} -> {e['after']!r}")
    (out / f"{mod.name}.txt").write_text("\n".join(lines) + "\n")
    shutil.rmtree(tree)
    return result


def write_report(results: list[Outcome], out: Path) -> None:
    """`<out>/report.md` (a table of scores and every survivor) and `<out>/scores.json`."""
    rows = ["| module | mutants | killed | equivalent | survived | score | time |", "|---|---|---|---|---|---|---|"]
    for r in results:
        rows.append(f"| `{r.path}` | {r.total} | {r.killed} | {r.equivalent} | {len(r.survivors)} | "
                    f"{r.score:.1f} % | {r.seconds:.0f} s |")
    body = ["# Mutation testing: surviving mutants", "", *rows, ""]
    for r in results:
        body += [f"## {r.path}", ""]
        body += [f"- line {s['line']} `{s['operator']}`: `{s['before']}` -> `{s['after']}`" for s in r.survivors]
        body.append("")
    (out / "report.md").write_text("\n".join(body))
    old = json.loads((out / "scores.json").read_text()) if (out / "scores.json").exists() else {}
    old.update({r.name: {"path": r.path, "mutants": r.total, "killed": r.killed, "equivalent": r.equivalent,
                         "survived": len(r.survivors), "score": round(r.score, 1), "seconds": round(r.seconds)}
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
    args = ap.parse_args(argv)
    modules = load_modules(args.modules)
    unknown = set(args.names) - {m.name for m in modules}
    if unknown:
        ap.error(f"unknown module(s) {sorted(unknown)}; mutation/modules.toml has {[m.name for m in modules]}")
    todo = [m for m in modules if not args.names or m.name in args.names]
    equivalents = load_equivalents()
    args.out.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(lambda m: run_module(m, args.out, equivalents, args.source, args.resume, args.retest), todo))
    write_report(results, args.out)
    for r in results:
        print(f"{r.name:12s} {r.score:5.1f} %  {r.killed}/{r.total - r.equivalent} killed, "
              f"{r.equivalent} equivalent, {len(r.survivors)} survived, {r.seconds:.0f} s")
    print(f"survivors: {args.out / 'report.md'}")
    return 1 if any(r.score < args.min_score for r in results) else 0


if __name__ == "__main__":
    sys.exit(main())
