"""The workflow beyond one machine, on real services: a SLURM cluster and an Optuna study on PostgreSQL.

The services come from the project's scripts (cluster/slurm-up.sh, cluster/postgres-up.sh); a test
that needs one skips, naming the script, where it is not up. Where it is up, it runs in full:

- two `hab tune` workers fill one PostgreSQL study to exactly N trials while one is killed
  mid-trial (heartbeat, stale trial failed and retried), and the importance table is built from it;
- `snakemake --profile cluster/profile` runs the tiny integration config (.test/config.yaml) as
  SLURM jobs, one training job cancelled with scancel and retried, and its tables equal the golden
  ones (tests/golden/; a local run's where there are none); sacct lists every job with the
  profile's resources; then the tuned-model chain (`tuned`);
- a profile with an account SLURM does not know is refused, naming the job, with nothing written.

`make cluster-check` starts both services and runs this file, the end-to-end SLURM runs (minutes)
included, which only it runs (HAB_CLUSTER_CHECK=1); with HAB_CLUSTER_REPORT=DIR each test also
writes what it measured (sacct listing, trial table, timings) to DIR.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]
CLUSTER = REPO / "cluster"
STATE = Path(os.environ.get("HAB_CLUSTER_STATE", CLUSTER / "state"))
PROFILE = CLUSTER / "profile" / "config.yaml"
TEST_CONFIG = REPO / ".test" / "config.yaml"
MONTH = "2023-07"


def postgres_url() -> str | None:
    """The storage URL of the running cluster/postgres-up.sh server (HAB_POSTGRES_URL overrides), or None."""
    url = os.environ.get("HAB_POSTGRES_URL") or ((STATE / "postgres.url").read_text().strip()
                                                  if (STATE / "postgres.url").is_file() else None)
    if not url:
        return None
    try:
        import sqlalchemy

        engine = sqlalchemy.create_engine(url, connect_args={"connect_timeout": 3})
        with engine.connect():
            pass
        engine.dispose()
    except Exception:
        return None
    return url


def slurm_up() -> bool:
    """Whether a SLURM controller answers (cluster/slurm-up.sh's, or any the commands find)."""
    if shutil.which("scontrol") is None or shutil.which("sbatch") is None:
        return False
    try:
        ping = subprocess.run(["scontrol", "ping"], capture_output=True, text=True, timeout=20)
        acct = subprocess.run(["sacct", "-n", "-X", "-S", "now"], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return ping.returncode == 0 and "UP" in ping.stdout and acct.returncode == 0


PG_URL = postgres_url()
needs_postgres = pytest.mark.skipif(PG_URL is None, reason="no PostgreSQL server: start one with cluster/postgres-up.sh")
needs_slurm = pytest.mark.skipif(
    os.environ.get("CI") == "true" or not slurm_up(),
    reason="no SLURM cluster (with accounting): start one with cluster/slurm-up.sh (CI never does)")


# The end-to-end runs on SLURM take minutes of both cores: only `make cluster-check` (cluster/check.sh)
# runs them, not every suite that finds the cluster up on a shared machine.
needs_cluster_check = pytest.mark.skipif(
    os.environ.get("HAB_CLUSTER_CHECK") != "1",
    reason="the integration config on SLURM (minutes): make cluster-check runs it (cluster/check.sh starts the cluster)")


def record(name: str, text: str) -> None:
    """Write a measurement to $HAB_CLUSTER_REPORT/NAME (when set) and print it."""
    print(f"\n== {name}\n{text}")
    out = os.environ.get("HAB_CLUSTER_REPORT")
    if out:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / name).write_text(text + "\n")


# --- always: the scripts and the profiles ---------------------------------------------------------


@pytest.mark.parametrize("script", sorted(p.name for p in CLUSTER.glob("*.sh")))
def test_cluster_scripts_parse_and_stop_only_their_pids(script):
    path = CLUSTER / script
    assert subprocess.run(["bash", "-n", str(path)], capture_output=True).returncode == 0
    text = path.read_text()
    for broad in ("pkill", "killall", "systemctl", "service "):
        assert broad not in text, f"{script} uses {broad}: stop only the pids the scripts recorded"


def test_local_profile_mirrors_the_shipped_profile():
    """cluster/profile is profiles/slurm with this machine's sizes: same executor, retries and rules."""
    shipped = yaml.safe_load((REPO / "profiles" / "slurm" / "config.yaml").read_text())
    local = yaml.safe_load(PROFILE.read_text())
    assert shipped["executor"] == local["executor"] == "slurm"
    assert local["retries"] == shipped["retries"] >= 1
    assert local["slurm-status-command"] == shipped["slurm-status-command"] == "squeue"  # see the profile
    assert set(local["set-threads"]) == set(shipped["set-threads"])
    assert set(local["set-resources"]) == set(shipped["set-resources"])
    for section in (shipped, local):
        assert {"slurm_account", "slurm_partition", "runtime", "mem_mb"} <= set(section["default-resources"])
    # every rule that trains is sized (and threaded) in both: it is the expensive job of a study
    for rule in ("train", "train_tuned", "tune"):
        assert rule in shipped["set-resources"] and rule in shipped["set-threads"], rule


# --- PostgreSQL: two workers on one study ---------------------------------------------------------


def _trials(url: str, study: str):
    import optuna

    return optuna.load_study(study_name=study, storage=url).get_trials(deepcopy=False)


@needs_postgres
@pytest.mark.slow
def test_two_workers_fill_one_postgres_study_exactly(cfg, tmp_path):
    """Two `hab tune` processes share one study; one is killed mid-trial. The study ends with
    exactly N finished trials, unique numbers, nothing RUNNING, the killed trial failed and its
    parameters retried; the importance table is built from it."""
    import optuna
    from test_train import write_toy_cubes
    from test_tune import small_tune_cfg

    from hab.experiments.importance import run_importance, run_importance_table

    n = 6
    results = tmp_path / "results"
    write_toy_cubes(results)
    # trials of 4 800 env steps (several seconds each): long enough that the poll below sees worker 0
    # in its second trial before it finishes all of them (at the toy config's 480 a trial took 0.3-0.7 s;
    # at 2 400, with another job on the cores, worker 0 once finished its trials between two polls)
    icfg = small_tune_cfg(cfg).with_({"tune": {"startup_trials": n, "storage": PG_URL, "timesteps_per_trial": 4800},
                                      "experiments": {"tuning_trials": n}})
    conf = tmp_path / "tune.yaml"
    conf.write_text(yaml.safe_dump(icfg.to_dict()))
    study = f"test-two-workers-{os.getpid()}-{time.time_ns()}"

    def worker(i: int) -> subprocess.Popen:
        log = (tmp_path / f"worker{i}.log").open("w")
        return subprocess.Popen(
            [sys.executable, "-m", "hab.cli", "tune", MONTH, "--config", str(conf), "--results", str(results),
             "--study", study, "--trials", str(n), "--heartbeat", "2", "--out", str(tmp_path / f"best{i}.yaml")],
            stdout=log, stderr=subprocess.STDOUT, cwd=REPO)

    t0 = time.monotonic()
    a, b = worker(0), worker(1)
    try:
        # kill worker a while it runs its second trial (both workers have finished trials by then)
        killed = None
        deadline = time.monotonic() + 300
        while killed is None and time.monotonic() < deadline:
            time.sleep(0.2)
            try:
                mine = [t for t in _trials(PG_URL, study) if t.user_attrs.get("worker", "").endswith(f":{a.pid}")]
            except KeyError:  # the study is not created yet
                continue
            running = [t for t in mine if t.state == optuna.trial.TrialState.RUNNING]
            if running and len(mine) >= 2:
                a.send_signal(signal.SIGKILL)
                killed = running[0].number
            assert a.poll() is None or killed is not None, (tmp_path / "worker0.log").read_text()[-3000:]
        assert killed is not None, "worker 0 never ran a second trial"
        a.wait(timeout=30)
        assert b.wait(timeout=600) == 0, (tmp_path / "worker1.log").read_text()[-3000:]
    finally:
        for p in (a, b):
            if p.poll() is None:
                p.kill()
    wall = time.monotonic() - t0

    S = optuna.trial.TrialState
    trials = _trials(PG_URL, study)
    numbers = [t.number for t in trials]
    finished = [t for t in trials if t.state in (S.COMPLETE, S.PRUNED)]
    assert len(numbers) == len(set(numbers)), f"duplicate trial numbers: {numbers}"
    assert len(finished) == n, [(t.number, t.state.name) for t in trials]
    assert not [t for t in trials if t.state in (S.RUNNING, S.WAITING)]
    dead = next(t for t in trials if t.number == killed)
    assert dead.state == S.FAIL
    retry = [t for t in trials if t.system_attrs.get("failed_trial") == killed]
    # the retry takes every parameter the killed trial had drawn (it may have been killed before drawing all)
    assert len(retry) == 1 and retry[0].state in (S.COMPLETE, S.PRUNED), retry
    assert dead.params.items() <= retry[0].params.items(), (dead.params, retry[0].params)
    # the workers sample with seeds of their own: no two trials but a retry share their parameters
    drawn = [tuple(sorted(t.params.items())) for t in finished if t is not retry[0]]
    assert len(drawn) == len(set(drawn)), drawn
    # every FAIL trial is the killed one or one asked for once the study was full (never run)
    assert all(t.number == killed or "not_run" in t.user_attrs for t in trials if t.state == S.FAIL)
    assert (tmp_path / "best1.yaml").is_file() and not (tmp_path / "best0.yaml").exists()
    assert len({t.user_attrs["worker"] for t in finished}) == 2  # both workers finished trials

    # the importance table from this study (no new trial: it holds experiments.tuning_trials)
    imp = tmp_path / "importance.csv"
    frame = run_importance(icfg, MONTH, (results / "winds/synthetic" / f"{MONTH}.zarr",
                                         results / "winds/forecast" / f"{MONTH}.zarr"), imp, study=study)
    table = run_importance_table([imp], tmp_path / "tuning_importance.csv", tmp_path / "tuning_importance.png")
    assert len(_trials(PG_URL, study)) == len(trials)
    assert abs(frame["importance"].sum() - 1.0) < 1e-6 and (table["trials_complete"] >= 2).all()

    rows = pd.DataFrame([{"number": t.number, "state": t.state.name, "worker": t.user_attrs.get("worker", ""),
                          "retry_of": t.system_attrs.get("failed_trial", ""),
                          "not_run": "yes" if "not_run" in t.user_attrs else "",
                          "value": t.value, "learning_rate": t.params.get("learning_rate")} for t in trials])
    record("postgres_study.txt",
           f"study {study} on {_redacted(PG_URL)}: {len(finished)} finished trials (asked for {n}), "
           f"{len(trials)} in all, numbers unique: {len(set(numbers)) == len(numbers)}, RUNNING left: 0; "
           f"worker 0 (pid {a.pid}) killed during trial {killed}; wall {wall:.1f} s\n"
           f"{rows.to_string(index=False)}\n\nimportance table from this study:\n{table.to_string(index=False)}")
    optuna.delete_study(study_name=study, storage=PG_URL)


def _redacted(url: str) -> str:
    from hab.agents.tune import redact_url

    return redact_url(url)


# --- SLURM --------------------------------------------------------------------------------------


def _snakemake(workdir: Path, *args: str, profile: Path | None = PROFILE, timeout: int = 1800
               ) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(workdir)]
    cmd += ["--profile", str(profile.parent)] if profile else ["-c2"]
    env = {k: v for k, v in os.environ.items() if k != "SLURM_CONF"}
    return subprocess.run([*cmd, *args, "--configfile", str(TEST_CONFIG)], capture_output=True, text=True,
                          timeout=timeout, env=env)


