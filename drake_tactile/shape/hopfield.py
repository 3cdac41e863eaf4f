"""Modern Hopfield memory for shape completion (paper Eq. 1, Section IV-B) and the belief (Eq. 9).

The stored patterns ``Z`` (one row per reference object) are the encoder's codes of the
reference objects' full clouds. A query ``z`` is updated by

    z' = softmax(beta * s(z, Z)) Z

until it stops moving or a step limit, where ``s`` is the paper's dot product
``z Z^T`` ('dot') or the dot product of unit vectors ('cosine').

Default beta (cosine similarity, beta = 8): cosine similarities lie in [-1, 1], so beta
sets the largest possible log-odds between two patterns (2 beta). With beta = 8 a query
that is 0.3 closer (in cosine) to one pattern than to the next gives it e^{2.4} ~ 11x the
weight in one step, and the iteration then converges to that pattern in a few steps,
while a query that sits between two patterns keeps a mixed belief (as in the paper's
Fig. 11, which rises gradually to ~90%). Much larger beta makes the belief a hard argmax
after the first touches; much smaller beta keeps it near uniform and makes z' the mean
of the memory. ``scripts/encoder_beta_sweep.py`` measures recognition over beta.
With raw dot products the scale depends on the code norms, which is why the paper's
'dot' mode is kept only as an option.
"""

from __future__ import annotations

import torch
from torch.nn import functional as F


class HopfieldMemory:
    """Stored patterns and the retrieval iteration.

    Args:
        patterns: (P, D) reference codes.
        beta: inverse temperature.
        similarity: 'dot' or 'cosine'.
        max_iter: step limit.
        tol: relative change ||z_{t+1} - z_t|| / ||z_t|| at which the iteration stops.
        names: optional names of the stored patterns.
    """

    def __init__(self, patterns: torch.Tensor, beta: float = 8.0, similarity: str = "cosine",
                 max_iter: int = 20, tol: float = 1e-5, names: list[str] | None = None):
        if patterns.ndim != 2 or patterns.shape[0] < 1:
            raise ValueError(f"Hopfield patterns must have shape (P >= 1, D), got {tuple(patterns.shape)}")
        if similarity not in ("dot", "cosine"):
            raise ValueError(f"similarity {similarity!r} must be 'dot' or 'cosine'")
        if not beta > 0:
            raise ValueError(f"beta {beta!r} must be > 0")
        if names is not None and len(names) != patterns.shape[0]:
            raise ValueError(f"{len(names)} pattern names for {patterns.shape[0]} patterns")
        self.patterns = patterns.detach().float()
        self.beta = float(beta)
        self.similarity = similarity
        self.max_iter = int(max_iter)
        self.tol = float(tol)
        self.names = list(names) if names is not None else [str(i) for i in range(patterns.shape[0])]
        self._keys = F.normalize(self.patterns, dim=-1) if similarity == "cosine" else self.patterns

    @property
    def n_patterns(self) -> int:
        return self.patterns.shape[0]

    def scores(self, z: torch.Tensor) -> torch.Tensor:
        """beta * s(z, Z) for queries (B, D) -> (B, P)."""
        q = F.normalize(z, dim=-1) if self.similarity == "cosine" else z
        return self.beta * q @ self._keys.T

    def belief(self, z: torch.Tensor) -> torch.Tensor:
        """softmax(beta s(z, Z)) (Eq. 9) for queries (B, D) -> (B, P)."""
        return torch.softmax(self.scores(z), dim=-1)

    def step(self, z: torch.Tensor) -> torch.Tensor:
        """One update of Eq. 1."""
        return self.belief(z) @ self.patterns

    def retrieve(self, z: torch.Tensor) -> tuple[torch.Tensor, int]:
        """Iterates Eq. 1 from ``z`` (B, D) to convergence or ``max_iter`` steps.

        Returns the completed codes z' (B, D) and the number of steps taken.
        """
        cur = z
        for it in range(1, self.max_iter + 1):
            nxt = self.step(cur)
            delta = (nxt - cur).norm(dim=-1) / cur.norm(dim=-1).clamp_min(1e-12)
            cur = nxt
            if bool((delta < self.tol).all()):
                return cur, it
        return cur, self.max_iter
