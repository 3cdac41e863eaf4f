"""Baselines, compact and in pure torch.

Decoders (each with a PointNet encoder, trained by the Chamfer distance) for the Table
I/II comparison: ``FoldingNet`` (Yang et al. 2018), ``PCN`` (Yuan et al. 2018, coarse +
folding-based fine output) and ``TopNet`` (Tchapmi et al. 2019, a rooted tree decoder).

Encoders feeding the same GMM decoder (the Fig. 8 comparison): ``DeepSetsEncoder``
(Zaheer et al. 2017) and ``PointNet2Encoder`` (Qi et al. 2017, single-scale grouping).

All of them take (points (B, N, 3), mask (B, N)) in normalised workspace coordinates.
"""

from __future__ import annotations

import itertools
import math
import time
from typing import Callable

import numpy as np
import torch
from torch import nn
from tqdm.auto import tqdm

from drake_tactile.shape.data import CloudSampler

NEG = -1e4  # value that masked points take before a max-pool

POINTNET_CODE = 256
"""Width of the PointNet's global code (TopNet's), also inside ``PointNetVAEEncoder``."""


def mlp(sizes: list[int], last_act: bool = False) -> nn.Sequential:
    """Linear layers of ``sizes`` with ReLUs between them (and after the last with ``last_act``)."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2 or last_act:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


def masked_max(f: torch.Tensor, mask: torch.Tensor | None) -> torch.Tensor:
    """Max over dim 1 of (B, N, F) ignoring masked points (zeros for empty clouds)."""
    if f.shape[1] == 0:
        return f.new_zeros(f.shape[0], f.shape[2])
    if mask is not None:
        f = f.masked_fill(~mask[..., None], NEG)
    out = f.max(dim=1).values
    return torch.where(out <= NEG / 2, torch.zeros_like(out), out)


def chamfer_loss(pred: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
    """Squared-L2 Chamfer distance (mean each way, summed), averaged over the batch."""
    d = torch.cdist(pred, target).pow(2)
    return d.min(dim=2).values.mean(dim=1).mean() + d.min(dim=1).values.mean(dim=1).mean()


# ------------------------------------------------------------------------------- encoders
class PointNetEncoder(nn.Module):
    """Shared per-point MLP and a max-pool -> a global code."""

    def __init__(self, code: int = 256, widths: tuple[int, ...] = (64, 128, 256)):
        super().__init__()
        self.point_mlp = mlp([3, *widths], last_act=True)
        self.head = mlp([widths[-1], code])

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """(B, code): the global code of ``x`` (B, N, 3); ``mask`` (B, N) marks the real points."""
        return self.head(masked_max(self.point_mlp(x), mask))


class PCNEncoder(nn.Module):
    """PCN's two-stage PointNet: per-point features concatenated with the first global
    feature, a second shared MLP and a max-pool."""

    def __init__(self, code: int = 256):
        super().__init__()
        self.mlp1 = mlp([3, 64, 128], last_act=True)
        self.mlp2 = mlp([256, 256, code], last_act=False)

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """(B, code): the global code of ``x`` (B, N, 3); ``mask`` (B, N) marks the real points."""
        f = self.mlp1(x)
        g = masked_max(f, mask)
        f2 = self.mlp2(torch.cat([f, g[:, None].expand_as(f)], dim=-1))
        return masked_max(f2, mask)


class PointNetVAEEncoder(nn.Module):
    """TopNet's ``PointNetEncoder`` and an MLP -> (mu_z, log sigma_z^2): the encoder of
    ``EncoderConfig.encoder = "pointnet"``, the point-set baselines' encoder in place of the
    local projections."""

    def __init__(self, latent_dim: int, hidden: int = 256, code: int = POINTNET_CODE):
        super().__init__()
        self.pointnet = PointNetEncoder(code)
        self.head = mlp([code, hidden, 2 * latent_dim])

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(mu, logvar) of q(z|X), each (B, latent_dim), of ``x`` (B, N, 3) under ``mask`` (B, N)."""
        # A ReLU between the PointNet's last linear layer and the MLP's first.
        mu, logvar = self.head(torch.relu(self.pointnet(x, mask))).chunk(2, dim=-1)
        return mu, logvar.clamp(-12.0, 6.0)


