"""Configuration of the Shape-Belief Encoder (a dataclass, saved as JSON next to weights)."""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from drake_tactile.objects import TRAINING_OBJECTS

ENCODERS = ("projection", "pointnet")
"""Valid values of ``EncoderConfig.encoder``."""


@dataclass
class EncoderConfig:
    """Everything that defines a Shape-Belief Encoder model, its memory and its training.

    Point clouds are given in the object/workspace frame (metres). The workspace cube
    ``[centre - half_extent, centre + half_extent]^3`` is mapped to ``[-1, 1]^3``; the
    local projection, the GMM and the Hopfield memory all live in those normalised
    coordinates. The cube is fixed (it does not follow the partial cloud's bounding box,
    which moves as touches arrive).
    """

    # --- workspace normalisation ---
    workspace_center: tuple[float, float, float] = (0.0, 0.0, 0.08)
    """Centre of the workspace cube in the object frame (m)."""
    workspace_half_extent: float = 0.1
    """Half of the cube's edge (m); points outside the cube are dropped and counted."""

    # --- local projection (Fig. 3) ---
    cells_per_axis: int = 2
    """The cube is split into cells_per_axis^3 cells (2 -> 8 cells, as in the paper)."""
    resolution: int = 16
    """Each cell gives 3 orthogonal binary projections (xy, yz, xz) of resolution^2 pixels."""

    # --- encoder (Fig. 4 left) ---
    encoder: str = "projection"
    """The encoder of q(z|X): "projection", the paper's local projections and receptors
    (Fig. 4), or "pointnet", TopNet's PointNet on the coordinates (a shared per-point MLP
    64-128-256, a max-pool, a 256-number layer) and an MLP of encoder_hidden in its place."""
    receptor_channels: tuple[int, ...] = (8, 16, 16)
    """Channels of each independent receptor's stride-2 3x3 convolutions."""
    encoder_hidden: int = 256
    """Width of the MLP from the concatenated receptor outputs to (mu_z, log sigma_z^2)."""
    latent_dim: int = 32
    """Size of the latent code z."""

    # --- decoder (Fig. 4 right) ---
    decoder_hidden: int = 256
    """Width of the mixture density network's two hidden layers."""
    n_components: int = 32
    """Number K of GMM components."""
    eig_floor: float = 1e-6
    """Lower bound of every covariance eigenvalue (normalised units^2; 1e-6 = 0.1 mm std
    for the default 0.1 m half-extent)."""
    eig_init: float = 0.01
    """Eigenvalue (normalised units^2) that the decoder starts near."""

    sample_truncation: float = 0.0
    """Reconstructions draw each component's Gaussian truncated at this many standard
    deviations along its principal axes (0: the plain GMM of Fig. 2; metrics report both)."""
    sample_in_plane: bool = False
    """Reconstructions draw each point in its component's principal plane, dropping the
    spread along the component's thinnest axis; combines with ``sample_truncation`` (both
    off: the plain GMM). Decoding only: training's Chamfer term draws the plain GMM."""
    refine_steps: int = 0
    """Reconstructions from z first refine the code to its cloud: this many Adam steps on
    z alone, from mu_z (``ShapeBeliefModel.refine_codes``; 0: the encoder's code as it is).
    Read by ``reconstruct``, ``eval-encoder`` and the corpus and refinement tables; the
    codes that the policies and the memories read, and the memory ablation's, are not refined."""
    refine_lr: float = 0.01
    """Adam's learning rate of the code refinement (``refine_steps``)."""

    # --- ELBO (Eq. 4) ---
    kl_weight: float = 1e-3
    """Weight of the KL term relative to the mean per-point GMM log-likelihood."""
    kl_warmup_steps: int = 300
    """The KL weight rises linearly from 0 to kl_weight over these steps (0: no warm-up)."""

    # --- Hopfield memory (Eq. 1, 9) ---
    hopfield_beta: float = 0.0
    """Inverse temperature beta of softmax(beta z Z^T); 0 = automatic: when the memory is
    built, beta = ln((P - 1) / eps) / Delta with Delta the smallest separation of a stored
    pattern from the others and eps = hopfield_retrieval_error (see ``hopfield.py``); the
    value chosen is written back here and saved with the weights."""
    hopfield_retrieval_error: float = 0.01
    """eps of the automatic beta: the weight a stored pattern leaves to the others when it
    is itself the query."""
    hopfield_similarity: str = "cosine"
    """'dot' (the paper's z Z^T on raw codes) or 'cosine' (codes and patterns scaled to
    unit length before the dot product)."""
    hopfield_max_iter: int = 20
    """Step limit of the Hopfield iteration."""
    hopfield_tol: float = 1e-5
    """The iteration stops when ||z_{t+1} - z_t|| / ||z_t|| falls below this."""
    memory_objects: tuple[str, ...] = TRAINING_OBJECTS
    """Names of the reference objects whose codes form the memory Z (stored with the weights)."""
    completion_patterns: int = 0
    """Size of a separate shape-completion memory (0: none, z' comes from the reference
    memory as in the paper). With P > 0 the memory holds P k-means centres of the codes
    of the training shapes' full clouds, so on an unseen shape z' is a blend of the
    nearest known shapes rather than one of the few reference objects; the belief stays
    over ``memory_objects``."""
    completion_beta: float = 0.0
    """Inverse temperature of the completion memory (cosine similarity); 0 = chosen when
    the memory is built, by the lowest code error ||z'(partial) - z(full)|| on held-out
    partial clouds (written back here)."""

    # --- training ---
    train_objects: tuple[str, ...] = TRAINING_OBJECTS
    """Library objects (or mesh paths) trained on."""
    procedural_shapes: int = 0
    """Extra procedurally generated shapes (random families) added to the training set."""
    train_corpus: str = ""
    """A shape-corpus spec (``corpus:train:2000``, see ``drake_tactile.shapes``) whose
    shapes are added to the training set ('' for none)."""
    val_corpus: str = ""
    """A corpus spec of held-out shapes that choose the completion memory's beta
    (needed when ``completion_patterns`` > 0)."""
    pool_points: int = 4096
    """Surface samples drawn per training shape (inputs are subsets of this pool)."""
    points_per_cloud: int = 256
    """Points per training cloud (before the random subset)."""
    min_fraction: float = 0.125
    """Training inputs are random subsets keeping a fraction in [min_fraction, 1] of the
    cloud, and patch-like partial clouds (see patch_probability)."""
    patch_probability: float = 0.25
    """Probability that a training input is a connected surface patch instead of a subset."""
    contact_probability: float = 0.0
    """Probability that a training input is sparse contact-like samples instead: 1 to
    max_contacts touches, each up to 8 pool points within contact_radius of a surface point."""
    max_contacts: int = 32
    contact_radius: float = 0.01
    """Radius of one touch (m)."""
    chamfer_weight: float = 0.0
    """Weight of a Chamfer term (x1000, normalised units) between reparameterised GMM
    samples and the reconstruction target, added to the ELBO (0: the paper's ELBO alone)."""
    chamfer_points: int = 256
    """GMM samples per cloud in the Chamfer term."""
    batch_size: int = 16
    steps: int = 1800
    """Optimiser steps."""
    lr: float = 3e-3
    lr_final_factor: float = 0.1
    """Cosine decay of the learning rate to lr * lr_final_factor."""
    weight_decay: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        self.workspace_center = tuple(float(v) for v in self.workspace_center)  # type: ignore[assignment]
        self.receptor_channels = tuple(int(v) for v in self.receptor_channels)
        self.memory_objects = tuple(self.memory_objects)
        self.train_objects = tuple(self.train_objects)
        self.validate()

    # ------------------------------------------------------------------
    def validate(self) -> None:
        """Raises ValueError naming the first bad field."""
        if len(self.workspace_center) != 3 or not all(math.isfinite(v) for v in self.workspace_center):
            raise ValueError(f"workspace_center {self.workspace_center!r} must be 3 finite numbers (m)")
        if not (self.workspace_half_extent > 0 and math.isfinite(self.workspace_half_extent)):
            raise ValueError(f"workspace_half_extent {self.workspace_half_extent!r} must be > 0 (m)")
        if self.encoder not in ENCODERS:
            raise ValueError(f"encoder {self.encoder!r} must be one of {', '.join(map(repr, ENCODERS))}")
        for name in (
            "cells_per_axis",
            "resolution",
            "latent_dim",
            "n_components",
            "encoder_hidden",
            "decoder_hidden",
            "batch_size",
            "points_per_cloud",
            "pool_points",
        ):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} {v!r} must be a positive integer")
        if self.resolution < 2 ** len(self.receptor_channels):
            raise ValueError(
                f"resolution {self.resolution} is too small for {len(self.receptor_channels)} stride-2 "
                f"convolutions (receptor_channels={self.receptor_channels}); use >= {2 ** len(self.receptor_channels)}"
            )
        if not self.receptor_channels or min(self.receptor_channels) < 1:
            raise ValueError(f"receptor_channels {self.receptor_channels!r} must be positive integers")
        if not self.eig_floor > 0 or not self.eig_init > self.eig_floor:
            raise ValueError(f"need 0 < eig_floor ({self.eig_floor!r}) < eig_init ({self.eig_init!r})")
        if not self.sample_truncation >= 0:
            raise ValueError(f"sample_truncation {self.sample_truncation!r} must be >= 0 (0: none)")
        if not isinstance(self.sample_in_plane, bool):
            raise ValueError(f"sample_in_plane {self.sample_in_plane!r} must be true or false")
        if isinstance(self.refine_steps, bool) or not isinstance(self.refine_steps, int) or self.refine_steps < 0:
            raise ValueError(f"refine_steps {self.refine_steps!r} must be an integer >= 0 (0: no refinement)")
        if not self.refine_lr > 0:
            raise ValueError(f"refine_lr {self.refine_lr!r} must be > 0")
        if self.kl_weight < 0 or self.kl_warmup_steps < 0:
            raise ValueError(f"kl_weight {self.kl_weight!r} and kl_warmup_steps {self.kl_warmup_steps!r} must be >= 0")
        if not self.hopfield_beta >= 0:
            raise ValueError(f"hopfield_beta {self.hopfield_beta!r} must be > 0 (or 0 for automatic)")
        if not 0 < self.hopfield_retrieval_error < 1:
            raise ValueError(f"hopfield_retrieval_error {self.hopfield_retrieval_error!r} must be in (0, 1)")
        if self.hopfield_similarity not in ("dot", "cosine"):
            raise ValueError(f"hopfield_similarity {self.hopfield_similarity!r} must be 'dot' or 'cosine'")
        if self.hopfield_max_iter < 1:
            raise ValueError(f"hopfield_max_iter {self.hopfield_max_iter!r} must be >= 1")
        if not 0 < self.min_fraction <= 1:
            raise ValueError(f"min_fraction {self.min_fraction!r} must be in (0, 1]")
        if not 0 <= self.patch_probability <= 1:
            raise ValueError(f"patch_probability {self.patch_probability!r} must be in [0, 1]")
        if not 0 <= self.contact_probability <= 1 - self.patch_probability:
            raise ValueError(f"contact_probability {self.contact_probability!r} must be in [0, 1 - patch_probability]")
        if self.max_contacts < 1 or not self.contact_radius > 0:
            raise ValueError(
                f"max_contacts {self.max_contacts!r} must be >= 1 and contact_radius {self.contact_radius!r} > 0 (m)"
            )
        if self.steps < 0 or self.procedural_shapes < 0:
            raise ValueError(f"steps {self.steps!r} and procedural_shapes {self.procedural_shapes!r} must be >= 0")
        if self.completion_patterns > 0 and not self.val_corpus and self.completion_beta == 0:
            raise ValueError(
                "completion_patterns > 0 with an automatic completion_beta needs a val_corpus "
                "(e.g. 'corpus:val:100') to choose beta on"
            )
        if not isinstance(self.completion_patterns, int) or self.completion_patterns < 0:
            raise ValueError(f"completion_patterns {self.completion_patterns!r} must be an integer >= 0")
        if not self.completion_beta >= 0:
            raise ValueError(f"completion_beta {self.completion_beta!r} must be > 0 (or 0 for automatic)")
        if not self.chamfer_weight >= 0 or not isinstance(self.chamfer_points, int) or self.chamfer_points < 1:
            raise ValueError(
                f"chamfer_weight {self.chamfer_weight!r} must be >= 0 and chamfer_points "
                f"{self.chamfer_points!r} a positive integer"
            )
        if not self.lr > 0:
            raise ValueError(f"lr {self.lr!r} must be > 0")

    @property
    def n_maps(self) -> int:
        """Number of binary feature maps: cells x 3 planes."""
        return self.cells_per_axis**3 * 3

    # ------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """The fields as a JSON-ready dict (tuples as lists)."""
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, tuple):
                d[k] = list(v)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "EncoderConfig":
        """Builds a config from a dict; unknown keys are an error that names them."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"unknown encoder config keys {unknown}; valid keys are {sorted(known)}")
        return cls(**d)

    @classmethod
    def load(cls, path: str | Path) -> "EncoderConfig":
        """Loads a JSON or YAML config file."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"encoder config {str(path)!r} does not exist")
        text = path.read_text()
        if path.suffix.lower() in (".yaml", ".yml"):
            import yaml

            d = yaml.safe_load(text) or {}
        else:
            d = json.loads(text)
        if not isinstance(d, dict):
            raise ValueError(f"encoder config {str(path)!r} must hold a mapping, not {type(d).__name__}")
        return cls.from_dict(d)


__all__ = ["EncoderConfig", "field"]
