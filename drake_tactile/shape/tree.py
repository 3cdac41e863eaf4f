"""TopNet's rooted tree decoder (Tchapmi et al. 2019): a code -> a point set.

Shared by the TopNet baseline (behind a PointNet encoder) and the Shape-Belief Encoder's
``decoder: tree`` option (behind the local-projection encoder, from z).
"""

from __future__ import annotations

import math

import torch
from torch import nn


def mlp(sizes: list[int], last_act: bool = False) -> nn.Sequential:
    """Linear layers of ``sizes`` with ReLUs between them (and after the last with ``last_act``)."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2 or last_act:
            layers.append(nn.ReLU())
    return nn.Sequential(*layers)


class TreeDecoder(nn.Module):
    """Each level's MLP maps (code, node feature) to ``degree`` child features, the last
    level to 3-D points: prod(degrees) points per code.

    Args:
        code: size of the code it decodes.
        degrees: children per node at each level (the root's first).
        feat: size of a node's feature.
        hidden: width of the levels' MLPs.
    """

    def __init__(self, code: int = 256, degrees: tuple[int, ...] = (4, 4, 8, 8), feat: int = 8, hidden: int = 128):
        super().__init__()
        self.degrees, self.feat = tuple(degrees), feat
        self.root = mlp([code, hidden, degrees[0] * feat])
        self.levels = nn.ModuleList(
            mlp([code + feat, hidden, hidden // 2, d * (3 if i == len(degrees) - 2 else feat)])
            for i, d in enumerate(degrees[1:])
        )

    @property
    def n_points(self) -> int:
        """Points per decoded code."""
        return math.prod(self.degrees)

    def forward(self, c: torch.Tensor) -> torch.Tensor:
        """The point set (B, n_points, 3) of codes ``c`` (B, code)."""
        B = c.shape[0]
        nodes = torch.tanh(self.root(c).view(B, self.degrees[0], self.feat))
        for i, (lvl, d) in enumerate(zip(self.levels, self.degrees[1:])):
            n = nodes.shape[1]
            out = lvl(torch.cat([c[:, None].expand(-1, n, -1), nodes], -1))
            last = i == len(self.levels) - 1
            nodes = out.view(B, n * d, 3 if last else self.feat)
            if not last:
                nodes = torch.tanh(nodes)
        return nodes
