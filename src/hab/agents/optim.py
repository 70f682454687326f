"""The optimiser step and gradient clipping of the lean DQN update (`hab.agents.learners.HabDQN`):
torch's own kernels called directly, with the same arguments in the same order as torch's
`Adam.step` and `clip_grad_norm_(foreach=True)`, so the same numbers without their per-call Python."""

from __future__ import annotations

import torch
import torch.optim.optimizer as _optim


def clip_grad_norm(grads: list[torch.Tensor], max_norm: float) -> None:
    """Scale `grads` in place to a total 2-norm of at most `max_norm`: torch's
    `clip_grad_norm_(foreach=True)` on CPU tensors of one dtype, op for op (the same numbers),
    without its per-call grouping and checks."""
    norms = torch._foreach_norm(grads, 2.0)
    total = torch.linalg.vector_norm(torch.stack(norms), 2.0)
    torch._foreach_mul_(grads, torch.clamp(max_norm / (total + 1e-6), max=1.0))


def adam_step(optimizer: torch.optim.Optimizer) -> None:
    """`optimizer.step()`. For torch's fused Adam on CPU float32 tensors whose state exists (every
    step after the first), the same two kernel calls with the same arguments as `Adam.step`
    (`torch._foreach_add_` of the step counts, then `torch._fused_adam_`, so the same numbers),
    without its per-call Python (hooks, grouping, checks: about 0.1 ms of a 1.5 ms gradient step).
    Anything else, and an optimizer with step hooks, goes through `optimizer.step()`."""
    if not _direct_adam(optimizer):
        optimizer.step()
        return
    for group in optimizer.param_groups:
        params = group["params"]
        states = [optimizer.state[p] for p in params]
        steps = [s["step"] for s in states]
        torch._foreach_add_(steps, 1)
        beta1, beta2 = group["betas"]
        torch._fused_adam_(
            params, [p.grad for p in params], [s["exp_avg"] for s in states], [s["exp_avg_sq"] for s in states],
            [], steps, amsgrad=False, lr=group["lr"], beta1=beta1, beta2=beta2,
            weight_decay=group["weight_decay"], eps=group["eps"], maximize=False, grad_scale=None, found_inf=None,
        )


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


def _direct_adam(optimizer: torch.optim.Optimizer) -> bool:
    """Whether `adam_step` may call the fused kernel itself: a plain fused Adam (`plain_adam`) whose
    every parameter is a CPU float32 tensor with a gradient and a state."""
    if not plain_adam(optimizer):
        return False
    for group in optimizer.param_groups:
        if not group["fused"]:
            return False
        for p in group["params"]:
            state = optimizer.state.get(p)
            if (p.grad is None or p.device.type != "cpu" or p.dtype != torch.float32 or p.grad.dtype != torch.float32
                    or not state or not isinstance(state.get("step"), torch.Tensor)):
                return False
    return True
