"""The policy registry: every evaluation policy's facts in one `PolicySpec`.

A policy is known by its entry here and nowhere else: its kind (a `baseline` needs no model and
writes one evaluation file per month; a `learned` policy is trained per month and seed and writes
one file per training seed; an `ensemble` flies every seed's model as one controller and writes one
file), how to build its batched controller (`build`, called by
`hab.evaluation.episodes.make_policy_factory`), the config keys it reads beyond the evaluation set's
(`config_keys`: the workflow's job parameters, so a change reruns what it affects), where it sits in
the tables (`order`) and its files (`files`, `models`, through `hab.core.layout.Layout`). The
workflow's rules (`workflow/rules/common.smk`, `eval.smk`), the command line's choices, the tables'
policy order and the evaluation-file discovery all read it: adding a policy is one `register` call
and its class in `hab.agents`.

Imports of the agents are inside the builders, so that reading the registry (the workflow does, at
parse time) loads neither torch nor the simulator's kernels.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Literal

from hab.core.config import keys_with
from hab.core.layout import Layout
from hab.core.rng import TEST_STREAM, generator

if TYPE_CHECKING:
    from hab.agents.policies import DQNPolicy
    from hab.agents.rollout import PolicyFactory
    from hab.core.config import Config
    from hab.winds.lookup import ForecastWinds, SyntheticWinds

Kind = Literal["baseline", "learned", "ensemble"]
KINDS: tuple[str, ...] = ("baseline", "learned", "ensemble")

# The learned controller's own sim keys (its observation and decision interval): not the baselines'
# (the `learned` role of hab.core.config.ROLES).
LEARNED_SIM_KEYS: tuple[str, ...] = keys_with("learned")
DQN_KEYS: tuple[str, ...] = ("eval.dqn_epsilon", "train.algorithm", *LEARNED_SIM_KEYS)

ModelPaths = str | Path | Sequence[str | Path] | None  # one model, or every seed's for an ensemble


@dataclass(frozen=True)
class FactoryContext:
    """What a policy's builder gets: the month, the config, the month's cubes (`SyntheticWinds`,
    `ForecastWinds`), the model(s) of a learned policy and the evaluation stream (its own draws of
    batch b come from `generator(cfg.seed, stream, month, "policy", key, b)`)."""

    name: str
    month: str
    cfg: Config
    synthetic: SyntheticWinds
    forecast: ForecastWinds
    model_path: ModelPaths = None
    stream: str = TEST_STREAM


@dataclass(frozen=True)
class PolicySpec:
    """One evaluation policy: name, kind, builder of its `batch index -> policy` factory, the config
    keys it reads (beyond the evaluation set's), display order in the tables (lowest first) and, for
    a learned policy, whether its models are the tuned ones."""

    name: str
    kind: Kind
    build: Callable[[FactoryContext], PolicyFactory]
    config_keys: tuple[str, ...] = ()
    order: int = 100
    tuned: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"policy {self.name}: kind {self.kind!r} is not one of {KINDS}")

    @property
    def per_seed(self) -> bool:
        """One evaluation file (and model) per training seed: the learned kind."""
        return self.kind == "learned"

    @property
    def needs_models(self) -> bool:
        """It flies trained models (learned, ensemble)."""
        return self.kind != "baseline"

    def files(self, layout: Layout, month: str, seeds: Sequence[int]) -> list[Path]:
        """Its evaluation files of `month` under `layout` (one per seed of `seeds` when learned)."""
        if self.per_seed:
            return [layout.evaluation(month, self.name, k, learned=True) for k in seeds]
        return [layout.evaluation(month, self.name, learned=False)]

    def models(self, layout: Layout, month: str, seeds: Sequence[int]) -> list[Path]:
        """The models it flies in `month` (every seed's; none for a baseline)."""
        return [layout.model(month, k, tuned=self.tuned) for k in seeds] if self.needs_models else []

    def found_files(self, layout: Layout, month: str) -> list[Path]:
        """Its evaluation files of `month` that exist (a learned policy's by seed number)."""
        if self.per_seed:
            return list(layout.evaluation_seeds(month, self.name).values())
        path = layout.evaluation(month, self.name, learned=False)
        return [path] if path.is_file() else []


REGISTRY: dict[str, PolicySpec] = {}


def register(spec: PolicySpec) -> PolicySpec:
    """Add `spec` to the registry (ValueError when its name is taken); returns it."""
    if spec.name in REGISTRY:
        raise ValueError(f"policy {spec.name} is registered already")
    REGISTRY[spec.name] = spec
    return spec


def unregister(name: str) -> None:
    """Remove policy `name` (a test's throw-away entry)."""
    REGISTRY.pop(name, None)


def get(name: str) -> PolicySpec:
    """The spec of policy `name`; ValueError listing the policies when there is none."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown policy {name!r}; choose one of {', '.join(REGISTRY)}") from None


def names(*kinds: str) -> tuple[str, ...]:
    """The registered policies (of `kinds`, all when none), in registration order."""
    return tuple(n for n, s in REGISTRY.items() if not kinds or s.kind in kinds)


def display_order(policies: Iterable[str]) -> list[str]:
    """`policies` (duplicates dropped) in the tables' order: by `PolicySpec.order`, then as given;
    names the registry does not know go last."""
    seen = list(dict.fromkeys(policies))
    return sorted(seen, key=lambda p: (REGISTRY[p].order if p in REGISTRY else 10**9, seen.index(p)))


def policy_config_keys(name: str) -> tuple[str, ...]:
    """The config keys policy `name` reads beyond the evaluation set's."""
    return get(name).config_keys


def eval_files(name: str, month: str, layout: Layout, seeds: Sequence[int]) -> list[str]:
    """The evaluation files (str) of policy `name` in `month` under `layout` (a rule's input)."""
    return [str(p) for p in get(name).files(layout, month, seeds)]


# ---------------------------------------------------------------------------------------------
# The policies
# ---------------------------------------------------------------------------------------------


def load_learned(name: str, month: str, cfg: Config, model_path: ModelPaths) -> DQNPolicy:
    """The DQN controller (`hab.agents.policies.DQNPolicy`) of learned or ensemble policy `name`
    (one model; an ensemble: the models of `model_path`, every seed's, as one), deciding every
    `sim.control_interval_steps`."""
    from hab.agents.policies import DQNPolicy

    spec = get(name)
    paths = [model_path] if isinstance(model_path, (str, Path)) else list(model_path or [])
    if not paths or (spec.per_seed and len(paths) != 1):
        tuned = "tuned/" if spec.tuned else ""
        what = "the month's models, every seed" if spec.kind == "ensemble" else "one model path"
        raise ValueError(f"policy {name} for {month} needs {what} (results/models/{month}/{tuned}seed<k>/dqn.zip)")
    members = [DQNPolicy.load(p, torch_threads=cfg.train.torch_threads, algorithm=cfg.train.algorithm)
               for p in paths]
    return DQNPolicy.ensemble(members).every(cfg.sim.control_interval_steps)


def _dqn(ctx: FactoryContext) -> PolicyFactory:
    """A learned policy's (or an ensemble's) network, flown with the forecast planner's advice when
    the models were trained with it (`train.planner_advice`); epsilon-greedy draws keyed "dqn" for
    the learned ones, by name for an ensemble."""
    from hab.agents.planner_advice import advised_flight

    cfg = ctx.cfg
    dqn = load_learned(ctx.name, ctx.month, cfg, ctx.model_path)
    flown = advised_flight(cfg, ctx.forecast)
    eps, key = cfg.eval.dqn_epsilon, "dqn" if get(ctx.name).per_seed else ctx.name
    if eps > 0.0:
        return lambda b: flown(dqn.exploring(eps, generator(cfg.seed, ctx.stream, ctx.month, "policy", key, b)))
    policy = flown(dqn)
    return lambda b: policy


def _stay(ctx: FactoryContext) -> PolicyFactory:
    from hab.agents.policies import StayPolicy

    return lambda b: StayPolicy()


def _random(ctx: FactoryContext) -> PolicyFactory:
    from hab.agents.policies import RandomPolicy

    return lambda b: RandomPolicy(generator(ctx.cfg.seed, ctx.stream, ctx.month, "policy", "random", b))


def _greedy(ctx: FactoryContext) -> PolicyFactory:
    from hab.agents.policies import GreedyPolicy

    s = ctx.cfg.sim
    return lambda b: GreedyPolicy(s.altitude_min_m, s.altitude_max_m, ctx.cfg.eval.greedy_tolerance_m)


def _oracle(ctx: FactoryContext) -> PolicyFactory:
    from hab.agents.oracle import OraclePolicy

    oracle = OraclePolicy(ctx.synthetic, ctx.forecast, ctx.cfg.sim, ctx.cfg.eval.oracle)
    return lambda b: oracle


def _forecast_planner(ctx: FactoryContext) -> PolicyFactory:
    from hab.agents.planner import DecidingPlannerPolicy, ForecastPlannerPolicy

    # the forecast alone: the planner gets no handle on the synthetic (true) winds
    planner = ForecastPlannerPolicy(ctx.forecast, ctx.cfg.sim, ctx.cfg.eval.forecast_planner)
    if ctx.cfg.eval.forecast_planner.every_step:
        return lambda b: planner
    return lambda b: DecidingPlannerPolicy(planner, ctx.cfg.sim.control_interval_steps)


register(PolicySpec("dqn", "learned", _dqn, DQN_KEYS, order=0))
register(PolicySpec("stay", "baseline", _stay, order=3))
register(PolicySpec("random", "baseline", _random, order=4))
register(PolicySpec("greedy", "baseline", _greedy, ("eval.greedy_tolerance_m",), order=5))
register(PolicySpec("oracle", "baseline", _oracle, ("eval.oracle",), order=7))
# the DQN trained with the month's Optuna study's best parameters (results/tuning/{month}/best.yaml)
register(PolicySpec("dqn_tuned", "learned", _dqn, DQN_KEYS, order=2, tuned=True))
register(PolicySpec("dqn_ensemble", "ensemble", _dqn, DQN_KEYS, order=1))
# the forecast planner reads the history the DQN's observation holds: the learned sim keys too
register(PolicySpec("forecast_planner", "baseline", _forecast_planner,
                    ("eval.forecast_planner", *LEARNED_SIM_KEYS), order=6))
