"""Modern Hopfield memory for shape completion (paper Eq. 1, Section IV-B) and the belief (Eq. 9).

The stored patterns ``Z`` (one row per reference object) are the encoder's codes of the
reference objects' full clouds. A query ``z`` is updated by

    z' = softmax(beta * s(z, Z)) Z

until it stops moving or a step limit, where ``s`` is the paper's dot product
``z Z^T`` ('dot') or the dot product of unit vectors ('cosine').

Default beta (automatic, ``auto_beta``): a stored pattern Z_i should be a fixed point of
Eq. 1, i.e. as a query it should keep at least 1 - eps of the softmax weight. With
separation Delta_i = s(Z_i, Z_i) - max_{j != i} s(Z_i, Z_j), the other P - 1 patterns get at
most (P - 1) exp(-beta Delta_i) of it, so beta >= ln((P - 1) / eps) / min_i Delta_i
(eps = 0.01 by default) makes every stored shape retrievable (the separation condition
of Ramsauer et al. 2021, "Hopfield Networks is All You Need"). A smaller beta makes the
iteration fall into a metastable state near the mean of the memory (so a partial box can
end at the ball, the most "central" shape); a much larger beta turns the belief of Eq. 9
into a hard argmax after the first touch. With 'cosine' similarity (the default) the
scale of beta does not depend on the code norms; the paper's raw dot product ('dot')
is kept as an option. ``drake_tactile.shape.recognition.beta_sweep`` measures recognition over beta.
"""

from __future__ import annotations

import math

import torch
from torch.nn import functional as F


def similarity_matrix(patterns: torch.Tensor, similarity: str) -> torch.Tensor:
    """s(Z_i, Z_j) for all pairs of stored patterns (P, P)."""
    k = F.normalize(patterns, dim=-1) if similarity == "cosine" else patterns
    return k @ k.T


def auto_beta(patterns: torch.Tensor, similarity: str = "cosine", eps: float = 0.01) -> float:
    """beta = ln((P - 1) / eps) / min_i Delta_i (see the module docstring); 1.0 for P = 1."""
    P = patterns.shape[0]
    if P < 2:
        return 1.0
    s = similarity_matrix(patterns.float(), similarity)
    off = s.clone()
    off.fill_diagonal_(-float("inf"))
    delta = (s.diagonal() - off.max(dim=1).values).min().item()
    if not delta > 1e-6:
        raise ValueError(
            f"stored Hopfield patterns are not separable (min separation {delta:.3g}); two reference "
            "objects have (nearly) the same code, give an explicit hopfield_beta or other references"
        )
    return float(math.log((P - 1) / eps) / delta)


class HopfieldMemory:
    """Stored patterns and the retrieval iteration.

    Args:
        patterns: (P, D) reference codes.
        beta: inverse temperature (None: ``auto_beta(patterns, similarity)``).
        similarity: 'dot' or 'cosine'.
        max_iter: step limit.
        tol: relative change ||z_{t+1} - z_t|| / ||z_t|| at which the iteration stops.
        names: optional names of the stored patterns.
    """

    def __init__(
        self,
        patterns: torch.Tensor,
        beta: float | None = None,
        similarity: str = "cosine",
        max_iter: int = 20,
        tol: float = 1e-5,
        names: list[str] | None = None,
    ):
        if patterns.ndim != 2 or patterns.shape[0] < 1:
            raise ValueError(f"Hopfield patterns must have shape (P >= 1, D), got {tuple(patterns.shape)}")
        if similarity not in ("dot", "cosine"):
            raise ValueError(f"similarity {similarity!r} must be 'dot' or 'cosine'")
        if beta is None:
            beta = auto_beta(patterns, similarity)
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
        """Number of stored patterns."""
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

    def completed_patterns(self) -> dict[str, torch.Tensor]:
        """Each stored object's own z': ``retrieve`` started from its stored code.

        Returns a map from pattern name to its completed code (D,), in ``names`` order.
        These are the z' that the memory gives when it reads an object as that object.
        """
        with torch.inference_mode():
            completed, _ = self.retrieve(self.patterns)
        return dict(zip(self.names, completed))