def _sacct(*args: str) -> str:
    return subprocess.run(["sacct", *args], capture_output=True, text=True, check=True, timeout=60).stdout


@needs_slurm
def test_sbatch_submission_overhead(tmp_path):
    """One `sleep 1` job: seconds from sbatch to its start, to its end, and until sacct reports it."""
    t0 = time.monotonic()
    out = subprocess.run(["sbatch", "--parsable", "-A", "hab", "-p", "cpu", "-t", "5", "--mem", "100",
                          "-o", str(tmp_path / "job.out"), "-J", "hab-overhead", "--wrap", "date +%s.%N; sleep 1"],
                         capture_output=True, text=True, check=True, timeout=60)
    job = out.stdout.strip().split(";")[0]
    submitted = time.monotonic() - t0
    state, ended = "", None
    while time.monotonic() - t0 < 120:
        state = _sacct("-n", "-X", "-P", "-j", job, "-o", "State").strip()
        if state == "COMPLETED":
            ended = time.monotonic() - t0
            break
        time.sleep(0.2)
    assert state == "COMPLETED", state
    started = float((tmp_path / "job.out").read_text().split()[0]) - (time.time() - (time.monotonic() - t0))
    record("submission_overhead.txt",
           f"sbatch returned after {submitted:.2f} s; the job started {started:.2f} s after sbatch; sacct said "
           f"COMPLETED {ended:.2f} s after sbatch (job: sleep 1)")


