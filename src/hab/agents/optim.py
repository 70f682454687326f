"""Whether an optimiser is a plain Adam: the condition under which the DQN update kernel
(`hab.agents.update_kernel`) computes the optimiser's step itself."""

from __future__ import annotations

import torch
import torch.optim.optimizer as _optim


def plain_adam(optimizer: torch.optim.Optimizer) -> bool:
    """Whether `optimizer` is a plain torch Adam: no amsgrad, maximize, decoupled weight decay,
    capture or differentiation, hyperparameters that are numbers (not tensors), and no step hooks
    or gradient scaling, so that its step is Adam's formula and nothing else."""
    if (type(optimizer) is not torch.optim.Adam or optimizer._optimizer_step_pre_hooks
            or optimizer._optimizer_step_post_hooks or _optim._global_optimizer_pre_hooks
            or _optim._global_optimizer_post_hooks
            or getattr(optimizer, "grad_scale", None) is not None or getattr(optimizer, "found_inf", None) is not None):
        return False
    return all(not group["amsgrad"] and not group["maximize"] and not group["capturable"]
               and not group["differentiable"] and not group["decoupled_weight_decay"]
               and not any(isinstance(v, torch.Tensor) for v in (group["lr"], group["eps"], group["weight_decay"],
                                                                   *group["betas"]))
               for group in optimizer.param_groups)
