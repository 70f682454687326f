"""Every stable-baselines3 and sb3-contrib name hab uses, read from the source: the list is written
out below, so that an SB3 upgrade's renames show in one place, and none of them is private.

`sb3_names` walks every module under src/hab with `ast` and collects, as well as it can without
running hab:

- every `from stable_baselines3... import X` / `from sb3_contrib... import X` (the full name),
  and every `X.attr` read on such an imported name (`DQN.load`);
- in every class whose bases lead to an SB3 class (through hab's own classes too): each
  `super().X`, each method it defines that SB3's class has (an override), and each `self.X` it
  reads that hab's classes do not define (in their body or their `__init__`): SB3's attributes;
- in every function: `v.X` read on a parameter annotated with an SB3 class, on a variable
  assigned from one (`v = QNetwork(...)`, or from a hab function annotated to return one), or
  inside `if isinstance(v, SB3Class)`, unless a hab subclass of that class defines X.

A member is named by the nearest SB3 class in the bases of the class (or annotation) it is read
through (`DQN.train`, `BaseCallback.locals`).
"""

from __future__ import annotations

import ast
import importlib
from dataclasses import dataclass, field
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SRC = REPO / "src"
SB3_PACKAGES = ("stable_baselines3", "sb3_contrib")

# The SB3 names hab uses (`sb3_names()` of src/hab); a change that uses another adds it here.
EXPECTED = [
    "BaseCallback.__init__", "BaseCallback._on_step", "BaseCallback._on_training_end",
    "BaseCallback._on_training_start", "BaseCallback.locals", "BaseCallback.logger", "BaseCallback.model",
    "BaseCallback.num_timesteps", "BaseCallback.training_env", "DQN.gamma", "DQN.get_vec_normalize_env",
    "DQN.learn", "DQN.load_replay_buffer", "DQN.logger", "DQN.lr_schedule", "DQN.max_grad_norm",
    "DQN.num_timesteps", "DQN.policy", "DQN.q_net", "DQN.q_net_target", "DQN.replay_buffer", "DQN.save",
    "DQN.save_replay_buffer", "DQN.set_logger", "DQN.set_random_seed", "DQN.train", "FlattenExtractor.features_dim",
    "FloatSchedule.value_schedule", "OffPolicyAlgorithm.action_space", "OffPolicyAlgorithm.device",
    "OffPolicyAlgorithm.exploration_rate", "OffPolicyAlgorithm.policy", "OffPolicyAlgorithm.predict",
    "OffPolicyAlgorithm.replay_buffer", "OffPolicyAlgorithm.save", "OffPolicyAlgorithm.seed",
    "OffPolicyAlgorithm.set_random_seed", "QNetwork.load_state_dict", "QNetwork.set_training_mode",
    "QRDQN.quantile_net", "ReplayBuffer.actions", "ReplayBuffer.add", "ReplayBuffer.buffer_size",
    "ReplayBuffer.device", "ReplayBuffer.dones", "ReplayBuffer.full", "ReplayBuffer.n_envs",
    "ReplayBuffer.next_observations", "ReplayBuffer.observations", "ReplayBuffer.optimize_memory_usage",
    "ReplayBuffer.pos", "ReplayBuffer.rewards", "ReplayBuffer.sample", "ReplayBuffer.timeouts", "VecEnv.__init__",
    "VecEnv.close", "VecEnv.env_is_wrapped", "VecEnv.env_method", "VecEnv.get_attr", "VecEnv.get_images",
    "VecEnv.num_envs", "VecEnv.reset", "VecEnv.seed", "VecEnv.set_attr", "VecEnv.step_async", "VecEnv.step_wait",
    "VecEnvWrapper.__init__", "VecEnvWrapper.reset", "VecEnvWrapper.step_wait", "VecEnvWrapper.venv",
    "sb3_contrib.QRDQN", "stable_baselines3.DQN", "stable_baselines3.common.buffers.NStepReplayBuffer",
    "stable_baselines3.common.buffers.ReplayBuffer", "stable_baselines3.common.callbacks.BaseCallback",
    "stable_baselines3.common.logger.Logger", "stable_baselines3.common.off_policy_algorithm.OffPolicyAlgorithm",
    "stable_baselines3.common.save_util.load_from_zip_file",
    "stable_baselines3.common.torch_layers.FlattenExtractor",
    "stable_baselines3.common.type_aliases.ReplayBufferSamples", "stable_baselines3.common.utils.ConstantSchedule",
    "stable_baselines3.common.utils.FloatSchedule", "stable_baselines3.common.utils.update_learning_rate",
    "stable_baselines3.common.vec_env.VecEnv", "stable_baselines3.common.vec_env.VecEnvWrapper",
    "stable_baselines3.common.vec_env.VecNormalize", "stable_baselines3.common.vec_env.base_vec_env.VecEnv",
    "stable_baselines3.common.vec_env.base_vec_env.VecEnvIndices",
    "stable_baselines3.common.vec_env.base_vec_env.VecEnvStepReturn", "stable_baselines3.dqn.policies.DQNPolicy",
    "stable_baselines3.dqn.policies.QNetwork",
]