@needs_slurm
@pytest.mark.parametrize("key, value, refusal", [
    ("slurm_account", "no-such-account", "appears to be invalid"),  # the executor asks sacctmgr first
    ("slurm_partition", "no-such-partition", "invalid partition"),  # sbatch's own refusal
])
def test_a_profile_slurm_refuses_fails_naming_the_job(tmp_path, key, value, refusal):
    """A profile with an account or partition SLURM does not know: the refusal, naming the job's
    rule, and nothing written."""
    profile = tmp_path / "profile" / "config.yaml"
    profile.parent.mkdir()
    data = yaml.safe_load(PROFILE.read_text())
    data["default-resources"][key] = value
    profile.write_text(yaml.safe_dump(data))
    run = _snakemake(tmp_path / "work", str(Path("results/winds/synthetic") / f"{MONTH}.zarr"), profile=profile,
                     timeout=600)
    text = run.stdout + run.stderr
    assert run.returncode != 0
    assert refusal in text.lower() or refusal in text, text[-4000:]
    assert "Error in rule synthetic_cube" in text, text[-4000:]
    assert not (tmp_path / "work/results/winds/synthetic" / f"{MONTH}.zarr").exists()
    assert not list((tmp_path / "work/.snakemake/incomplete").glob("*"))
    lines = [line.strip() for line in text.splitlines() if refusal in line.lower() or "Error in rule" in line]
    record(f"bad_{key}.txt", f"snakemake exit {run.returncode}\n" + "\n".join(lines[:4]))


