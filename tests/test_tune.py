"""A short Optuna study on a month's cubes: trials, pruning reports, best.yaml as a config overlay."""

from __future__ import annotations

import optuna
import pytest
import yaml
from test_train import MONTH, short_sim, tiny, write_toy_cubes

from hab.agents.studies import NET_ARCHS
from hab.agents.tune import params_to_dqn, suggest_dqn, trial_config, tune_month
from hab.core.config import DEFAULT_CONFIG, load_config


@pytest.fixture(scope="module")
def toy_results(tmp_path_factory):
    results = tmp_path_factory.mktemp("results")
    write_toy_cubes(results)
    return results


def small_tune_cfg(cfg):
    cfg = short_sim(tiny(cfg, n_envs=16, pool_candidates=200), steps=120)  # 2 h: ~60 km of drift
    return cfg.with_({"tune": {"timesteps_per_trial": 480, "validation_episodes": 16, "reports_per_trial": 2,
                               "startup_trials": 1}})


def test_suggested_params_round_trip_into_the_config(cfg):
    trial = optuna.trial.FixedTrial({"learning_rate": 3e-5, "exploration_initial_eps": 0.4,
                                     "exploration_final_eps": 0.1, "exploration_fraction": 0.3, "net_arch": "paper",
                                     "batch_size": 512, "train_freq": 4, "gamma": 0.99,
                                     "target_update_interval": 4000})
    dqn = suggest_dqn(trial)
    assert dqn["net_arch"] == NET_ARCHS["paper"] == [512, 512, 256]
    tc = trial_config(cfg, dqn)
    assert tc.train.total_timesteps == cfg.tune.timesteps_per_trial
    assert tc.train.dqn["learning_rate"] == 3e-5 and tc.train.dqn["buffer_size"] == cfg.train.dqn["buffer_size"]
    assert params_to_dqn(trial.params) == dqn


def test_short_study_writes_best_yaml_and_resumes(cfg, toy_results, tmp_path):
    cfg = small_tune_cfg(cfg)
    storage = f"sqlite:///{tmp_path / 'db' / 'optuna.db'}"
    best = tmp_path / "tuning" / MONTH / "best.yaml"
    study = tune_month(cfg, MONTH, storage, "toy", n_trials=3, results_dir=toy_results, out_yaml=best)
    finished = [t for t in study.trials if t.state in (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED)]
    assert len(finished) == 3
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    assert complete and all(0.0 <= t.value <= 1.0 for t in complete)
    # the objective tells trials apart: each trial's last reported validation TWR50 (pruned ones included)
    last = [t.intermediate_values[max(t.intermediate_values)] for t in finished]
    assert len(set(last)) > 1, last
    assert all(len(t.intermediate_values) >= 1 for t in finished)  # reports for the pruner
    # best.yaml is a `train:` overlay that the config loader accepts
    overlay = yaml.safe_load(best.read_text())
    assert set(overlay) == {"train"} and set(overlay["train"]) == {"dqn"}
    merged = load_config(DEFAULT_CONFIG, best)
    assert merged.train.dqn["learning_rate"] == study.best_params["learning_rate"]
    assert merged.train.dqn["net_arch"] == NET_ARCHS[study.best_params["net_arch"]]
    assert f"{study.best_value:.4f}" in best.read_text()
    # a rerun against the same storage continues the study: it already holds 3 trials
    again = tune_month(cfg, MONTH, storage, "toy", n_trials=3, results_dir=toy_results)
    assert len(again.trials) == 3
    more = tune_month(cfg, MONTH, storage, "toy", n_trials=4, results_dir=toy_results)
    assert len(more.trials) == 4


def test_validation_needs_enough_episodes(cfg, toy_results, tmp_path):
    cfg = small_tune_cfg(cfg)
    cfg = cfg.with_("train.score_threshold", 1.0)
    with pytest.raises(ValueError, match="validation"):
        tune_month(cfg, MONTH, f"sqlite:///{tmp_path / 'o.db'}", "x", 1, results_dir=toy_results)


