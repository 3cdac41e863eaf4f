"""The mixture-density decoder (paper Fig. 4 right; Eqs. 2, 3), GMM likelihood and sampling.

All GMM quantities are in normalised workspace coordinates ([-1, 1]^3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional as F

LOG_2PI = math.log(2.0 * math.pi)


@dataclass
class GMM:
    """A batch of K-component 3-D Gaussian mixtures.

    Attributes:
        log_pi: (B, K) log mixture weights (log-softmax).
        mu: (B, K, 3) means.
        eig: (B, K, 3) covariance eigenvalues lambda (> floor).
        rot: (B, K, 3, 3) rotations R = Rz(alpha) Ry(beta) Rx(gamma); Sigma = R diag(lambda) R^T.
    """

    log_pi: torch.Tensor
    mu: torch.Tensor
    eig: torch.Tensor
    rot: torch.Tensor

    @property
    def pi(self) -> torch.Tensor:
        """(B, K) mixture weights."""
        return self.log_pi.exp()

    def covariance(self) -> torch.Tensor:
        """(B, K, 3, 3) covariance matrices (Eq. 3)."""
        return self.rot @ torch.diag_embed(self.eig) @ self.rot.transpose(-1, -2)

    def log_prob(self, x: torch.Tensor) -> torch.Tensor:
        """Log-density of points ``x`` (B, N, 3) under each batch item's GMM -> (B, N).

        Computed in each component's principal frame (y = R^T (x - mu)), with log-sum-exp
        over components, so it is stable for small eigenvalues and far points.
        """
        B, K, _ = self.mu.shape
        rt = self.rot.transpose(-1, -2)  # (B, K, 3, 3): rows of R^T
        w = rt.reshape(B, K * 3, 3)  # stacked R_k^T
        y = x @ w.transpose(1, 2) - torch.einsum("bkij,bkj->bki", rt, self.mu).reshape(B, 1, K * 3)
        y = y * self.eig.rsqrt().reshape(B, 1, K * 3)
        maha = (y * y).view(B, x.shape[1], K, 3).sum(-1)  # (B, N, K)
        log_det = self.eig.log().sum(-1)  # (B, K)
        log_n = -0.5 * (maha + log_det[:, None] + 3 * LOG_2PI)
        return torch.logsumexp(self.log_pi[:, None] + log_n, dim=-1)

    def sample(
        self,
        n: int,
        generator: torch.Generator | None = None,
        truncate: float | None = None,
        in_plane: bool = False,
    ) -> torch.Tensor:
        """Draws ``n`` points from each GMM (paper Fig. 2 right) -> (B, n, 3).

        ``truncate`` > 0 draws each component's standard-normal coordinates (along its
        principal axes) from a normal truncated at +-truncate; None or 0: untruncated.
        ``in_plane`` draws each point in its component's principal plane (the coordinate
        along the smallest-eigenvalue axis set to 0): a component models a patch of surface,
        and its spread normal to the patch is off the surface. Neither: the plain GMM.
        """
        B, K, _ = self.mu.shape
        k = torch.multinomial(self.pi, n, replacement=True, generator=generator)  # (B, n)
        if truncate:
            if not truncate > 0:
                raise ValueError(f"sample truncation {truncate!r} must be > 0 (standard deviations) or None")
            eps = torch.nn.init.trunc_normal_(
                torch.empty(B, n, 3, dtype=self.mu.dtype), 0.0, 1.0, -truncate, truncate, generator=generator
            )
        else:
            eps = torch.randn(B, n, 3, generator=generator, dtype=self.mu.dtype)
        mu = torch.gather(self.mu, 1, k[..., None].expand(B, n, 3))
        eig = torch.gather(self.eig, 1, k[..., None].expand(B, n, 3))
        sd = eig.sqrt()
        if in_plane:
            sd = sd * (1 - F.one_hot(eig.argmin(-1), 3).to(sd.dtype))
        rot = torch.gather(self.rot, 1, k[..., None, None].expand(B, n, 3, 3))
        return mu + torch.einsum("bnij,bnj->bni", rot, eps * sd)


def rpy_to_matrix(roll: torch.Tensor, pitch: torch.Tensor, yaw: torch.Tensor) -> torch.Tensor:
    """R = Rz(yaw) Ry(pitch) Rx(roll) (Eq. 2), batched over any leading shape -> (..., 3, 3)."""
    cr, sr = roll.cos(), roll.sin()
    cp, sp = pitch.cos(), pitch.sin()
    cy, sy = yaw.cos(), yaw.sin()
    row0 = torch.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1)
    row1 = torch.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1)
    row2 = torch.stack([-sp, cp * sr, cp * cr], -1)
    return torch.stack([row0, row1, row2], -2)


class GMMDecoder(nn.Module):
    """Mixture density network: latent z -> K-component GMM.

    Per component it predicts a weight logit (softmax over K), a mean (tanh, inside the
    cube), three eigenvalues (``floor + softplus``) and roll-pitch-yaw angles
    (``pi * tanh``, in [-pi, pi]).
    """

    def __init__(
        self, latent_dim: int, n_components: int, hidden: int = 256, eig_floor: float = 1e-4, eig_init: float = 0.01
    ):
        super().__init__()
        self.K = n_components
        self.eig_floor = eig_floor
        self.net = nn.Sequential(
            nn.Linear(latent_dim, hidden),
            nn.ReLU(),
            nn.Linear(hidden, hidden),
            nn.ReLU(),
            nn.Linear(hidden, n_components * 10),
        )
        last = self.net[-1]
        with torch.no_grad():
            last.weight.mul_(0.1)
            b = last.bias.view(n_components, 10)
            b.zero_()
            g = torch.Generator().manual_seed(1234)
            # Means start spread over the cube (atanh of uniform in [-0.6, 0.6]).
            b[:, 1:4] = torch.atanh(torch.rand(n_components, 3, generator=g) * 1.2 - 0.6)
            # softplus^-1(eig_init - floor)
            v = eig_init - eig_floor
            b[:, 4:7] = math.log(math.expm1(v))

    def forward(self, z: torch.Tensor) -> GMM:
        """The GMM of codes ``z`` (B, latent_dim): weights, means in the unit cube, eigenvalues and rotations."""
        return gmm_from_raw(self.net(z), self.eig_floor)


def gmm_from_raw(raw: torch.Tensor, eig_floor: float) -> GMM:
    """The GMM of the decoder's last-layer outputs ``raw`` (B, K * 10): per component a
    weight logit, a mean (tanh), three eigenvalues (``eig_floor + softplus``) and
    roll-pitch-yaw angles (``pi * tanh``). Every GMM that the decoder can give is one of
    these, so fitting ``raw`` to a cloud shows what its output family can reach."""
    out = raw.view(raw.shape[0], -1, 10)
    log_pi = F.log_softmax(out[..., 0], dim=-1)
    mu = torch.tanh(out[..., 1:4])
    eig = eig_floor + F.softplus(out[..., 4:7])
    ang = math.pi * torch.tanh(out[..., 7:10])
    rot = rpy_to_matrix(ang[..., 0], ang[..., 1], ang[..., 2])
    return GMM(log_pi=log_pi, mu=mu, eig=eig, rot=rot)
