"""Codes refined to their cloud at test time: Adam steps on the code alone, the weights
fixed. An encoder maps every cloud to its code in one pass; the code that its decoder
would best fit to one cloud is in general another (a VAE's amortisation gap). Shared by
the encoder (``ShapeBeliefModel.refine_codes``) and the point-set baselines
(``baselines.predict_pointset``)."""

from __future__ import annotations

from typing import Callable

import torch

CodeLoss = Callable[[torch.Tensor, torch.Tensor, torch.Tensor, torch.Generator], torch.Tensor]
"""(codes (B, D), points (B, k, 3), their mask (B, k), generator) -> the batch's mean loss."""


def random_subsets(
    points: torch.Tensor, mask: torch.Tensor, k: int, generator: torch.Generator
) -> tuple[torch.Tensor, torch.Tensor]:
    """Up to ``k`` random valid points of each padded cloud (B, N, 3) -> (B, min(k, N), 3)
    and their mask; a cloud with fewer valid points keeps them all, then padding."""
    keys = torch.rand(mask.shape, generator=generator).masked_fill(~mask, 2.0)
    idx = keys.argsort(-1)[:, : min(k, mask.shape[1])]
    return torch.gather(points, 1, idx[..., None].expand(-1, -1, 3)), torch.gather(mask, 1, idx)


def refine(
    codes: torch.Tensor,
    points: torch.Tensor,
    mask: torch.Tensor,
    loss: CodeLoss,
    steps: int,
    lr: float,
    subset: int,
    seed: int = 0,
) -> torch.Tensor:
    """``codes`` (B, D) after ``steps`` Adam steps of learning rate ``lr`` on them alone,
    minimising ``loss`` of a random subset of ``subset`` valid points of each padded cloud
    ``points`` (B, N, 3) under ``mask`` (B, N), drawn anew each step (so a step's cost does
    not grow with the cloud). The subsets and whatever ``loss`` draws from the generator
    are seeded by ``seed``; since the draws span the batch, a code depends on its batch
    through them. Each cloud's loss is its own; a cloud with no valid point keeps its code.
    Works under any caller's inference or no-grad mode; the weights get no gradient."""
    if not isinstance(steps, int) or steps < 0 or not lr > 0:
        raise ValueError(f"refinement steps {steps!r} must be an integer >= 0 and lr {lr!r} > 0")
    with torch.inference_mode(False), torch.enable_grad():
        out = codes.detach().clone()  # a normal tensor, also from an inference-mode one
        keep = mask.any(-1)
        if steps == 0 or not keep.any():
            return out
        target, target_mask = points[keep].clone(), mask[keep].clone()
        code = out[keep].clone().requires_grad_(True)
        opt = torch.optim.Adam([code], lr=lr)
        g = torch.Generator().manual_seed(seed)
        for _ in range(steps):
            sub, sub_mask = random_subsets(target, target_mask, subset, g)
            (code.grad,) = torch.autograd.grad(loss(code, sub, sub_mask, g), code)
            opt.step()
        out[keep] = code.detach()
    return out