class DeepSetsEncoder(nn.Module):
    """rho(mean_i phi(x_i)) -> (mu_z, log sigma_z^2)."""

    def __init__(self, latent_dim: int, width: int = 128, hidden: int = 256):
        super().__init__()
        self.phi = mlp([3, width, width, width], last_act=True)
        self.rho = mlp([width, hidden, 2 * latent_dim])

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(mu, logvar) of q(z|X), each (B, latent_dim), of ``x`` (B, N, 3) under ``mask`` (B, N)."""
        f = self.phi(x)
        if mask is None:
            mask = torch.ones(x.shape[:2], dtype=torch.bool)
        m = mask[..., None].to(f.dtype)
        pooled = (f * m).sum(1) / m.sum(1).clamp_min(1.0)
        mu, logvar = self.rho(pooled).chunk(2, dim=-1)
        return mu, logvar.clamp(-12.0, 6.0)


def farthest_point_sample(x: torch.Tensor, mask: torch.Tensor, n: int) -> torch.Tensor:
    """Indices (B, n) of farthest-point samples among the valid points (repeats when a
    cloud has fewer than n valid points; index 0 for an empty cloud)."""
    B, N, _ = x.shape
    idx = torch.zeros(B, n, dtype=torch.long)
    if N == 0:
        return idx
    dist = torch.full((B, N), 1e10).masked_fill(~mask, -1.0)
    far = mask.float().argmax(dim=1)  # first valid point
    ar = torch.arange(B)
    for i in range(n):
        idx[:, i] = far
        d = (x - x[ar, far][:, None]).pow(2).sum(-1)
        dist = torch.minimum(dist, d).masked_fill(~mask, -1.0)
        far = dist.argmax(dim=1)
    return idx


class SetAbstraction(nn.Module):
    """PointNet++ single-scale grouping: FPS centres, k nearest neighbours within a
    radius (others replaced by the nearest), a shared MLP on relative coordinates and
    features, and a max-pool per group."""

    def __init__(self, n_centres: int, radius: float, k: int, in_feat: int, widths: tuple[int, ...]):
        super().__init__()
        self.n_centres, self.radius, self.k = n_centres, radius, k
        self.mlp = mlp([3 + in_feat, *widths], last_act=True)

    def forward(self, x: torch.Tensor, feat: torch.Tensor | None, mask: torch.Tensor):
        """(centres (B, S, 3), their features (B, S, widths[-1]), their mask (B, S)) of points
        ``x`` (B, N, 3) with features ``feat`` (or None) and ``mask`` (B, N)."""
        B, N, _ = x.shape
        ci = farthest_point_sample(x, mask, self.n_centres)
        ar = torch.arange(B)[:, None]
        centres = x[ar, ci]  # (B, S, 3)
        d = torch.cdist(centres, x).masked_fill(~mask[:, None], 1e6)  # (B, S, N)
        k = min(self.k, N)
        dk, nn_idx = d.topk(k, dim=-1, largest=False)
        nn_idx = torch.where(dk <= self.radius, nn_idx, nn_idx[..., :1])
        grouped = x[ar[..., None], nn_idx] - centres[:, :, None]  # (B, S, k, 3)
        if feat is not None:
            grouped = torch.cat([grouped / self.radius, feat[ar[..., None], nn_idx]], dim=-1)
        else:
            grouped = grouped / self.radius
        f = self.mlp(grouped).max(dim=2).values
        centre_mask = mask[ar, ci]
        return centres, f, centre_mask


class PointNet2Encoder(nn.Module):
    """Two single-scale set-abstraction levels and a global PointNet -> (mu_z, log sigma_z^2)."""

    def __init__(self, latent_dim: int, hidden: int = 256):
        super().__init__()
        self.sa1 = SetAbstraction(64, 0.25, 16, 0, (32, 64))
        self.sa2 = SetAbstraction(16, 0.5, 16, 64, (64, 128))
        self.glob = mlp([3 + 128, 128, 256], last_act=True)
        self.head = mlp([256, hidden, 2 * latent_dim])

    def forward(self, x: torch.Tensor, mask: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(mu, logvar) of q(z|X), each (B, latent_dim), of ``x`` (B, N, 3) under ``mask`` (B, N)."""
        if mask is None:
            mask = torch.ones(x.shape[:2], dtype=torch.bool)
        if x.shape[1] == 0:
            x, mask = x.new_zeros(x.shape[0], 1, 3), torch.zeros(x.shape[0], 1, dtype=torch.bool)
        c1, f1, m1 = self.sa1(x, None, mask)
        c2, f2, m2 = self.sa2(c1, f1, m1)
        g = masked_max(self.glob(torch.cat([c2, f2], dim=-1)), m2)
        mu, logvar = self.head(g).chunk(2, dim=-1)
        return mu, logvar.clamp(-12.0, 6.0)