def test_study_name_follows_what_trials_depend_on(cfg):
    from hab.agents.studies import study_name

    def changed(overlay):
        return study_name(cfg.with_(overlay), MONTH)

    name = study_name(cfg, MONTH)
    assert name.startswith(f"hab-dqn-{MONTH}-") and name == study_name(cfg, MONTH)
    # more trials, another storage, another device: the same study, continued
    assert changed({"tune": {"trials": 99, "storage": "sqlite:///elsewhere.db"}, "train": {"seeds": 5}}) == name
    # anything a trial's result depends on: a new study
    for overlay in ({"train": {"dqn": {"gamma": 0.5}}}, {"tune": {"timesteps_per_trial": 1234}},
                    {"sim": {"reward": "google"}}, {"seed": 7}):
        assert changed(overlay) != name, overlay


def test_every_choice_of_the_search_space_is_a_valid_config(cfg):
    """Each categorical choice and each float bound of SEARCH_SPACE makes a config the schema accepts."""
    from hab.agents.studies import SEARCH_SPACE

    for name, (kind, *args) in SEARCH_SPACE.items():
        values = args[:2] if kind == "float" else list(args[0])
        for value in values:
            dqn = params_to_dqn({name: value})
            cfg.with_({"train": {"dqn": dqn}}, validate=True)  # raises on a bad value


# A closed port on this host: connecting is refused at once.
BAD_URL = "postgresql+psycopg2://hab:s3cret-pw@127.0.0.1:1/optuna"


def test_an_unreachable_database_names_the_url_without_its_password():
    from hab.agents.tune import StorageError, open_storage, redact_url

    assert redact_url(BAD_URL) == "postgresql+psycopg2://hab:***@127.0.0.1:1/optuna"
    with pytest.raises(StorageError) as err:
        open_storage(BAD_URL)
    msg = str(err.value)
    assert "postgresql+psycopg2://hab:***@127.0.0.1:1/optuna" in msg and "s3cret-pw" not in msg
    assert "cannot open" in msg


def test_hab_tune_on_an_unreachable_database_fails_cleanly(tmp_path):
    """The command exits with the storage's message (no traceback, no password) and writes nothing."""
    import subprocess
    import sys

    out = tmp_path / "tuning" / MONTH / "best.yaml"
    run = subprocess.run([sys.executable, "-m", "hab.cli", "tune", MONTH, "--storage", BAD_URL, "--results",
                          str(tmp_path / "results"), "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert run.returncode != 0
    assert "hab:***@127.0.0.1:1/optuna" in run.stderr and "s3cret-pw" not in run.stderr + run.stdout
    assert "Traceback" not in run.stderr
    assert not out.parent.exists() and not (tmp_path / "results").exists()


def test_a_full_study_runs_no_trial(cfg, tmp_path):
    """A study that holds its n_trials finished trials is left alone: no environment is even built."""
    from hab.agents.tune import create_study, optimize

    study = create_study(cfg, f"sqlite:///{tmp_path / 'o.db'}", "full")
    for value in (0.2, 0.4):
        study.add_trial(optuna.trial.create_trial(value=value))

    def no_env(seed):
        raise AssertionError("a full study built an environment")

    assert len(optimize(study, cfg, MONTH, no_env, lambda m: 0.0, n_trials=2).trials) == 2


def test_which_trials_hold_a_place_in_the_study():
    from datetime import datetime, timedelta

    from hab.agents.tune import holds_place

    now = datetime(2026, 1, 1, 12)
    old = now - timedelta(hours=1)
    S = optuna.trial.TrialState

    def trial(state, start, attrs=None):
        t = optuna.trial.create_trial(state=state, value=0.1 if state == S.COMPLETE else None, user_attrs=attrs or {})
        t.datetime_start = start
        return t

    assert holds_place(trial(S.COMPLETE, old), now, 120)
    assert holds_place(trial(S.WAITING, None), now, 120)
    assert holds_place(trial(S.RUNNING, old, {"worker": "vm:1"}), now, 120)  # a live worker's (heartbeats)
    assert holds_place(trial(S.RUNNING, now - timedelta(seconds=5)), now, 120)  # just asked for
    assert not holds_place(trial(S.RUNNING, old), now, 120)  # left by a worker without heartbeats
    assert not holds_place(trial(S.FAIL, old, {"worker": "vm:1"}), now, 120)
