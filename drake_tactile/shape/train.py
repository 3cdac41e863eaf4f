"""Training of the Shape-Belief Encoder by the ELBO, and building its Hopfield memory."""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import torch
from tqdm.auto import tqdm

from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import CloudSampler, Shape, contact_like, sample_surface, station_shapes
from drake_tactile.shape.encoder import ShapeVAE
from drake_tactile.shape.model import ShapeBeliefModel
from drake_tactile.shape.projection import normalize_points
from drake_tactile.shapes import procedural_shapes

MEMORY_POINTS = 2048  # points in each reference object's full cloud


@dataclass
class TrainResult:
    """A trained model and its training record."""

    model: ShapeBeliefModel
    train_seconds: float  # data sampling + optimisation + memory, wall clock
    loop_seconds: float  # optimisation only
    history: list[dict] = field(default_factory=list)  # step, loss, nll, kl


def kl_weight_at(cfg: EncoderConfig, step: int) -> float:
    """KL weight with the linear warm-up schedule."""
    if cfg.kl_warmup_steps <= 0:
        return cfg.kl_weight
    return cfg.kl_weight * min(1.0, step / cfg.kl_warmup_steps)


def training_shapes(cfg: EncoderConfig) -> list[Shape]:
    """The station objects of ``cfg.train_objects`` plus ``cfg.procedural_shapes`` random shapes."""
    shapes = station_shapes(cfg.train_objects) if cfg.train_objects else []
    if cfg.procedural_shapes:
        shapes += procedural_shapes(cfg.procedural_shapes, seed=cfg.seed + 1)
    if cfg.train_corpus:
        shapes += corpus_shapes(cfg.train_corpus)
    if not shapes:
        raise ValueError("the encoder config trains on no shapes (train_objects empty and procedural_shapes = 0)")
    return shapes


def corpus_shapes(spec: str) -> list[Shape]:
    """The shapes of a corpus spec (``drake_tactile.shapes.load_objects_spec``) as Shapes."""
    from drake_tactile.shapes import load_objects_spec

    return [
        Shape(s.name, s.family, s.mesh)
        for s in tqdm(load_objects_spec(spec, lazy=True), desc=f"shapes {spec}", mininterval=2.0)
    ]


def build_completion_memory(
    model: ShapeBeliefModel, shapes: list[Shape], val_shapes: list[Shape], seed: int = 0
) -> dict:
    """Builds ``model``'s completion memory from the full-cloud codes of ``shapes``; beta
    is chosen on touch-like partial clouds of ``val_shapes`` (see
    ``ShapeBeliefModel.build_completion_memory``). Returns its code errors per beta."""
    rng = np.random.default_rng(seed)
    codes = np.concatenate(
        [
            model.encode_codes(
                [
                    sample_surface(s.mesh, MEMORY_POINTS, seed=seed + i)
                    for i, s in enumerate(shapes[j : j + 64], start=j)
                ]
            )
            for j in range(0, len(shapes), 64)
        ]
    )
    partial, full = [], []
    for i, s in enumerate(val_shapes):
        pts = sample_surface(s.mesh, MEMORY_POINTS, seed=50_000 + seed + i)
        for n_touches in (5, 20, 60):
            partial.append(contact_like(pts, n_touches, rng))
            full.append(pts)
    return model.build_completion_memory(codes, model.encode_codes(partial), model.encode_codes(full))


def training_sampler(pools: np.ndarray, cfg: EncoderConfig) -> CloudSampler:
    """The sampler of training inputs that ``cfg`` describes (subsets, patches, touches)."""
    return CloudSampler(
        pools,
        cfg.points_per_cloud,
        cfg.min_fraction,
        cfg.patch_probability,
        seed=cfg.seed,
        contact_probability=cfg.contact_probability,
        max_contacts=cfg.max_contacts,
        contact_radius=cfg.contact_radius / cfg.workspace_half_extent,
    )


def shape_pools(shapes: list[Shape], n: int, cfg: EncoderConfig, seed: int = 0) -> np.ndarray:
    """Normalised surface samples (S, n, 3) of each shape."""
    return np.stack([normalize_points(sample_surface(s.mesh, n, seed=seed + i), cfg) for i, s in enumerate(shapes)])


