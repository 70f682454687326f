"""`plain_adam` tells a plain torch Adam (whose step the update kernel computes) from anything else."""

from __future__ import annotations

import torch

from hab.agents.optim import plain_adam


def _net() -> torch.nn.Module:
    torch.manual_seed(0)
    return torch.nn.Sequential(torch.nn.Linear(6, 16), torch.nn.ReLU(), torch.nn.Linear(16, 3))


def test_plain_adam_is_adam_without_extras():
    for kwargs in ({}, {"fused": True}, {"foreach": True}, {"weight_decay": 0.01}):  # weight decay: the kernel's check
        assert plain_adam(torch.optim.Adam(_net().parameters(), lr=1e-3, **kwargs)), kwargs
    for kwargs in ({"amsgrad": True}, {"maximize": True}, {"decoupled_weight_decay": True},
                   {"lr": torch.tensor(1e-3)}):
        assert not plain_adam(torch.optim.Adam(_net().parameters(), **{"lr": 1e-3, **kwargs})), kwargs
    assert not plain_adam(torch.optim.AdamW(_net().parameters(), lr=1e-3))
    assert not plain_adam(torch.optim.SGD(_net().parameters(), lr=1e-3))


def test_a_step_hook_makes_adam_not_plain():
    opt = torch.optim.Adam(_net().parameters(), lr=1e-3)
    handle = opt.register_step_post_hook(lambda *_: None)
    assert not plain_adam(opt)
    handle.remove()
    assert plain_adam(opt)