# The integration config's tables: the committed golden ones where they exist (tests/golden.py),
# else a local run's.
try:
    from golden import GOLDEN, assert_golden
    from golden import TARGETS as GOLDEN_TARGETS
except ImportError:
    GOLDEN = None
HAS_GOLDEN = GOLDEN is not None and (GOLDEN / "meta.json").is_file()
TABLES = ("twr50", "policies", "forecast_score_mean")
TARGETS = list(GOLDEN_TARGETS) if HAS_GOLDEN else [f"results/tables/{t}.csv" for t in TABLES]


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    """The integration config's tables built locally (-c2): what the cluster run must equal where
    there are no golden tables."""
    work = tmp_path_factory.mktemp("local")
    t0 = time.monotonic()
    run = _snakemake(work, *TARGETS, profile=None)
    assert run.returncode == 0, run.stderr[-6000:]
    return work, time.monotonic() - t0


def _cancel_first_training(work: Path, stop: list, cancelled: list) -> None:
    """Poll squeue; scancel the run's (in `work`) first training job 8 s after it starts running (once)."""
    while not stop and not cancelled:
        q = subprocess.run(["squeue", "-h", "-o", "%i|%T|%k|%M|%Z"], capture_output=True, text=True).stdout
        for line in q.splitlines():
            job, state, comment, elapsed, workdir = line.split("|")
            seconds = sum(int(x) * 60**i for i, x in enumerate(reversed(elapsed.split("-")[-1].split(":"))))
            if (comment.startswith("rule_train_wildcards") and state == "RUNNING" and seconds >= 8
                    and Path(workdir) == work):
                subprocess.run(["scancel", job], check=True)
                cancelled.append((job, comment))
                return
        time.sleep(0.5)


@pytest.fixture(scope="module")
def slurm_run(tmp_path_factory):
    """The integration config on SLURM with the local profile, a training job cancelled mid-run."""
    import threading

    work = tmp_path_factory.mktemp("slurm")
    stop: list = []
    cancelled: list = []
    watcher = threading.Thread(target=_cancel_first_training, args=(work, stop, cancelled), daemon=True)
    start = time.strftime("%Y-%m-%dT%H:%M:%S")
    t0 = time.monotonic()
    watcher.start()
    try:
        run = _snakemake(work, *TARGETS)
    finally:
        stop.append(True)
    wall = time.monotonic() - t0
    assert run.returncode == 0, (run.stdout + run.stderr)[-8000:]
    return {"work": work, "wall": wall, "start": start, "cancelled": cancelled, "log": run.stdout + run.stderr}


SACCT_FORMAT = "JobID,Comment%45,Account,Partition,ReqCPUS,ReqMem,Timelimit,State,Elapsed"