def fit_vae(
    vae: ShapeVAE,
    cfg: EncoderConfig,
    sampler: CloudSampler,
    progress: bool = True,
    time_budget_s: float | None = None,
    callback: Callable[[int, dict], None] | None = None,
    log_every: int = 25,
    schedule_by_time: bool = False,
    clock: Callable[[], float] = time.perf_counter,
) -> tuple[list[dict], float]:
    """Optimises ``vae`` for ``cfg.steps`` steps (or until ``time_budget_s``); returns
    (history, seconds). With ``schedule_by_time`` (needs ``time_budget_s``) the cosine
    learning-rate decay follows the elapsed fraction of the time budget instead of the
    step count, so that a run cut by the budget still ends at the final learning rate.
    ``clock`` measures the budget: wall time by default, ``time.process_time`` for CPU
    time (fair budgets on a machine shared with other jobs)."""
    if schedule_by_time and time_budget_s is None:
        raise ValueError("schedule_by_time needs a time_budget_s")
    opt = torch.optim.Adam(vae.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    steps = cfg.steps

    def lr_at(step: int) -> float:
        t = (clock() - t0) / time_budget_s if schedule_by_time else step / max(1, steps)
        f = cfg.lr_final_factor + (1 - cfg.lr_final_factor) * 0.5 * (1 + math.cos(math.pi * min(t, 1.0)))
        return cfg.lr * f

    history: list[dict] = []
    vae.train()
    t0 = clock()
    steps_iter = itertools.count() if schedule_by_time else range(steps)
    bar = tqdm(steps_iter, desc="train-encoder", disable=not progress, mininterval=1.0)
    for step in bar:
        for g in opt.param_groups:
            g["lr"] = lr_at(step)
        pts, mask, _ = sampler.batch(cfg.batch_size)
        terms = vae.elbo(
            pts, mask, kl_weight_at(cfg, step), chamfer_weight=cfg.chamfer_weight, chamfer_points=cfg.chamfer_points
        )
        opt.zero_grad(set_to_none=True)
        terms.loss.backward()
        torch.nn.utils.clip_grad_norm_(vae.parameters(), 10.0)
        opt.step()
        out_of_time = time_budget_s is not None and clock() - t0 > time_budget_s
        if step % log_every == 0 or step == steps - 1 or out_of_time:
            rec = {
                "step": step,
                "loss": terms.loss.item(),
                "nll": terms.nll.item(),
                "kl": terms.kl.item(),
                "seconds": clock() - t0,
            }
            history.append(rec)
            bar.set_postfix(nll=f"{rec['nll']:.3f}", kl=f"{rec['kl']:.1f}")
            if callback is not None:
                callback(step, rec)
        if out_of_time:
            break
    vae.eval()
    return history, clock() - t0


def train_encoder(
    cfg: EncoderConfig,
    shapes: list[Shape] | None = None,
    progress: bool = True,
    memory_shapes: list[Shape] | None = None,
    time_budget_s: float | None = None,
) -> TrainResult:
    """Trains a Shape-Belief Encoder and builds its Hopfield memory.

    Args:
        cfg: model and training config (``cfg.seed`` seeds everything).
        shapes: training shapes (default: ``training_shapes(cfg)``).
        progress: show a tqdm bar.
        memory_shapes: reference objects (default: the library objects ``cfg.memory_objects``).
        time_budget_s: stop the optimisation early after this many seconds.
    """
    t0 = time.perf_counter()
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    if shapes is None:
        shapes = training_shapes(cfg)
    pools = shape_pools(shapes, cfg.pool_points, cfg, seed=cfg.seed * 1000)
    sampler = training_sampler(pools, cfg)
    model = ShapeBeliefModel.from_config(cfg)
    cpu0 = time.process_time()
    history, loop_s = fit_vae(model.vae, cfg, sampler, progress=progress, time_budget_s=time_budget_s)
    loop_cpu_s = time.process_time() - cpu0
    if memory_shapes is None:
        memory_shapes = station_shapes(cfg.memory_objects) if cfg.memory_objects else []
    if memory_shapes:
        clouds = [sample_surface(s.mesh, MEMORY_POINTS, seed=777 + i) for i, s in enumerate(memory_shapes)]
        model.build_memory(clouds, [s.name for s in memory_shapes])
        model.cfg.memory_objects = tuple(s.name for s in memory_shapes)
    if cfg.completion_patterns:
        build_completion_memory(model, shapes, corpus_shapes(cfg.val_corpus) if cfg.val_corpus else [], cfg.seed)
    train_s = time.perf_counter() - t0
    model.meta.update(
        {
            "train_seconds": round(train_s, 2),
            "loop_seconds": round(loop_s, 2),
            "loop_cpu_seconds": round(loop_cpu_s, 2),
            "steps_done": history[-1]["step"] + 1 if history else 0,
            "final_nll": history[-1]["nll"] if history else None,
            "train_shapes": [s.name for s in shapes][:50],
            "n_train_shapes": len(shapes),
        }
    )
    return TrainResult(model, train_s, loop_s, history)
