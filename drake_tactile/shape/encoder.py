"""The local-projection encoder (paper Fig. 4 left) and the variational auto-encoder.

Every binary feature map gets its own CNN receptor; the receptors are run at once as
grouped convolutions (``groups = number of maps``), so no weights are shared between maps.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from drake_tactile.shape.baselines import PointNetVAEEncoder
from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.gmm import GMM, GMMDecoder
from drake_tactile.shape.projection import local_projection


class ProjectionEncoder(nn.Module):
    """Point cloud (normalised, padded with a mask) -> (mu_z, log sigma_z^2).

    Args:
        n_maps: number of feature maps (3 C^3).
        resolution: R.
        channels: receptor channels per stride-2 3x3 conv layer.
        hidden: MLP width.
        latent_dim: size of z.
        cells_per_axis: C.
    """

    def __init__(
        self,
        n_maps: int,
        resolution: int,
        channels: tuple[int, ...],
        hidden: int,
        latent_dim: int,
        cells_per_axis: int = 2,
    ):
        super().__init__()
        self.cells_per_axis = cells_per_axis
        self.resolution = resolution
        layers: list[nn.Module] = []
        c_in, r = 1, resolution
        for c in channels:
            layers += [nn.Conv2d(n_maps * c_in, n_maps * c, 3, stride=2, padding=1, groups=n_maps), nn.ReLU()]
            c_in, r = c, (r + 1) // 2
        self.receptors = nn.Sequential(*layers)
        self.mlp = nn.Sequential(
            nn.Flatten(), nn.Linear(n_maps * c_in * r * r, hidden), nn.ReLU(), nn.Linear(hidden, 2 * latent_dim)
        )

    def features(self, points: torch.Tensor, mask: torch.Tensor | None = None) -> torch.Tensor:
        """The binary local projections (B, n_maps, R, R)."""
        return local_projection(points, mask, self.cells_per_axis, self.resolution)

    def forward_maps(self, maps: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(mu, logvar) of q(z|X), each (B, latent_dim), from the projections ``maps`` (B, n_maps, R, R)."""
        mu, logvar = self.mlp(self.receptors(maps)).chunk(2, dim=-1)
        return mu, logvar.clamp(-12.0, 6.0)

    def forward(self, points: torch.Tensor, mask: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(mu, logvar) of q(z|X) of ``points`` (B, N, 3) in the normalised workspace; ``mask`` (B, N)
        marks the real ones."""
        return self.forward_maps(self.features(points, mask))


@dataclass
class ELBOTerms:
    """Scalar training terms of one batch."""

    loss: torch.Tensor  # -(mean per-point log-likelihood) + w * KL (+ w_cd * Chamfer)
    nll: torch.Tensor  # mean per-point negative log-likelihood (normalised units)
    kl: torch.Tensor  # mean per-cloud KL(q(z|X) || N(0, I))
    chamfer: torch.Tensor | None = None  # Chamfer x1000 of GMM samples vs the target (when weighted)


class ShapeVAE(nn.Module):
    """Encoder + reparameterisation + GMM decoder, trained by the ELBO (Eq. 4).

    ``encoder`` is any module mapping (points (B, N, 3), mask (B, N)) -> (mu, logvar);
    the local-projection encoder by default, DeepSets / PointNet++ for the baselines.
    """

    def __init__(self, encoder: nn.Module, decoder: GMMDecoder):
        super().__init__()
        self.encoder = encoder
        self.decoder = decoder

    @classmethod
    def from_config(cls, cfg: EncoderConfig) -> "ShapeVAE":
        """The encoder ``cfg.encoder`` (the local projections by default) and the GMM decoder
        sized by ``cfg``, freshly initialised."""
        if cfg.encoder == "pointnet":
            enc: nn.Module = PointNetVAEEncoder(cfg.latent_dim, cfg.encoder_hidden)
        else:
            enc = ProjectionEncoder(
                cfg.n_maps,
                cfg.resolution,
                cfg.receptor_channels,
                cfg.encoder_hidden,
                cfg.latent_dim,
                cfg.cells_per_axis,
            )
        dec = GMMDecoder(cfg.latent_dim, cfg.n_components, cfg.decoder_hidden, cfg.eig_floor, cfg.eig_init)
        return cls(enc, dec)

    def encode(self, points: torch.Tensor, mask: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(mu, logvar) of q(z|X) from the encoder."""
        return self.encoder(points, mask)

    def decode(self, z: torch.Tensor) -> GMM:
        """The GMM p(x|z) of codes ``z`` (B, latent_dim)."""
        return self.decoder(z)

    def elbo(
        self,
        points: torch.Tensor,
        mask: torch.Tensor | None,
        kl_weight: float,
        target: torch.Tensor | None = None,
        target_mask: torch.Tensor | None = None,
        chamfer_weight: float = 0.0,
        chamfer_points: int = 256,
    ) -> ELBOTerms:
        """Negative ELBO of a batch (one reparameterised sample of z per cloud).

        The reconstruction term is the GMM log-likelihood of ``target`` (default: the
        input points themselves), averaged over each cloud's valid points. With
        ``chamfer_weight`` > 0 the loss adds that times the Chamfer distance (x1000,
        normalised units) between ``chamfer_points`` reparameterised GMM samples and the
        target: the likelihood alone tolerates components whose tails leave the surface,
        and samples from those tails are what a reconstruction's Chamfer distance counts.
        """
        mu, logvar = self.encode(points, mask)
        z = mu + torch.randn_like(mu) * (0.5 * logvar).exp()
        gmm = self.decode(z)
        if target is None:
            target, target_mask = points, mask
        nll, chamfer = reconstruction_terms(gmm, target, target_mask, chamfer_weight, chamfer_points)
        kl = 0.5 * (mu.pow(2) + logvar.exp() - 1.0 - logvar).sum(-1)
        kl_mean = kl.mean()
        loss = nll + kl_weight * kl_mean
        if chamfer is not None:
            loss = loss + chamfer_weight * chamfer
        return ELBOTerms(loss=loss, nll=nll, kl=kl_mean, chamfer=chamfer)


def reconstruction_terms(
    gmm: GMM,
    target: torch.Tensor,
    target_mask: torch.Tensor | None,
    chamfer_weight: float = 0.0,
    chamfer_points: int = 256,
    generator: torch.Generator | None = None,
    truncate: float | None = None,
    in_plane: bool = False,
) -> tuple[torch.Tensor, torch.Tensor | None]:
    """(mean per-point NLL of ``target``'s valid points, Chamfer x1000 of ``chamfer_points``
    reparameterised samples, or None when ``chamfer_weight`` is 0), each averaged over the
    batch: the reconstruction part of the training loss. ``generator``, ``truncate`` and
    ``in_plane`` are ``GMM.sample``'s."""
    lp = gmm.log_prob(target)
    if target_mask is None:
        ll = lp.mean(-1)
    else:
        m = target_mask.to(lp.dtype)
        ll = (lp * m).sum(-1) / m.sum(-1).clamp_min(1.0)
    chamfer = None
    if chamfer_weight > 0:
        samples = gmm.sample(chamfer_points, generator=generator, truncate=truncate, in_plane=in_plane)
        chamfer = masked_chamfer_x1000(samples, target, target_mask)
    return -ll.mean(), chamfer


def masked_chamfer_x1000(pred: torch.Tensor, target: torch.Tensor, target_mask: torch.Tensor | None) -> torch.Tensor:
    """Mean over the batch of the squared-L2 Chamfer distance x1000 between ``pred``
    (B, M, 3) and the valid points of ``target`` (B, N, 3)."""
    d = torch.cdist(pred, target).pow(2)  # (B, M, N)
    if target_mask is not None:
        d = d.masked_fill(~target_mask[:, None, :], float("inf"))
    pred_to_target = d.min(-1).values.mean(-1)
    target_to_pred = d.min(1).values
    if target_mask is not None:
        m = target_mask.to(d.dtype)
        target_to_pred = (target_to_pred.masked_fill(~target_mask, 0.0) * m).sum(-1) / m.sum(-1).clamp_min(1.0)
    else:
        target_to_pred = target_to_pred.mean(-1)
    return 1000.0 * (pred_to_target + target_to_pred).mean()