# ------------------------------------------------------------------------------- decoders
class FoldingNet(nn.Module):
    """PointNet encoder + two folding steps of a 2-D grid."""

    name = "FoldingNet"

    def __init__(self, code: int = 256, grid: tuple[int, int] = (32, 32), hidden: int = 128):
        super().__init__()
        self.encoder = PointNetEncoder(code)
        u = torch.linspace(-1, 1, grid[0])
        v = torch.linspace(-1, 1, grid[1])
        self.register_buffer("grid", torch.stack(torch.meshgrid(u, v, indexing="ij"), -1).reshape(-1, 2))
        self.fold1 = mlp([code + 2, hidden, hidden, 3])
        self.fold2 = mlp([code + 3, hidden, hidden, 3])

    def forward(self, x, mask=None) -> list[torch.Tensor]:
        """The predicted cloud, [(B, M, 3)], of input ``x`` (B, N, 3)."""
        return self.decode(self.encoder(x, mask))

    def decode(self, c: torch.Tensor) -> list[torch.Tensor]:
        """The predicted cloud, [(B, M, 3)], of codes ``c`` (B, code)."""
        M = self.grid.shape[0]
        cc = c[:, None].expand(-1, M, -1)
        f1 = self.fold1(torch.cat([cc, self.grid.expand(c.shape[0], -1, -1)], -1))
        return [self.fold2(torch.cat([cc, f1], -1))]


class PCN(nn.Module):
    """PCN: two-stage PointNet encoder, an MLP to a coarse cloud and a folding-based
    fine cloud (a small 2-D grid around every coarse point)."""

    name = "PCN"

    def __init__(self, code: int = 256, n_coarse: int = 64, grid: int = 4, hidden: int = 128):
        super().__init__()
        self.encoder = PCNEncoder(code)
        self.n_coarse = n_coarse
        self.coarse = mlp([code, hidden, hidden, 3 * n_coarse])
        u = torch.linspace(-0.05, 0.05, grid)
        self.register_buffer("grid", torch.stack(torch.meshgrid(u, u, indexing="ij"), -1).reshape(-1, 2))
        self.fine = mlp([code + 2 + 3, hidden, hidden, 3])

    def forward(self, x, mask=None) -> list[torch.Tensor]:
        """[coarse (B, n_coarse, 3), fine (B, n_coarse x grid^2, 3)] clouds of input ``x`` (B, N, 3)."""
        return self.decode(self.encoder(x, mask))

    def decode(self, c: torch.Tensor) -> list[torch.Tensor]:
        """[coarse, fine] clouds of codes ``c`` (B, code)."""
        B = c.shape[0]
        coarse = self.coarse(c).view(B, self.n_coarse, 3)
        G = self.grid.shape[0]
        centre = coarse[:, :, None].expand(-1, -1, G, -1).reshape(B, -1, 3)
        grid = self.grid[None, None].expand(B, self.n_coarse, -1, -1).reshape(B, -1, 2)
        cc = c[:, None].expand(-1, centre.shape[1], -1)
        fine = centre + self.fine(torch.cat([cc, grid, centre], -1))
        return [coarse, fine]