# Names with a leading underscore that SB3 itself documents for subclasses to override: a custom
# callback's hooks (SB3's guide, "Custom Callback": `_on_step`, `_on_training_start`, ...).
DOCUMENTED_HOOKS = {"BaseCallback._on_step", "BaseCallback._on_training_start", "BaseCallback._on_training_end",
                    "BaseCallback._on_rollout_start", "BaseCallback._on_rollout_end", "BaseCallback._init_callback"}


def _is_sb3(qualified: str) -> bool:
    return qualified.split(".", 1)[0] in SB3_PACKAGES


def _sb3_object(qualified: str) -> object | None:
    """The SB3 object an import names (a class, function, module), or None when it does not import."""
    module, _, name = qualified.rpartition(".")
    try:
        return getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError):
        try:
            return importlib.import_module(qualified)
        except ImportError:
            return None


def _names_in(node: ast.AST | None) -> list[str]:
    """The plain names an expression (an annotation, a base) mentions, in order."""
    return [] if node is None else [n.id for n in ast.walk(node) if isinstance(n, ast.Name)]


@dataclass
class _Class:
    """What `sb3_names` needs of one hab class."""

    module: str
    node: ast.ClassDef
    imports: dict[str, str]  # the module's local name -> qualified name
    defines: set[str] = field(default_factory=set)


def _modules(src: Path) -> dict[str, ast.Module]:
    out = {}
    for path in sorted((src / "hab").rglob("*.py")):
        parts = list(path.relative_to(src).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = ast.parse(path.read_text())
    return out


def _imports(tree: ast.Module) -> dict[str, str]:
    """Local name -> qualified name of every import in the module (wherever it stands)."""
    out = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                out[a.asname or a.name] = f"{node.module}.{a.name}"
        elif isinstance(node, ast.Import):
            for a in node.names:
                out[a.asname or a.name.split(".")[0]] = a.name if a.asname else a.name.split(".")[0]
    return out


def _defined(node: ast.ClassDef) -> set[str]:
    """The attributes a class defines: methods, class-body assignments with a value (a bare
    annotation only declares an inherited one), and `self.X = ...` in its `__init__`."""
    out = set()
    for item in node.body:
        if isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef):
            out.add(item.name)
            if item.name == "__init__":
                for sub in ast.walk(item):
                    targets = sub.targets if isinstance(sub, ast.Assign) else (
                        [sub.target] if isinstance(sub, ast.AnnAssign | ast.AugAssign) else [])
                    out |= {t.attr for t in targets if isinstance(t, ast.Attribute)
                            and isinstance(t.value, ast.Name) and t.value.id == "self"}
        elif isinstance(item, ast.Assign):
            out |= {t.id for t in item.targets if isinstance(t, ast.Name)}
        elif isinstance(item, ast.AnnAssign) and item.value is not None and isinstance(item.target, ast.Name):
            out.add(item.target.id)
    return out


