"""The docs check themselves: every command, module, path, config default and quoted result.

What README.md and docs/*.md (and CONTRIBUTING.md, config/README.md for commands) name must exist:

- `snakemake ...` commands (fenced shell blocks and inline code): every target dry-runs (`-n`)
  against the real Snakefile, one Snakemake process per distinct set of `--configfile`s, in a
  scratch directory; in a failing set, bisection finds the commands that fail, and the error names
  their doc file and line. `--report`, `--lint` and `--profile` are checked for their files, not dry-run.
- `hab ...` commands parse with the real `hab` argparse parser (nothing runs);
  `python -m X` names an importable module.
- `make X` names a target of the Makefile.
- `hab.x.y[.name]` in backticks imports (then getattr); `src/hab/...`, `hab/...`, `tests/...`,
  `workflow/...`, `config/...`, `docs/...` paths in backticks exist (`{a,b}` expanded, `*` globbed).
- config/README.md: every key it documents is in config/schema.yaml, every schema key is
  documented, and every plain default it states (a number, boolean, null or one word) equals
  config/config.yaml's.
- quoted results: a three-decimal figure `0.ddd` (a TWR50, a score) outside a generated block
  (`<!-- name:begin -->` ... `<!-- name:end -->`) and outside docs/history.md must sit in a
  paragraph that names the run which makes it:
  a `make ...` or `snakemake ...` command, or the test that measures it (a table may name it in
  the paragraph just before it, its caption). Commit hashes appear only in generated blocks and
  docs/history.md.

Placeholders the docs use for "your value" are substituted before parsing (`PLACEHOLDERS`).
The checker functions are tested on small strings first, each on a deliberate break.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import importlib
import importlib.util
import inspect
import io
import itertools
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake"]
HISTORY = "docs/history.md"

# Words the docs use for a value the reader supplies, and what stands in for them when parsing.
PLACEHOLDERS = {"MONTH": "2023-07", "YYYY-MM": "2023-07", "{month}": "2023-07", "FILES...": "file.csv",
                "FILE": "file.yaml", "DIR": "somedir", "N": "1"}
# Overlay files a doc names as the reader's own (not in the repository): dropped before a dry run.
READER_FILES = ("overlay.yaml", "my-overrides.yaml", "my.yaml")
# An overlay the workflow writes (a study's best.yaml): need not exist; dropped before a dry run.
MADE_BY_THE_WORKFLOW = ("results/", "data/")
PATH_ROOTS = ("src/", "tests/", "workflow/", "config/", "docs/", "benchmarks/", "profiles/", "cluster/",
              "resources/", "mutation/", ".test/")
# Sections documented as a whole (a list or a mapping of their own), not key by key.
WHOLE_SECTIONS = {"region", "stations", "regions"}
# Named by the docs ahead of the work that adds them (the real-data target and its page, being
# written beside these docs): left out of the checks while absent; `test_pending_names_are_still_pending`
# fails once one exists, so that it leaves this list.
PENDING: dict[str, str] = {}
HEX = re.compile(r"(?<![\w./-])([0-9a-f]{7,40})(?![\w-])")
FIGURE = re.compile(r"(?<![\d.])0\.\d{3}(?!\d)")


def doc_files() -> list[Path]:
    """README.md, CONTRIBUTING.md, config/README.md and every docs/*.md."""
    return [REPO / "README.md", REPO / "CONTRIBUTING.md", REPO / "config" / "README.md",
            *sorted((REPO / "docs").glob("*.md"))]


@dataclass(frozen=True)
class Command:
    """A shell command quoted in a doc: its words, and where it stands (`file:line`)."""

    words: tuple[str, ...]
    where: str
    inline: bool = False  # quoted in prose (a name or a fragment), not a line to run


# ---------------------------------------------------------------- extraction


def _strip_comment(line: str) -> str:
    return re.split(r"\s+#\s", " " + line, maxsplit=1)[0].strip()


def _split(text: str) -> list[str]:
    try:
        return shlex.split(text)
    except ValueError:
        return text.split()


def _command_words(text: str) -> tuple[str, ...] | None:
    words = _split(text.replace("$ ", "", 1) if text.startswith("$ ") else text)
    if not words:
        return None
    head = words[0].removeprefix(".venv/bin/")
    if head in ("snakemake", "hab", "make") and (len(words) > 1 or head == "snakemake"):
        return (head, *words[1:])
    if head in ("python", "python3") and len(words) > 2 and words[1] == "-m":
        return ("python", *words[1:])
    return None


def extract_commands(text: str, name: str) -> list[Command]:
    """The snakemake/hab/make/python -m commands of a markdown text: lines of fenced shell blocks
    (backslash continuations joined, `# ...` comments dropped) and inline code spans."""
    out: list[Command] = []
    lines = text.splitlines()
    prose: list[str] = []
    fence: str | None = None
    pending, start = "", 0
    for n, line in enumerate(lines, 1):
        stripped = line.strip()
        if stripped.startswith("```"):
            fence = None if fence is not None else (stripped[3:].strip() or "sh")
            prose.append("")
            continue
        if fence is None:
            prose.append(line)
            continue
        prose.append("")
        if fence not in ("sh", "bash", "shell", "console"):
            continue
        if not pending:
            start = n
        if stripped.endswith("\\"):
            pending += stripped[:-1] + " "
            continue
        words = _command_words(_strip_comment(pending + stripped))
        pending = ""
        if words:
            out.append(Command(words, f"{name}:{start}"))
    body = "\n".join(prose)
    for m in re.finditer(r"`([^`]+)`", body):
        span = m.group(1)
        if re.search(r"\n\s*\n", span):
            continue
        words = _command_words(" ".join(span.split()))
        if words:
            out.append(Command(words, f"{name}:{body.count(chr(10), 0, m.start()) + 1}", inline=True))
    return out


def code_spans(text: str, name: str) -> list[tuple[str, str]]:
    """Every inline code span outside fenced blocks, with its `file:line`."""
    prose, fence = [], False
    for line in text.splitlines():
        if line.strip().startswith("```"):
            fence = not fence
            prose.append("")
        else:
            prose.append("" if fence else line)
    body = "\n".join(prose)
    return [(" ".join(m.group(1).split()), f"{name}:{body.count(chr(10), 0, m.start()) + 1}")
            for m in re.finditer(r"`([^`\n]+)`", body)]


def substitute(words: tuple[str, ...]) -> list[str]:
    """The command's words with the docs' placeholders replaced and `...` dropped."""
    out = []
    for w in words:
        if w in ("...", "…"):
            continue
        for k, v in PLACEHOLDERS.items():
            w = w if k not in w else (v if w == k else w.replace(k, v))
        out.append(w)
    return out


# ---------------------------------------------------------------- snakemake


@dataclass(frozen=True)
class SnakemakeCall:
    targets: tuple[str, ...]
    configfiles: tuple[str, ...]
    dry_run: bool  # False for --report/--lint/--help-like calls, checked for their files only
    files: tuple[str, ...]  # other files it names (profiles, report paths)


def parse_snakemake(words: list[str]) -> SnakemakeCall:
    """Targets, config files and named files of a `snakemake ...` command line."""
    targets: list[str] = []
    configs: list[str] = []
    files: list[str] = []
    dry = True
    takes_value = {"--profile", "--directory", "-d", "--cores", "-j", "--jobs", "--rerun-triggers", "-s",
                   "--snakefile", "--report", "--executor", "-e", "--set-threads", "--resources"}
    i, rest = 1, words
    in_configs = False
    while i < len(rest):
        w = rest[i]
        if w in ("--configfile", "--configfiles"):
            in_configs = True
        elif w.startswith("-"):
            in_configs = False
            if w in ("--report", "--lint", "--help", "-h", "--version", "--unlock", "--list-rules", "-l"):
                dry = False
            if w in takes_value and i + 1 < len(rest):
                i += 1
                if w == "--profile":
                    files.append(rest[i])
        elif in_configs:
            configs.append(w)
        else:
            targets.append(w)
        i += 1
    return SnakemakeCall(tuple(targets), tuple(configs), dry, tuple(files))


def snakemake_dry_run(targets: list[str], configfiles: list[str], workdir: Path) -> tuple[bool, str]:
    """`snakemake -n` of `targets` against the repository's Snakefile, in `workdir`."""
    cmd = [*SNAKEMAKE, "-s", str(REPO / "Snakefile"), "--directory", str(workdir), "-n", *targets]
    if configfiles:
        cmd += ["--configfile", *[str(REPO / c) for c in configfiles]]
    run = subprocess.run([*cmd, "--quiet", "rules"], capture_output=True, text=True, timeout=300)
    return run.returncode == 0, (run.stdout + run.stderr)[-1500:]


def _failing(sets: list[tuple[str, ...]], configs: list[str], workdir: Path) -> list[tuple[tuple[str, ...], str]]:
    """The target sets among `sets` that do not dry-run, found by bisection: one Snakemake run when
    all are fine, about two per failing set and halving otherwise."""
    ok, log = snakemake_dry_run(sorted({t for s in sets for t in s}), configs, workdir)
    if ok:
        return []
    if len(sets) == 1:
        return [(sets[0], log)]
    half = len(sets) // 2
    return _failing(sets[:half], configs, workdir) + _failing(sets[half:], configs, workdir)


def check_snakemake(commands: list[Command], workdir: Path) -> list[str]:
    """Errors of the snakemake commands: one dry run per set of config files; in a set that fails,
    bisection down to the commands that fail, so that the error names their doc lines."""
    errors: list[str] = []
    groups: dict[tuple[str, ...], list[tuple[Command, SnakemakeCall]]] = {}
    for c in commands:
        call = parse_snakemake(substitute(c.words))
        made = tuple(x for x in call.configfiles if x.startswith(MADE_BY_THE_WORKFLOW))
        for f in call.files + tuple(x for x in call.configfiles if x not in READER_FILES + made):
            if not (REPO / f).exists():
                errors.append(f"{c.where}: `{' '.join(c.words)}` names {f}, which does not exist")
        if call.dry_run:
            configs = tuple(x for x in call.configfiles if x not in READER_FILES + made and (REPO / x).exists())
            groups.setdefault(configs, []).append((c, call))
    for configs, calls in groups.items():
        calls = [(c, dataclasses.replace(call, targets=tuple(t for t in call.targets if t not in PENDING)))
                 for c, call in calls]
        by_targets: dict[tuple[str, ...], list[Command]] = {}
        for c, call in calls:
            by_targets.setdefault(call.targets or ("all",), []).append(c)
        for targets, log in _failing(list(by_targets), list(configs), workdir):
            errors += [f"{c.where}: `{' '.join(c.words)}` does not dry-run:\n{log}" for c in by_targets[targets]]
    return errors


# ---------------------------------------------------------------- hab, make, python -m


def _parse(words: list[str]) -> str | None:
    from hab.cli import build_parser

    err = io.StringIO()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            build_parser().parse_args(words)
    except SystemExit as exc:
        if exc.code not in (0, None):
            text = err.getvalue().strip()
            return text.splitlines()[-1] if text else f"exit {exc.code}"
    return None


def _subparser(words: list[str]) -> tuple[argparse.ArgumentParser | None, list[str]]:
    """The deepest `hab` subparser the leading words name, and the words it did not consume."""
    from hab.cli import build_parser

    parser, rest = build_parser(), list(words)
    while rest:
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        if not subs or rest[0] not in subs[0].choices:
            break
        parser, rest = subs[0].choices[rest[0]], rest[1:]
    return parser, rest


def check_hab(words: list[str], inline: bool = False) -> str | None:
    """None if `hab WORDS...` is right, else what is wrong. A command line to run (a fenced block)
    must parse with the real parser; a span quoted in prose (`hab tune`, `hab train --steps 0`,
    a synopsis with `[--seed K]`) must name a subcommand, and every option it shows must be one of
    that subcommand's (its `--help`)."""
    if not inline:
        return _parse(words[1:])
    parser, rest = _subparser(words[1:])
    has_subcommands = any(isinstance(a, argparse._SubParsersAction) for a in parser._actions)
    if has_subcommands and rest and not rest[0].startswith("-"):
        subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        wrong = [w for w in rest[0].split("|") if w not in subs.choices]  # a synopsis's `run|tables`
        if wrong or "|" not in rest[0]:
            return f"{parser.prog} has no subcommand {(wrong or [rest[0]])[0]}"
        rest = rest[1:]
    options = {o for a in parser._actions for o in a.option_strings}
    unknown = [o for o in re.findall(r"(?<![\w-])(--?[A-Za-z][\w-]*)", " ".join(rest)) if o not in options]
    return f"{parser.prog} has no option {unknown[0]}" if unknown else None


def make_targets(makefile: str) -> set[str]:
    """The targets a Makefile defines (rules and .PHONY names)."""
    names = set(re.findall(r"^([A-Za-z0-9_.-]+)\s*:(?!=)", makefile, flags=re.M))
    for line in re.findall(r"^\.PHONY\s*:(.*)$", makefile, flags=re.M):
        names.update(line.split())
    return names


def check_command(c: Command, makefile_targets: set[str]) -> str | None:
    """The error of one hab / make / python -m command, None when it is fine (snakemake: elsewhere)."""
    words = substitute(c.words)
    if words[0] == "hab":
        msg = check_hab(words, c.inline)
        return None if msg is None else f"{c.where}: `{' '.join(c.words)}` does not parse: {msg}"
    if words[0] == "make":
        for t in (w for w in words[1:] if not w.startswith("-") and "=" not in w):
            if t not in makefile_targets:
                return f"{c.where}: `{' '.join(c.words)}`: the Makefile has no target {t}"
        return None
    if words[0] == "python":
        if importlib.util.find_spec(words[2]) is None:
            return f"{c.where}: `{' '.join(c.words)}`: no module {words[2]}"
    return None


# ---------------------------------------------------------------- modules and paths

DOTTED = re.compile(r"^(hab(?:\.[A-Za-z_]\w*)+)(?:\(\))?$")


def resolve_dotted(name: str) -> str | None:
    """None if `hab.x.y[.attr...]` names a module or an attribute of one, else what is missing."""
    parts = name.split(".")
    for cut in range(len(parts), 0, -1):
        module = ".".join(parts[:cut])
        try:
            obj = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name is not None and not module.startswith(exc.name) and exc.name != module:
                return f"importing {module} fails: {exc}"
            continue
        for i, attr in enumerate(parts[cut:]):
            if not hasattr(obj, attr):
                return f"{'.'.join(parts[:cut])} has no {'.'.join(parts[cut:])}"
            obj = getattr(obj, attr)
            home = getattr(obj, "__module__", None)
            package = hasattr(importlib.import_module(module), "__path__")  # a package re-exports on purpose
            if i == 0 and not package and (inspect.isfunction(obj) or inspect.isclass(obj)) and home \
                    and home.startswith("hab") and home != module:
                return f"{attr} is defined in {home}, not {module} (which imports it)"
        return None
    return f"no module {name}"


def expand_braces(path: str) -> list[str]:
    """`a/{b,c}.py` -> [`a/b.py`, `a/c.py`] (one or more comma groups)."""
    groups = re.findall(r"\{([^{}]*,[^{}]*)\}", path)
    if not groups:
        return [path]
    template = re.sub(r"\{[^{}]*,[^{}]*\}", "{}", path)
    return [template.format(*combo) for combo in itertools.product(*[g.split(",") for g in groups])]


def _ignored(path: str) -> bool:
    """A path git ignores: made at run time (a cluster's state, a venv), not carried by a clone."""
    return subprocess.run(["git", "check-ignore", "-q", path], cwd=REPO).returncode == 0


def check_path(span: str) -> str | None:
    """None if a repository path named in a doc exists (or is not a checkable path)."""
    if " " in span or "<" in span or "://" in span or span in PENDING:
        return None
    path = span.split(":")[0]
    if path.startswith("hab/"):
        if not re.search(r"(\.\w+|/)$", path):
            return None  # `hab/StationKeeping-v0` is an env id, not a path
        path = "src/" + path
    if not path.startswith(PATH_ROOTS) or re.search(r"\{[^{},]*\}", path):
        return None
    for p in expand_braces(path):
        if "*" in p:
            if not list(REPO.glob(p)):
                return f"{p} matches nothing"
        elif not (REPO / p).exists() and not _ignored(p):
            return f"{p} does not exist"
    return None


def check_names(text: str, name: str) -> list[str]:
    """Errors of the modules, functions and paths a doc names in backticks."""
    errors = []
    for span, where in code_spans(text, name):
        m = DOTTED.match(span)
        msg = resolve_dotted(m.group(1)) if m else check_path(span)
        if msg:
            errors.append(f"{where}: `{span}`: {msg}")
    return errors


# ---------------------------------------------------------------- config/README.md


def _leaf_value(text: str) -> object:
    """A README default as a value: `1 250 000` -> 1250000, `true` -> True, `null` -> None."""
    t = text.strip().strip("`")
    if re.fullmatch(r"-?\d{1,3}(?: \d{3})+(?:\.\d+)?", t):
        t = t.replace(" ", "")
    return yaml.safe_load(t)


def _plain(value: object) -> bool:
    return value is None or isinstance(value, (bool, int, float)) or (
        isinstance(value, str) and re.fullmatch(r"[\w.:/+-]+", value) is not None)


def check_config_readme(readme: str, schema: dict, defaults: dict) -> list[str]:
    """Errors of config/README.md against the schema (keys) and config.yaml (plain defaults)."""
    errors: list[str] = []
    section: str | None = None
    documented: set[str] = set()
    for n, line in enumerate(readme.splitlines(), 1):
        if line.startswith("## "):
            m = re.match(r"## `(\w+)`", line)
            section = m.group(1) if m else ("" if line.startswith("## Top level") else None)
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("| `") else []
        if section is None or len(cells) < 3:
            continue
        keys = re.findall(r"`(\w+)`", cells[0])
        props = schema["properties"] if section == "" else schema["properties"][section].get("properties", {})
        values = defaults if section == "" else defaults.get(section, {})
        stated = [s for s in re.split(r",\s*", cells[1])] if len(keys) > 1 else [cells[1]]
        for i, key in enumerate(keys):
            full = key if section == "" else f"{section}.{key}"
            documented.add(full)
            if key not in props:
                errors.append(f"config/README.md:{n}: `{full}` is not in config/schema.yaml")
                continue
            if len(stated) != len(keys) or key not in values:
                continue
            try:
                said = _leaf_value(stated[i])
            except yaml.YAMLError:
                continue
            actual = values[key]
            if _plain(actual) and _plain(said) and said != actual and not (
                    isinstance(said, str) and str(actual) == said):
                errors.append(f"config/README.md:{n}: `{full}` default stated {stated[i]!r}, "
                              f"config/config.yaml has {actual!r}")
    headed = set(re.findall(r"^## `(\w+)`", readme, flags=re.M))
    for section, spec in schema["properties"].items():
        subs = spec.get("properties") if spec.get("type") == "object" else None
        if subs is None or section in WHOLE_SECTIONS:
            if section not in documented and section not in headed:
                errors.append(f"config/README.md: `{section}` is not documented")
            continue
        errors += [f"config/README.md: `{section}.{key}` is not documented" for key in subs
                   if f"{section}.{key}" not in documented]
    return errors


# ---------------------------------------------------------------- quoted results, commit hashes


def _outside_generated(text: str) -> list[tuple[int, str]]:
    """(line number, line) of the text outside `<!-- x:begin -->` ... `<!-- x:end -->` blocks."""
    out, inside = [], False
    for n, line in enumerate(text.splitlines(), 1):
        if re.search(r"<!--\s*[\w-]+:begin\s*-->", line):
            inside = True
        if not inside:
            out.append((n, line))
        if re.search(r"<!--\s*[\w-]+:end\s*-->", line):
            inside = False
    return out


def _paragraphs(lines: list[tuple[int, str]]) -> list[list[tuple[int, str]]]:
    paras: list[list[tuple[int, str]]] = [[]]
    for n, line in lines:
        if line.strip():
            paras[-1].append((n, line))
        elif paras[-1]:
            paras.append([])
    return [p for p in paras if p]


def _names_a_run(para: list[tuple[int, str]]) -> bool:
    """The paragraph names what makes its figures: a `make`/`snakemake` command, or the test that
    measures them (`tests/test_x.py`, `test_x::test_y`)."""
    return bool(re.search(r"`(?:\.venv/bin/)?(?:make|snakemake) [^`]+`|^\s*(?:make|snakemake) |"
                          r"`tests/test_\w+\.py|`test_\w+::", "\n".join(line for _, line in para), flags=re.M))


def check_figures(text: str, name: str) -> list[str]:
    """Errors of quoted results (`0.ddd`) that name no run, and of commit hashes in prose."""
    errors = []
    paras = _paragraphs(_outside_generated(text))
    for i, para in enumerate(paras):
        table = para[0][1].lstrip().startswith("|")
        named = _names_a_run(para) or (table and i > 0 and _names_a_run(paras[i - 1]))
        for n, line in para:
            if not named and FIGURE.search(line):
                errors.append(f"{name}:{n}: the figure {FIGURE.search(line).group(0)} names no run "
                              "(a `make`/`snakemake` command in its paragraph), is in no generated block "
                              f"and not in {HISTORY}")
            for h in HEX.findall(line):
                if re.search(r"[a-f]", h) and re.search(r"\d", h) or re.search(
                        rf"(?:commit|at|of) `?{h}`?", line) and h.isdigit() and len(h) == 7:
                    errors.append(f"{name}:{n}: commit {h} in prose (history goes in {HISTORY})")
    return errors


# ================================================================ the checker, on deliberate breaks


def test_a_wrong_snakemake_target_fails_naming_its_line(tmp_path) -> None:  # noqa: ANN001
    text = ("intro\n\n```bash\nsnakemake -c2 results/tables/twr50.csv\n"
            "snakemake -c2 results/tables/twr05.csv  # typo\n```\n")
    errors = check_snakemake(extract_commands(text, "X.md"), tmp_path)
    assert len(errors) == 1 and errors[0].startswith("X.md:5: `snakemake -c2 results/tables/twr05.csv`")
    assert "twr05" in errors[0]
    assert check_snakemake(extract_commands(text.replace("twr05", "twr50"), "X.md"), tmp_path) == []


def test_a_missing_configfile_or_profile_fails() -> None:
    cmds = extract_commands("`snakemake --report r.html --configfile config/papr.yaml` and "
                            "`snakemake --profile profiles/slurmm --lint`", "Y.md")
    errors = check_snakemake(cmds, Path("/nonexistent"))
    assert any("config/papr.yaml" in e for e in errors) and any("profiles/slurmm" in e for e in errors)


def test_extraction_joins_continuations_and_inline_spans() -> None:
    text = ("```bash\nsnakemake -c2 a \\\n    --configfile config/paper.yaml   # comment\n```\n"
            "Run `hab raw plan --config\nconfig/config.yaml` or `make demo`; `hab` alone is a name.\n")
    cmds = extract_commands(text, "Z.md")
    assert [c.words for c in cmds] == [("snakemake", "-c2", "a", "--configfile", "config/paper.yaml"),
                                       ("hab", "raw", "plan", "--config", "config/config.yaml"), ("make", "demo")]
    assert [c.where for c in cmds] == ["Z.md:2", "Z.md:5", "Z.md:6"]
    assert parse_snakemake(list(cmds[0].words)) == SnakemakeCall(("a",), ("config/paper.yaml",), True, ())


def test_a_broken_hab_command_fails_and_a_good_one_parses() -> None:
    targets = make_targets((REPO / "Makefile").read_text())
    good = Command(("hab", "raw", "plan", "--config", "config/config.yaml"), "D.md:1")
    assert check_command(good, targets) is None
    assert check_command(Command(("hab", "soundings", "import", "FILES...", "--out", "x/{month}"), "D.md:2"),
                         targets) is None
    bad = check_command(Command(("hab", "raw", "plann"), "D.md:3"), targets)
    assert bad is not None and bad.startswith("D.md:3:") and "invalid choice" in bad
    assert "unrecognized" in check_command(Command(("hab", "train", "2023-07", "--stepz", "3"), "D.md:4"), targets)
    # in prose: a subcommand's name, or a fragment showing its options
    assert check_command(Command(("hab", "tune"), "D.md:5", inline=True), targets) is None
    assert check_command(Command(("hab", "train", "--steps", "0"), "D.md:6", inline=True), targets) is None
    assert "no subcommand tunes" in check_command(Command(("hab", "tunes"), "D.md:7", inline=True), targets)
    assert check_command(Command(("hab", "evaluate", "run|tables"), "D.md:10", inline=True), targets) is None
    assert "no subcommand tabels" in check_command(Command(("hab", "evaluate", "run|tabels"), "D.md:11", inline=True),
                                                   targets)
    assert "hab soundings has no subcommand imports" in check_command(
        Command(("hab", "soundings", "imports"), "D.md:9", inline=True), targets)
    assert "no option --stepz" in check_command(Command(("hab", "train", "[--stepz", "N]"), "D.md:8", inline=True),
                                                targets)


def test_a_missing_make_target_or_module_fails() -> None:
    targets = make_targets("a:\n\techo\n.PHONY: b c\nd: a\n")
    assert targets >= {"a", "b", "c", "d"}
    assert check_command(Command(("make", "demo"), "M.md:1"), {"demo"}) is None
    assert "no target demoo" in check_command(Command(("make", "demoo"), "M.md:2"), {"demo"})
    assert check_command(Command(("python", "-m", "hab.report.readme"), "M.md:3"), set()) is None
    assert "no module" in check_command(Command(("python", "-m", "hab.report.readmee"), "M.md:4"), set())


def test_a_renamed_module_function_or_path_fails() -> None:
    assert "defined in hab.agents.checkpoints" in resolve_dotted("hab.agents.train.CheckpointStore.lock")
    assert resolve_dotted("hab.sim.BatchSimulator") is None  # a package's re-export is its public name
    text = ("`hab.core.io.write_text_atomic` and `hab.core.io.atomic_path()` exist; "
            "`hab.experiments.experiment_tables` is gone,\n`hab.core.io.no_such_function` too, "
            "and `hab/sim/{dynamics,reward}.py` exist but `src/hab/sim/{dynamics,rewards}.py` does not.\n"
            "`results/x.csv` and `tests/fixtures/<service>/` are not checked.\n")
    errors = check_names(text, "N.md")
    assert len(errors) == 3, errors
    assert errors[0].startswith("N.md:1: `hab.experiments.experiment_tables`")
    assert "no_such_function" in errors[1] and errors[2].startswith("N.md:2:") and "rewards.py" in errors[2]


def test_a_stale_config_default_fails() -> None:
    schema = {"properties": {"seed": {"type": "integer"},
                             "train": {"type": "object", "properties": {"total_timesteps": {}, "seeds": {},
                                                                        "device": {}}}}}
    defaults = {"seed": 7, "train": {"total_timesteps": 1_250_000, "seeds": 3, "device": "cpu"}}
    readme = ("## Top level\n\n| key | default | meaning |\n|---|---|---|\n| `seed` | `7` | the seed |\n\n"
              "## `train`\n\n| key | default | meaning |\n|---|---|---|\n"
              "| `total_timesteps` | 1 000 000 | decisions |\n| `seeds`, `device` | 3, cpu | seeds; device |\n")
    errors = check_config_readme(readme, schema, defaults)
    assert errors == ["config/README.md:11: `train.total_timesteps` default stated '1 000 000', "
                      "config/config.yaml has 1250000"]
    assert check_config_readme(readme.replace("1 000 000", "1 250 000"), schema, defaults) == []
    gone = check_config_readme(readme.replace("`seeds`", "`n_seeds`"), schema, defaults)
    assert any("`train.n_seeds` is not in config/schema.yaml" in e for e in gone)
    assert any("`train.seeds` is not documented" in e for e in gone)


def test_a_quoted_result_must_name_its_run_and_hashes_stay_in_history() -> None:
    text = ("The DQN reaches 0.406 in January.\n\n"
            "`snakemake -c2 results/tables/twr50.csv` makes Table 5:\n\n| month | dqn |\n|---|---|\n| 01 | 0.406 |\n\n"
            "<!-- results:begin -->\n0.990 at `9594918`\n<!-- results:end -->\n\n"
            "Measured at e230cfa, TWR50 0.50 (two decimals: not a quoted table value).\n")
    errors = check_figures(text, "F.md")
    assert len(errors) == 2, errors
    assert errors[0].startswith("F.md:1: the figure 0.406 names no run")
    # a paragraph after one that names a run must name its own (only a table leans on its caption)
    after = check_figures("`make demo` makes it.\n\nThe DQN reaches 0.406.\n", "G.md")
    assert len(after) == 1 and after[0].startswith("G.md:3: the figure 0.406")
    assert errors[1].startswith("F.md:13: commit e230cfa")


# ================================================================ the real docs


def _all_commands() -> list[Command]:
    return [c for f in doc_files() for c in extract_commands(f.read_text(), str(f.relative_to(REPO)))]


def test_every_snakemake_command_dry_runs(tmp_path) -> None:  # noqa: ANN001
    commands = [c for c in _all_commands() if c.words[0] == "snakemake"]
    assert len(commands) > 10
    errors = check_snakemake(commands, tmp_path)
    assert not errors, "\n".join(errors)


def test_the_readme_artefact_targets_dry_run(tmp_path) -> None:  # noqa: ANN001
    from hab.report.readme import ARTEFACTS

    ok, log = snakemake_dry_run(sorted({a.target for a in ARTEFACTS}), [], tmp_path)
    assert ok, log


def test_pending_names_are_still_pending(tmp_path) -> None:  # noqa: ANN001
    for name, kind in PENDING.items():
        exists = (REPO / name).exists() if kind == "path" else snakemake_dry_run([name], [], tmp_path)[0]
        assert not exists, f"{name} exists now: remove it from PENDING in tests/test_docs.py"


def test_every_hab_make_and_python_command_parses() -> None:
    targets = make_targets((REPO / "Makefile").read_text())
    commands = [c for c in _all_commands() if c.words[0] != "snakemake"]
    assert any(c.words[0] == "hab" for c in commands) and any(c.words[0] == "make" for c in commands)
    errors = [e for c in commands if (e := check_command(c, targets))]
    assert not errors, "\n".join(errors)


@pytest.mark.parametrize("doc", doc_files(), ids=lambda p: str(p.relative_to(REPO)))
def test_every_named_module_function_and_path_exists(doc: Path) -> None:
    errors = check_names(doc.read_text(), str(doc.relative_to(REPO)))
    assert not errors, "\n".join(errors)


def test_config_readme_matches_schema_and_defaults() -> None:
    schema = yaml.safe_load((REPO / "config" / "schema.yaml").read_text())
    defaults = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    errors = check_config_readme((REPO / "config" / "README.md").read_text(), schema, defaults)
    assert not errors, "\n".join(errors)


# Pages whose measured figures and commits still stand inline, with who moves them into docs/history.md.
# Strict: once a page passes, its entry must go.
HISTORY_INLINE: dict[str, str] = {}


def _figure_docs() -> list:
    docs = [d for d in doc_files() if d.parent.name == "docs" or (d.name == "README.md" and d.parent == REPO)]
    return [pytest.param(d, marks=pytest.mark.xfail(strict=True, reason=HISTORY_INLINE[d.relative_to(REPO).as_posix()]))
            if d.relative_to(REPO).as_posix() in HISTORY_INLINE else d for d in docs]


@pytest.mark.parametrize("doc", _figure_docs(), ids=lambda p: str(p.relative_to(REPO)))
def test_quoted_results_name_their_run(doc: Path) -> None:
    if doc.relative_to(REPO).as_posix() == HISTORY:
        pytest.skip("the dated history is where measured figures and commits live")
    errors = check_figures(doc.read_text(), str(doc.relative_to(REPO)))
    assert not errors, "\n".join(errors)