class TopNet(nn.Module):
    """TopNet: a rooted tree decoder; each level's MLP maps (code, node feature) to
    ``degree`` child features, the last level to 3-D points."""

    name = "TopNet"

    def __init__(self, code: int = 256, degrees: tuple[int, ...] = (4, 4, 8, 8), feat: int = 8, hidden: int = 128):
        super().__init__()
        self.encoder = PointNetEncoder(code)
        self.degrees, self.feat = degrees, feat
        self.root = mlp([code, hidden, degrees[0] * feat])
        self.levels = nn.ModuleList(
            mlp([code + feat, hidden, hidden // 2, d * (3 if i == len(degrees) - 2 else feat)])
            for i, d in enumerate(degrees[1:])
        )

    def forward(self, x, mask=None) -> list[torch.Tensor]:
        """The predicted cloud, [(B, prod(degrees), 3)], of input ``x`` (B, N, 3)."""
        return self.decode(self.encoder(x, mask))

    def decode(self, c: torch.Tensor) -> list[torch.Tensor]:
        """The predicted cloud, [(B, prod(degrees), 3)], of codes ``c`` (B, code)."""
        B = c.shape[0]
        nodes = torch.tanh(self.root(c).view(B, self.degrees[0], self.feat))
        for i, (lvl, d) in enumerate(zip(self.levels, self.degrees[1:])):
            n = nodes.shape[1]
            out = lvl(torch.cat([c[:, None].expand(-1, n, -1), nodes], -1))
            last = i == len(self.levels) - 1
            nodes = out.view(B, n * d, 3 if last else self.feat)
            if not last:
                nodes = torch.tanh(nodes)
        return [nodes]


DECODER_BASELINES = {"FoldingNet": FoldingNet, "PCN": PCN, "TopNet": TopNet}


def fit_pointset(
    model: nn.Module,
    sampler: CloudSampler,
    pools: np.ndarray,
    steps: int,
    batch_size: int = 16,
    lr: float = 1e-3,
    target_points: int = 512,
    time_budget_s: float | None = None,
    progress: bool = True,
    seed: int = 0,
    schedule_by_time: bool = False,
    clock: Callable[[], float] = time.perf_counter,
) -> tuple[list[dict], float]:
    """Trains a point-set decoder baseline by the Chamfer distance between each of its
    outputs and ``target_points`` samples of the full shape; returns (history, seconds).
    Cosine learning-rate decay to lr/10 over ``steps``, or over ``time_budget_s`` with
    ``schedule_by_time`` (then ``steps`` is only an upper bound). ``clock`` measures the
    budget (see ``drake_tactile.shape.train.fit_vae``)."""
    if schedule_by_time and time_budget_s is None:
        raise ValueError("schedule_by_time needs a time_budget_s")
    rng = np.random.default_rng(seed)
    opt = torch.optim.Adam(model.parameters(), lr=lr)

    def lr_at(step: int) -> float:
        t = (clock() - t0) / time_budget_s if schedule_by_time else step / max(1, steps)
        return lr * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * min(t, 1.0))))

    hist: list[dict] = []
    t0 = clock()
    model.train()
    steps_iter = itertools.count() if schedule_by_time else range(steps)
    for step in tqdm(steps_iter, desc=getattr(model, "name", "baseline"), disable=not progress, mininterval=1.0):
        for g in opt.param_groups:
            g["lr"] = lr_at(step)
        pts, mask, ids = sampler.batch(batch_size)
        tgt = torch.from_numpy(
            np.stack([pools[i, rng.choice(pools.shape[1], target_points, replace=False)] for i in ids]).astype(
                np.float32
            )
        )
        outs = model(pts, mask)
        loss = sum(chamfer_loss(o, tgt) for o in outs)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        out_of_time = time_budget_s is not None and clock() - t0 > time_budget_s
        if step % 25 == 0 or step == steps - 1 or out_of_time:
            hist.append({"step": step, "chamfer": loss.item(), "seconds": clock() - t0})
        if out_of_time:
            break
    model.eval()
    return hist, clock() - t0


def predict_pointset(
    model: nn.Module,
    clouds: list[np.ndarray],
    refine_steps: int = 0,
    refine_lr: float = 0.01,
    refine_points: int = 256,
    seed: int = 0,
) -> np.ndarray:
    """Final output (B, M, 3) of a decoder baseline for normalised clouds. With
    ``refine_steps`` > 0 each cloud's code is first refined to it
    (``drake_tactile.shape.refine.refine``): that many Adam steps of ``refine_lr`` on the
    code alone, minimising the Chamfer distance (x1000) between the final output and
    ``refine_points`` random points of the cloud, drawn anew each step (seeded by
    ``seed``). (Training sums the Chamfer distance of every output to samples of the whole
    shape; here the input cloud is all there is.) A cloud without points keeps its code."""
    from drake_tactile.shape.data import pad_clouds
    from drake_tactile.shape.encoder import masked_chamfer_x1000  # encoder imports this module
    from drake_tactile.shape.refine import refine

    p, m = pad_clouds(clouds)
    with torch.no_grad():
        code = model.encoder(p, m)

    def loss(c: torch.Tensor, points: torch.Tensor, points_mask: torch.Tensor, _g: torch.Generator) -> torch.Tensor:
        return masked_chamfer_x1000(model.decode(c)[-1], points, points_mask)

    if refine_steps:
        code = refine(code, p, m, loss, refine_steps, refine_lr, refine_points, seed)
    with torch.no_grad():
        return model.decode(code)[-1].numpy()


def n_parameters(model: nn.Module) -> int:
    """Number of parameters of ``model``."""
    return sum(p.numel() for p in model.parameters())


__all__ = [
    "FoldingNet",
    "PCN",
    "TopNet",
    "DeepSetsEncoder",
    "PointNetVAEEncoder",
    "PointNet2Encoder",
    "PointNetEncoder",
    "chamfer_loss",
    "fit_pointset",
    "predict_pointset",
    "DECODER_BASELINES",
    "n_parameters",
    "math",
]