@needs_slurm
@needs_cluster_check
@pytest.mark.slow
def test_integration_config_on_slurm_equals_the_local_run(request, slurm_run):
    work = slurm_run["work"]
    if HAS_GOLDEN:
        assert_golden(work)
        compared = f"equal to the golden tables ({', '.join(Path(t).name for t in TARGETS)})"
    else:
        local, local_s = request.getfixturevalue("local_run")
        for name in TABLES:
            got = pd.read_csv(work / f"results/tables/{name}.csv")
            want = pd.read_csv(local / f"results/tables/{name}.csv")
            pd.testing.assert_frame_equal(got, want, check_exact=True, obj=name)
        compared = f"identical to a local -c2 run's ({local_s:.0f} s): {', '.join(TABLES)}"
    # nothing was written beside the declared outputs' folders by a job (SLURM's default slurm-%j.out)
    assert not list(work.glob("slurm-*.out")) and not list(REPO.glob("slurm-*.out"))
    # every job that is not a localrule went through sbatch, with the profile's resources
    listing = _sacct("-X", "-P", "-n", "-S", slurm_run["start"], "-o", "JobID,Comment,Account,Partition,ReqCPUS,"
                     "ReqMem,Timelimit,State,WorkDir")
    jobs = [dict(zip(("id", "comment", "account", "partition", "cpus", "mem", "limit", "state", "workdir"),
                     line.split("|"))) for line in listing.splitlines() if "rule_" in line]
    jobs = [j for j in jobs if Path(j["workdir"]) == work]  # this run's, not another's on the same cluster
    rules = {j["comment"].split("_wildcards")[0].removeprefix("rule_") for j in jobs}
    remote = {line.split()[1].rstrip(":") for line in slurm_run["log"].splitlines() if line.startswith("rule ")}
    assert rules == remote and {"train", "evaluate_learned", "score"} <= rules, (rules, remote)
    profile = yaml.safe_load(PROFILE.read_text())
    for j in jobs:
        rule = j["comment"].split("_wildcards")[0].removeprefix("rule_")
        res = {**profile["default-resources"], **profile["set-resources"].get(rule, {})}
        assert j["account"] == res["slurm_account"] and j["partition"] == res["slurm_partition"], j
        if rule in profile["set-resources"] and "mem_mb" in profile["set-resources"][rule]:
            assert j["mem"] == f"{res['mem_mb']}M", j
        if rule in profile["set-resources"] and "runtime" in profile["set-resources"][rule]:
            assert j["limit"] == time.strftime("%H:%M:%S", time.gmtime(60 * res["runtime"])), j
    # the cancelled training job was retried (the profile's retries: 1) and its retry completed
    assert slurm_run["cancelled"], "no training job was cancelled"
    job, comment = slurm_run["cancelled"][0]
    states = [(j["id"], j["state"]) for j in jobs if j["comment"] == comment]
    assert states[0] == (job, "CANCELLED by 0") or states[0][1].startswith("CANCELLED"), states
    assert len(states) == 2 and states[1][1] == "COMPLETED", states
    ids = ",".join(j["id"] for j in jobs)
    record("sacct_test_run.txt", _sacct("-X", "-j", ids, "-o", SACCT_FORMAT))
    record("test_run_timings.txt",
           f"SLURM run {slurm_run['wall']:.0f} s (cancelled and retried: job {job}, {comment}); tables {compared}")


@needs_slurm
@needs_cluster_check
@pytest.mark.slow
def test_tuned_target_on_slurm(slurm_run):
    """The study -> best.yaml -> train_tuned -> evaluate chain as one target, beside the default DQN."""
    work = slurm_run["work"]
    t0 = time.monotonic()
    run = _snakemake(work, "tuned")
    assert run.returncode == 0, (run.stdout + run.stderr)[-8000:]
    wall = time.monotonic() - t0
    seeds = yaml.safe_load(TEST_CONFIG.read_text())["train"]["seeds"]
    for k in range(seeds):
        assert (work / f"results/models/{MONTH}/tuned/seed{k}/dqn.zip").is_file()
    best = yaml.safe_load((work / f"results/tuning/{MONTH}/best.yaml").read_text())
    assert set(best) == {"train"}
    table = pd.read_csv(work / "results/tables/policies_tuned.csv")
    assert {"dqn", "dqn_tuned", "greedy", "oracle"} <= set(table["policy"])
    tuned = table.set_index("policy").loc["dqn_tuned"]
    assert tuned["seeds"] == seeds and pd.notna(tuned["counted_twr50_minus_dqn"])
    cols = ["policy", "seeds", "counted_twr50_mean", "counted_twr50_ci_lo", "counted_twr50_ci_hi",
            "counted_twr50_minus_greedy", "counted_twr50_minus_dqn", "counted_twr50_minus_dqn_ci_lo",
            "counted_twr50_minus_dqn_ci_hi"]
    record("tuned_vs_default.txt",
           f"snakemake --profile cluster/profile tuned: {wall:.0f} s; best.yaml: {best}\n"
           f"{table[[c for c in cols if c in table.columns]].to_string(index=False)}")
