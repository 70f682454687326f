"""Where every result lives: one object owns the results folder's layout.

The Snakemake rules build their patterns from `Layout("results")` (wildcards left in braces) and
the command line from `Layout(--results)`, so a path is spelled once. Learned policies (the DQN)
have one model and one evaluation file per training seed; the baselines have one evaluation file
(which policy is of which kind: `hab.evaluation.registry`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Layout:
    """Paths under the results folder `root`; arguments may be wildcards such as "{month}"."""

    root: Path = Path("results")

    def __post_init__(self) -> None:
        object.__setattr__(self, "root", Path(self.root))

    def cube(self, kind: str, month: str) -> Path:
        """A wind cube (Zarr folder): kind synthetic or forecast."""
        if kind not in ("synthetic", "forecast"):
            raise ValueError(f"unknown cube kind {kind!r}; choose synthetic or forecast")
        return self.root / "winds" / kind / f"{month}.zarr"

    def cubes(self, month: str) -> tuple[Path, Path]:
        """The month's (synthetic, forecast) cubes."""
        return self.cube("synthetic", month), self.cube("forecast", month)

    def training_dir(self, month: str, seed: int | str, tuned: bool = False) -> Path:
        """A training run's folder: learning curve, episode pool, checkpoints, run metadata."""
        return self.root / "training" / str(month) / ("tuned" if tuned else "") / f"seed{seed}"

    def model(self, month: str, seed: int | str, tuned: bool = False) -> Path:
        """The trained model (SB3 zip) of a month and training seed (`tuned`: with the study's best parameters)."""
        return self.root / "models" / str(month) / ("tuned" if tuned else "") / f"seed{seed}" / "dqn.zip"

    def curve(self, month: str, seed: int | str, tuned: bool = False) -> Path:
        """The learning curve CSV of a month and training seed."""
        return self.training_dir(month, seed, tuned) / "learning_curve.csv"

    def best_params(self, month: str) -> Path:
        """The best trial's parameters of the month's Optuna study, a `train:` config overlay (YAML)."""
        return self.root / "tuning" / str(month) / "best.yaml"

    def evaluation(self, month: str, policy: str, seed: int | str | None = None, learned: bool | None = None) -> Path:
        """A policy's per-episode evaluation CSV: a learned policy's of one training seed
        (`eval/{month}/{policy}/seed{k}.csv`), a baseline's or an ensemble's
        (`eval/{month}/{policy}.csv`). `learned` says which kind `policy` is (default: learned when
        a seed is given); a learned file without a seed is an error."""
        if seed is not None if learned is None else learned:
            if seed is None:
                raise ValueError(f"policy {policy} is learned: its evaluation file needs a training seed")
            return self.root / "eval" / str(month) / policy / f"seed{seed}.csv"
        return self.root / "eval" / str(month) / f"{policy}.csv"

    def evaluation_seeds(self, month: str, policy: str) -> dict[int, Path]:
        """The existing per-seed evaluation files of learned `policy` in `month`, by training seed
        (ascending: seed 10 after seed 9)."""
        found = {}
        for path in (self.root / "eval" / str(month) / policy).glob("seed*.csv"):
            k = path.stem[len("seed"):]
            if k.isdigit() and path == self.evaluation(month, policy, int(k)):
                found[int(k)] = path
        return dict(sorted(found.items()))

    def region_transfer_evaluation(self, trained: str, flown: str, month: str, seed: int | str) -> Path:
        """The evaluation CSV of region `trained`'s model of `month` (one training seed) flown on region
        `flown`'s evaluation set of that month."""
        return self.root / "region_transfer" / str(trained) / str(flown) / str(month) / f"seed{seed}.csv"

    def table(self, name: str) -> Path:
        """A results table (CSV)."""
        return self.root / "tables" / f"{name}.csv"

    def figure(self, name: str) -> Path:
        """A results figure (PNG)."""
        return self.root / "figures" / f"{name}.png"

    def soundings_qc(self) -> tuple[Path, Path]:
        """The soundings' quality-control table (one row per month and station) and its figure."""
        return self.table("soundings_qc"), self.figure("soundings_qc")


# Each other region of the config's `regions` runs the whole pipeline under regions/<name>/ (a
# Snakemake module of the workflow with its paths prefixed), so its results are there.
REGIONS_DIR = Path("regions")


def region_layout(name: str) -> Layout:
    """The results layout of the other region `name` (relative to the workflow's directory)."""
    return Layout(REGIONS_DIR / name / "results")