def sb3_names(src: Path = SRC) -> list[str]:
    """The SB3 and sb3-contrib names hab's source under `src`/hab uses, sorted (see the module docstring)."""
    trees = _modules(src)
    classes: dict[str, _Class] = {}
    for module, tree in trees.items():
        imports = _imports(tree)
        for node in ast.walk(tree):
            if isinstance(node, ast.ClassDef):
                classes[f"{module}.{node.name}"] = _Class(module, node, imports, _defined(node))

    def lineage(qualified: str) -> tuple[str | None, list[_Class]]:
        """(the nearest SB3 base, the hab classes on the way to it, this one first) of a class."""
        cls = classes.get(qualified)
        if cls is None:
            return (qualified if _is_sb3(qualified) else None), []
        bases = [cls.imports.get(n, f"{cls.module}.{n}") for b in cls.node.bases for n in _names_in(b)[:1]]
        direct = [b for b in bases if _is_sb3(b)]
        if direct:
            return direct[0], [cls]
        for b in bases:
            root, chain = lineage(b)
            if root is not None:
                return root, [cls, *chain]
        return None, [cls]

    def short(qualified: str) -> str:
        return qualified.rpartition(".")[2]

    def canonical(qualified: str) -> str:
        """An SB3 class's own module and name (a package may re-export it: `vec_env.VecEnv`)."""
        obj = _sb3_object(qualified)
        return f"{obj.__module__}.{obj.__qualname__}" if isinstance(obj, type) else qualified

    # what hab's subclasses of each SB3 class define (attributes read through that class are theirs)
    hab_defines: dict[str, set[str]] = {}
    for qualified in classes:
        root, chain = lineage(qualified)
        if root is not None:
            hab_defines.setdefault(canonical(root), set()).update(*(c.defines for c in chain))
    # hab's functions that return an SB3 object (by their return annotation): module.name -> class
    returns: dict[str, str] = {}
    for module, tree in trees.items():
        imports = _imports(tree)
        for fn in tree.body:
            if isinstance(fn, ast.FunctionDef):
                sb3 = [imports[n] for n in _names_in(fn.returns) if n in imports and _is_sb3(imports[n])]
                if sb3:
                    returns[f"{module}.{fn.name}"] = sb3[0]

    found: set[str] = set()
    for module, tree in trees.items():
        imports = _imports(tree)
        for local, qualified in imports.items():
            if _is_sb3(qualified):
                found.add(qualified)
        sb3_locals = {k: v for k, v in imports.items() if _is_sb3(v)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in sb3_locals:
                found.add(f"{short(sb3_locals[node.value.id])}.{node.attr}")
        # classes: super(), overrides, self attributes
        for qualified, cls in classes.items():
            if cls.module != module:
                continue
            root, chain = lineage(qualified)
            if root is None:
                continue
            sb3_class = _sb3_object(root)
            mine = set().union(*(c.defines for c in chain))
            for item in cls.node.body:
                if not isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef):
                    continue
                if hasattr(sb3_class, item.name):
                    found.add(f"{short(root)}.{item.name}")
                for sub in ast.walk(item):
                    if not isinstance(sub, ast.Attribute):
                        continue
                    if (isinstance(sub.value, ast.Call) and isinstance(sub.value.func, ast.Name)
                            and sub.value.func.id == "super"):
                        found.add(f"{short(root)}.{sub.attr}")
                    elif (isinstance(sub.value, ast.Name) and sub.value.id == "self" and sub.attr not in mine
                          and isinstance(sub.ctx, ast.Load)):
                        found.add(f"{short(root)}.{sub.attr}")
        # functions: parameters annotated with an SB3 class, variables assigned from one
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            typed: dict[str, str] = {}
            for arg in [*fn.args.posonlyargs, *fn.args.args, *fn.args.kwonlyargs]:
                sb3 = [imports[n] for n in _names_in(arg.annotation) if n in imports and _is_sb3(imports[n])]
                if sb3 and arg.arg != "self":
                    typed[arg.arg] = sb3[0]
            for sub in ast.walk(fn):
                if (isinstance(sub, ast.Assign) and len(sub.targets) == 1 and isinstance(sub.targets[0], ast.Name)
                        and isinstance(sub.value, ast.Call)):
                    head = _names_in(sub.value.func)[:1]
                    if head and head[0] in sb3_locals:  # v = SB3Class(...), v = SB3Class.load(...)
                        typed[sub.targets[0].id] = sb3_locals[head[0]]
                    elif isinstance(sub.value.func, ast.Name):  # v = a hab function returning one
                        name = sub.value.func.id
                        made = returns.get(imports.get(name, f"{module}.{name}"))
                        if made is not None:
                            typed[sub.targets[0].id] = made
            reads = [(sub, typed) for sub in ast.walk(fn)]
            for branch in ast.walk(fn):  # `if isinstance(v, SB3Class): ... v.X ...`
                if isinstance(branch, ast.If):
                    narrowed = {c.args[0].id: sb3_locals[c.args[1].id] for c in ast.walk(branch.test)
                                if isinstance(c, ast.Call) and isinstance(c.func, ast.Name) and c.func.id == "isinstance"
                                and len(c.args) == 2 and isinstance(c.args[0], ast.Name)
                                and isinstance(c.args[1], ast.Name) and c.args[1].id in sb3_locals}
                    reads += [(sub, narrowed) for part in (branch.test, *branch.body) for sub in ast.walk(part)]
            for sub, types in reads:
                if (isinstance(sub, ast.Attribute) and isinstance(sub.value, ast.Name) and sub.value.id in types
                        and sub.attr not in hab_defines.get(canonical(types[sub.value.id]), set())):
                    found.add(f"{short(types[sub.value.id])}.{sub.attr}")
    return sorted(found)


def private(names: list[str]) -> list[str]:
    """The names whose last part starts with an underscore, but dunders and SB3's documented hooks."""
    return [n for n in names if n.rpartition(".")[2].startswith("_") and not n.rpartition(".")[2].startswith("__")
            and n not in DOCUMENTED_HOOKS]


def test_the_sb3_names_hab_uses_are_the_listed_ones() -> None:
    names = sb3_names()
    assert names == EXPECTED, (f"SB3 names not in EXPECTED: {sorted(set(names) - set(EXPECTED))}; "
                               f"listed but no longer used: {sorted(set(EXPECTED) - set(names))}")


def test_hab_uses_no_private_sb3_name() -> None:
    assert private(sb3_names()) == []


def test_a_private_super_call_is_found(tmp_path: Path) -> None:
    """`super()._get_samples` in a replay buffer subclass (what hab once overrode) shows, and fails."""
    pkg = tmp_path / "hab"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "buf.py").write_text(
        "from stable_baselines3.common.buffers import ReplayBuffer\n\n\n"
        "class Flat(ReplayBuffer):\n"
        "    def sample(self, batch_size, env=None):\n"
        "        return super()._get_samples(self.pos, env)\n")
    names = sb3_names(tmp_path)
    assert names == ["ReplayBuffer._get_samples", "ReplayBuffer.pos", "ReplayBuffer.sample",
                     "stable_baselines3.common.buffers.ReplayBuffer"]
    assert private(names) == ["ReplayBuffer._get_samples"]
