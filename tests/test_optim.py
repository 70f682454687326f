"""The lean update's optimiser step and gradient clipping compute what torch's own do."""

from __future__ import annotations

import copy

import torch

from hab.agents.optim import _direct_adam, adam_step, clip_grad_norm


def test_clip_grad_norm_is_torchs():
    rng = torch.Generator().manual_seed(0)
    for scale in (10.0, 1e-3):  # clipped, and left as is
        grads = [scale * torch.randn(s, generator=rng) for s in ((32, 6), (32,), (3, 32), (3,))]
        ours = [g.clone() for g in grads]
        theirs = [torch.nn.Parameter(torch.zeros_like(g)) for g in grads]
        for p, g in zip(theirs, grads, strict=True):
            p.grad = g.clone()
        clip_grad_norm(ours, 10.0)
        torch.nn.utils.clip_grad_norm_(theirs, 10.0, foreach=True)
        for a, p in zip(ours, theirs, strict=True):
            torch.testing.assert_close(a, p.grad, rtol=0, atol=0)
    assert torch.linalg.vector_norm(torch.stack([torch.linalg.vector_norm(g) for g in ours])) <= 10.0 + 1e-4


def _adam_pair(**kwargs):
    """Two equal MLPs, each with its own Adam(**kwargs)."""
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(6, 16), torch.nn.ReLU(), torch.nn.Linear(16, 3))
    twin = copy.deepcopy(net)
    return (net, torch.optim.Adam(net.parameters(), lr=1e-3, **kwargs)), (twin, torch.optim.Adam(twin.parameters(), lr=1e-3, **kwargs))


def _train_steps(net, opt, step, n=5):
    rng = torch.Generator().manual_seed(1)
    for _ in range(n):
        x = torch.randn(32, 6, generator=rng)
        for p in net.parameters():
            p.grad = None
        net(x).square().mean().backward()
        step(opt)


def test_adam_step_is_adams_step():
    for kwargs, direct in (({"fused": True}, True), ({"fused": True, "weight_decay": 0.01}, True),
                           ({"foreach": True}, False), ({"fused": True, "amsgrad": True}, False)):
        (a, opt_a), (b, opt_b) = _adam_pair(**kwargs)
        assert not _direct_adam(opt_b)  # no state before the first step: Adam's own step creates it
        _train_steps(a, opt_a, lambda o: o.step())
        _train_steps(b, opt_b, adam_step)
        assert _direct_adam(opt_b) is direct, kwargs
        for p, q in zip(a.parameters(), b.parameters(), strict=True):
            torch.testing.assert_close(p, q, rtol=0, atol=0)
            for key in ("step", "exp_avg", "exp_avg_sq"):
                torch.testing.assert_close(opt_a.state[p][key], opt_b.state[q][key], rtol=0, atol=0)


def test_adam_step_keeps_step_hooks():
    (net, opt), _ = _adam_pair(fused=True)
    _train_steps(net, opt, adam_step, n=1)
    assert _direct_adam(opt)
    calls = []
    opt.register_step_post_hook(lambda *_: calls.append(1))
    assert not _direct_adam(opt)
    _train_steps(net, opt, adam_step, n=2)
    assert calls == [1, 1]
