"""A short Optuna study on a month's cubes: trials, pruning reports, best.yaml as a config overlay."""

from __future__ import annotations

import dataclasses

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
    tune = dataclasses.replace(cfg.tune, timesteps_per_trial=480, validation_episodes=16, reports_per_trial=2,
                               startup_trials=1)
    return dataclasses.replace(cfg, tune=tune)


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
    assert len({t.value for t in complete}) > 1 or len(complete) == 1  # the objective tells trials apart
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
    cfg = dataclasses.replace(cfg, train=dataclasses.replace(cfg.train, score_threshold=1.0))
    with pytest.raises(ValueError, match="validation"):
        tune_month(cfg, MONTH, f"sqlite:///{tmp_path / 'o.db'}", "x", 1, results_dir=toy_results)


def test_study_name_follows_what_trials_depend_on(cfg):
    from hab.agents.studies import study_name
    from hab.core.config import deep_merge, from_dict

    def changed(overlay):
        return study_name(from_dict(deep_merge(cfg.to_dict(), overlay)), MONTH)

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
    from hab.core.config import deep_merge, from_dict

    for name, (kind, *args) in SEARCH_SPACE.items():
        values = args[:2] if kind == "float" else list(args[0])
        for value in values:
            dqn = params_to_dqn({name: value})
            from_dict(deep_merge(cfg.to_dict(), {"train": {"dqn": dqn}}))  # raises on a bad value
