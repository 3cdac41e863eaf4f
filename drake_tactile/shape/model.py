"""``ShapeBeliefModel``: the inference API of the Shape-Belief Encoder (for the Drake wrapper).

Input convention: points are an (N, 3) array in metres in the object/workspace frame (the
frame of ``drake_tactile.objects``: object footprint centred on the origin, base on z = 0).
The model maps the configured workspace cube (default centre (0, 0, 0.08), half-extent
0.1 m) to [-1, 1]^3; points outside it are dropped and counted. N may be 0.

    model = ShapeBeliefModel.from_pretrained("models/encoder/station")
    out = model.encode(points)          # BeliefOutput
    out.z, out.z_completed, out.belief  # (D,), (D,), (P,) numpy arrays
    model.memory_names                  # names of the P reference objects

Weights are ``model.safetensors`` (the VAE's tensors and the Hopfield patterns) plus
``config.json`` (the EncoderConfig, the memory names and metadata). Nothing is unpickled.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import torch
from safetensors.torch import save_file

from drake_tactile.checksums import CHECKSUM_KEY, checksums, load_safetensors, read_json, safetensors_shapes, verify
from drake_tactile.errors import InputError, WeightsFileError
from drake_tactile.shape.baselines import POINTNET_CODE
from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import pad_clouds
from drake_tactile.shape.encoder import ShapeVAE, reconstruction_terms
from drake_tactile.shape.gmm import GMM, gmm_from_raw
from drake_tactile.shape.hopfield import HopfieldMemory, auto_beta
from drake_tactile.shape.projection import denormalize_points, prepare_cloud
from drake_tactile.shape.refine import refine

FORMAT = "drake-tactile-shape-belief/1"
WEIGHTS_FILE = "model.safetensors"
CONFIG_FILE = "config.json"


class WeightsMismatchError(InputError):
    """A weights file whose tensors do not match the model its config describes."""


def _vae_for(cfg: EncoderConfig, file_shapes: dict) -> ShapeVAE:
    """The VAE of ``cfg``, to compare its shapes with a file's. Built for
    real when every layer of ``cfg`` is at most as wide as the file's widest tensor
    dimension (so it is small); otherwise on the meta device, which allocates nothing
    for a config of absurd sizes (but costs seconds on first use: it imports torch._dynamo)."""
    widest = max((d for shape in file_shapes.values() for d in shape), default=0)
    r = cfg.resolution
    for _ in cfg.receptor_channels:
        r = (r + 1) // 2  # each stride-2 3x3 convolution, padding 1
    projection = (cfg.n_maps * max(cfg.receptor_channels), cfg.n_maps * cfg.receptor_channels[-1] * r * r)
    widths = (
        cfg.encoder_hidden,
        cfg.decoder_hidden,
        2 * cfg.latent_dim,
        10 * cfg.n_components,
        *(projection if cfg.encoder == "projection" else (POINTNET_CODE,)),
    )
    if max(widths) <= widest:
        return ShapeVAE.from_config(cfg)
    with torch.device("meta"):
        return ShapeVAE.from_config(cfg)


@dataclass
class BeliefOutput:
    """What the encoder says about one cloud.

    Attributes:
        z: (D,) latent code mu_z of the cloud (the explored area).
        z_completed: (D,) code after the Hopfield iteration (predicted complete shape).
        belief: (P,) softmax(beta s(z, Z)) over the reference objects (Eq. 9, on z).
        belief_completed: (P,) the same on z_completed (sharper; used for recognition).
        n_points: points used (inside the workspace).
        n_dropped: points dropped for lying outside the workspace cube.
        hopfield_steps: Hopfield iterations taken (0 for an empty cloud).
    """

    z: np.ndarray
    z_completed: np.ndarray
    belief: np.ndarray
    belief_completed: np.ndarray
    n_points: int
    n_dropped: int
    hopfield_steps: int


class ShapeBeliefModel:
    """A trained Shape-Belief Encoder with its Hopfield memory of reference objects.

    Args:
        cfg: the model's config.
        vae: the encoder/decoder.
        memory: Hopfield memory of reference codes (may be None before it is built).
    """

    def __init__(
        self,
        cfg: EncoderConfig,
        vae: ShapeVAE,
        memory: HopfieldMemory | None = None,
        meta: dict[str, Any] | None = None,
    ):
        self.cfg = EncoderConfig.from_dict(cfg.to_dict())  # own copy: build_memory may set beta
        self.vae = vae.eval()
        self.memory = memory
        self.completion_memory: HopfieldMemory | None = None
        """Optional many-pattern memory that gives z' (see ``EncoderConfig.completion_patterns``)."""
        self.meta = dict(meta or {})
        self._auto_beta = cfg.hopfield_beta == 0

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_config(cls, cfg: EncoderConfig) -> "ShapeBeliefModel":
        """An untrained model."""
        torch.manual_seed(cfg.seed)
        return cls(cfg, ShapeVAE.from_config(cfg))

    @property
    def latent_dim(self) -> int:
        """Size of z and z_completed."""
        return self.cfg.latent_dim

    @property
    def n_references(self) -> int:
        """Size of the belief (number of stored reference objects)."""
        return 0 if self.memory is None else self.memory.n_patterns

    @property
    def memory_names(self) -> list[str]:
        """Names of the stored reference objects (the belief's order)."""
        return [] if self.memory is None else list(self.memory.names)

    def _make_memory(self, patterns: torch.Tensor, names: Sequence[str]) -> HopfieldMemory:
        c = self.cfg
        if c.hopfield_beta == 0:
            raise ValueError("hopfield_beta is 0 (automatic) but no memory was built to choose it from")
        return HopfieldMemory(
            patterns,
            beta=c.hopfield_beta,
            similarity=c.hopfield_similarity,
            max_iter=c.hopfield_max_iter,
            tol=c.hopfield_tol,
            names=list(names),
        )

    def build_memory(self, clouds: Sequence[np.ndarray], names: Sequence[str]) -> None:
        """Stores the codes of the reference objects' full clouds (workspace frame, m)."""
        if len(clouds) != len(names) or not clouds:
            raise ValueError(f"need one cloud per memory name (got {len(clouds)} clouds, {len(names)} names)")
        z = torch.as_tensor(self.encode_codes(clouds))
        if self.cfg.hopfield_beta == 0 or self._auto_beta:
            self._auto_beta = True
            self.cfg.hopfield_beta = auto_beta(z, self.cfg.hopfield_similarity, self.cfg.hopfield_retrieval_error)
            self.meta["hopfield_beta_auto"] = True
        self.memory = self._make_memory(z, names)

    def build_completion_memory(
        self,
        codes: np.ndarray,
        val_partial: np.ndarray,
        val_full: np.ndarray,
        betas: Sequence[float] = (1, 2, 5, 10, 20, 50, 100, 200, 500),
    ) -> dict:
        """Stores ``cfg.completion_patterns`` k-means centres of ``codes`` (the codes of
        the training shapes' full clouds, (S, D)) as the completion memory.

        Unless ``cfg.completion_beta`` is set, its inverse temperature is the one of
        ``betas`` with the lowest mean ||z'(partial) - z(full)||^2 over the held-out pairs
        (``val_partial``, ``val_full``: codes of partial and full clouds of the same
        shapes, (V, D) each). Returns the error per beta and, as 'none', with z' = z.
        """
        from scipy.cluster.vq import kmeans2

        k = self.cfg.completion_patterns
        codes = np.asarray(codes, dtype=np.float64)
        if k < 1:
            raise ValueError("EncoderConfig.completion_patterns is 0: no completion memory to build")
        if len(codes) < k:
            raise ValueError(f"completion_patterns {k} needs at least that many training codes, got {len(codes)}")
        centres, _ = kmeans2(codes, k, seed=self.cfg.seed, minit="++")
        patterns = torch.as_tensor(centres, dtype=torch.float32)
        zp = torch.as_tensor(np.asarray(val_partial), dtype=torch.float32)
        zf = torch.as_tensor(np.asarray(val_full), dtype=torch.float32)
        errors = {"none": float(((zp - zf) ** 2).sum(-1).mean())}
        c = self.cfg
        candidates = [c.completion_beta] if c.completion_beta > 0 else list(betas)
        for beta in candidates:
            mem = HopfieldMemory(
                patterns, beta=beta, similarity="cosine", max_iter=c.hopfield_max_iter, tol=c.hopfield_tol
            )
            zc, _ = mem.retrieve(zp)
            errors[float(beta)] = float(((zc - zf) ** 2).sum(-1).mean())
        if c.completion_beta == 0:
            c.completion_beta = min((b for b in errors if b != "none"), key=errors.get)
        self.completion_memory = self._make_completion_memory(patterns)
        self.meta["completion_code_error"] = {str(b): round(e, 5) for b, e in errors.items()}
        return errors

    def _make_completion_memory(self, patterns: torch.Tensor) -> HopfieldMemory:
        c = self.cfg
        return HopfieldMemory(
            patterns, beta=c.completion_beta, similarity="cosine", max_iter=c.hopfield_max_iter, tol=c.hopfield_tol
        )

    # ------------------------------------------------------------------ inference
    def _normalised(self, clouds: Sequence[np.ndarray]) -> tuple[list[np.ndarray], list[int]]:
        prepared = [prepare_cloud(c, self.cfg) for c in clouds]
        return [p.points for p in prepared], [p.n_dropped for p in prepared]

    def _padded(self, clouds: Sequence[np.ndarray]) -> tuple[torch.Tensor, torch.Tensor]:
        """The clouds prepared as the encoder takes them, padded: (B, N, 3) and the mask (B, N)."""
        return pad_clouds(self._normalised(clouds)[0])

    @torch.inference_mode()
    def encode_codes(self, clouds: Sequence[np.ndarray]) -> np.ndarray:
        """mu_z of several clouds (workspace frame, m) -> (B, D)."""
        return self.vae.encode(*self._padded(clouds))[0].numpy()

    def refine_codes(
        self,
        clouds: Sequence[np.ndarray],
        z: np.ndarray | None = None,
        steps: int | None = None,
        lr: float | None = None,
        seed: int = 0,
    ) -> np.ndarray:
        """Codes (B, D) refined to their clouds (workspace frame, m) by
        ``drake_tactile.shape.refine.refine``: ``steps`` Adam steps of learning rate ``lr``
        (None: the config's ``refine_steps``, ``refine_lr``) on the codes alone, from ``z``
        (default: mu_z of the clouds). Each step scores a random subset of
        ``points_per_cloud`` of the cloud's points (the training inputs' size) by the
        training loss's terms under the decoder: the GMM's mean negative log-likelihood,
        ``chamfer_weight`` times the Chamfer term of samples drawn with the weights'
        decoding, and ``kl_weight`` |z|^2 / 2 in place of the KL term (the prior of a
        point code). Seeded by ``seed``; a cloud with no points in the workspace keeps its code."""
        c = self.cfg
        steps = c.refine_steps if steps is None else steps
        lr = c.refine_lr if lr is None else lr
        if z is not None and len(z) != len(clouds):
            raise ValueError(f"{len(z)} codes for {len(clouds)} clouds; give one code per cloud")
        target, mask = self._padded(clouds)
        if z is None:
            with torch.inference_mode():
                z = self.vae.encode(target, mask)[0].numpy()  # encode_codes's, of the same padded clouds

        def loss(code: torch.Tensor, points: torch.Tensor, points_mask: torch.Tensor, g: torch.Generator):
            prior = c.kl_weight * 0.5 * code.pow(2).sum(-1).mean()
            return self._reconstruction_loss(self.vae.decode(code), points, points_mask, g) + prior

        z = torch.as_tensor(np.asarray(z, dtype=np.float32))
        return refine(z, target, mask, loss, steps, lr, c.points_per_cloud, seed).numpy()

    def _reconstruction_loss(
        self, gmm: GMM, points: torch.Tensor, points_mask: torch.Tensor, g: torch.Generator
    ) -> torch.Tensor:
        """The training loss's reconstruction part: mean NLL plus ``chamfer_weight`` times
        the Chamfer term of samples drawn with the weights' decoding."""
        c = self.cfg
        nll, chamfer = reconstruction_terms(
            gmm,
            points,
            points_mask,
            c.chamfer_weight,
            c.chamfer_points,
            generator=g,
            truncate=c.sample_truncation or None,
            in_plane=c.sample_in_plane,
        )
        return nll if chamfer is None else nll + c.chamfer_weight * chamfer

    def fit_gmms(self, clouds: Sequence[np.ndarray], z: np.ndarray, steps: int, lr: float, seed: int = 0) -> GMM:
        """The decoder's GMMs of codes ``z`` (B, D), then fitted to their clouds (workspace
        frame, m) directly: ``steps`` Adam steps of learning rate ``lr`` on the decoder's
        last-layer outputs (``gmm_from_raw``: every GMM the decoder can give), by
        ``refine_codes``'s loss without its prior term. A diagnostic, not a reconstruction
        the product uses: how close the decoder's output family comes to each cloud,
        whatever code the encoder gave."""
        if len(z) != len(clouds):
            raise ValueError(f"{len(z)} codes for {len(clouds)} clouds; give one code per cloud")
        floor = self.vae.decoder.eig_floor
        target, mask = self._padded(clouds)
        with torch.inference_mode():
            raw = self.vae.decoder.net(torch.as_tensor(np.asarray(z, dtype=np.float32)))

        def loss(r: torch.Tensor, points: torch.Tensor, points_mask: torch.Tensor, g: torch.Generator):
            return self._reconstruction_loss(gmm_from_raw(r, floor), points, points_mask, g)

        raw = refine(raw, target, mask, loss, steps, lr, self.cfg.points_per_cloud, seed)
        return gmm_from_raw(raw, floor)

    @torch.inference_mode()
    def encode(self, points: np.ndarray | torch.Tensor) -> BeliefOutput:
        """Projection + encoder + Hopfield for one cloud (N, 3) in the workspace frame (m).

        An empty cloud (N = 0, or every point outside the workspace) gets the code of the
        all-zero projection, an exactly uniform belief (there is no evidence, as at t = 0
        in the paper's Fig. 11) and z_completed = the mean of the stored patterns (one
        step of Eq. 1 with that uniform belief); iterating further from there would pick
        a pattern by numerical accident rather than by evidence.

        Raises:
            BadPointCloudError: wrong shape, NaN or infinite points.
            RuntimeError: the model has no Hopfield memory.
        """
        if self.memory is None:
            raise RuntimeError("this ShapeBeliefModel has no Hopfield memory; call build_memory() first")
        prep = prepare_cloud(points, self.cfg)
        p = torch.from_numpy(prep.points)[None]
        mu, _ = self.vae.encode(p, None)
        mem = self.memory
        P = mem.n_patterns
        completion = self.completion_memory or mem
        if prep.points.shape[0] == 0:
            uniform = np.full(P, 1.0 / P)
            zc = completion.patterns.mean(0)
            return BeliefOutput(mu[0].numpy(), zc.numpy(), uniform, uniform.copy(), 0, prep.n_dropped, 0)
        belief = mem.belief(mu)
        zc, steps = completion.retrieve(mu)
        belief_c = mem.belief(zc)
        return BeliefOutput(
            mu[0].numpy(),
            zc[0].numpy(),
            belief[0].double().numpy(),
            belief_c[0].double().numpy(),
            int(prep.points.shape[0]),
            prep.n_dropped,
            steps,
        )

    def belief(self, points: np.ndarray | torch.Tensor) -> np.ndarray:
        """The belief over ``memory_names`` (Eq. 9) of one cloud (workspace frame, m)."""
        return self.encode(points).belief

    @torch.inference_mode()
    def reconstruct(
        self,
        points: np.ndarray,
        n: int = 2048,
        complete: bool = False,
        seed: int = 0,
        truncate: float | None = None,
        in_plane: bool | None = None,
    ) -> np.ndarray:
        """Samples ``n`` points (workspace frame, m) from the GMM decoded from the cloud's
        code (``complete=False``; refined to the cloud by the config's ``refine_steps``) or
        from its Hopfield-completed code (``truncate``, ``in_plane``: see ``sample_from_codes``)."""
        if complete:
            z = self.encode(points).z_completed[None]
        else:
            z = self.refine_codes([points], seed=seed)
        return self.sample_from_codes(z, n, seed, truncate, in_plane)[0]

    @torch.inference_mode()
    def sample_from_codes(
        self,
        z: np.ndarray,
        n: int = 2048,
        seed: int = 0,
        truncate: float | None = None,
        in_plane: bool | None = None,
    ) -> np.ndarray:
        """Samples n points per code (B, D) -> (B, n, 3) in the workspace frame (m).

        ``truncate``: standard deviations at which each component's Gaussian is truncated
        (None: the config's ``sample_truncation``; 0: untruncated). ``in_plane``: each
        point in its component's principal plane (None: the config's ``sample_in_plane``).
        0 and False: the plain GMM."""
        gmm = self.vae.decode(torch.as_tensor(np.asarray(z, dtype=np.float32)))
        return self.sample_from_gmm(gmm, n, seed, truncate, in_plane)

    @torch.inference_mode()
    def sample_from_gmm(
        self, gmm: GMM, n: int = 2048, seed: int = 0, truncate: float | None = None, in_plane: bool | None = None
    ) -> np.ndarray:
        """Samples n points per GMM of a batch in normalised coordinates -> (B, n, 3) in the
        workspace frame (m); ``truncate`` and ``in_plane`` as ``sample_from_codes``."""
        if truncate is None:
            truncate = self.cfg.sample_truncation
        if in_plane is None:
            in_plane = self.cfg.sample_in_plane
        g = torch.Generator().manual_seed(seed)
        x = gmm.sample(n, generator=g, truncate=truncate or None, in_plane=in_plane).numpy()
        return denormalize_points(x, self.cfg)

    # ------------------------------------------------------------------ files
    def save_pretrained(self, directory: str | Path) -> Path:
        """Writes ``model.safetensors`` and ``config.json`` into ``directory``."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        tensors = {f"vae.{k}": v.detach().contiguous() for k, v in self.vae.state_dict().items()}
        if self.memory is not None:
            tensors["memory.patterns"] = self.memory.patterns.contiguous()
        if self.completion_memory is not None:
            tensors["completion.patterns"] = self.completion_memory.patterns.contiguous()
        save_file(tensors, str(d / WEIGHTS_FILE), metadata={"format": FORMAT})
        doc = {
            "format": FORMAT,
            "encoder_config": self.cfg.to_dict(),
            "memory_names": self.memory_names,
            "meta": self.meta,
            CHECKSUM_KEY: checksums(d, [WEIGHTS_FILE]),
        }
        (d / CONFIG_FILE).write_text(json.dumps(doc, indent=2) + "\n")
        return d

    @classmethod
    def from_pretrained(cls, directory: str | Path) -> "ShapeBeliefModel":
        """Loads a model written by ``save_pretrained`` (a folder, or its safetensors file).

        Raises:
            FileNotFoundError: missing files.
            WeightsMismatchError: tensors missing, unexpected or of the wrong shape for
                the model that ``config.json`` describes.
            WeightsFileError: ``config.json`` not valid JSON or not a valid config, the
                weights file damaged, or its SHA-256 not the one ``config.json`` records.
        """
        try:
            return cls._load_pretrained(directory)
        except (InputError, FileNotFoundError):
            raise
        except (KeyError, TypeError, ValueError, RuntimeError, AttributeError) as e:  # a config.json edited by hand
            raise WeightsFileError(
                f"encoder weights folder {str(directory)!r} could not be loaded: {type(e).__name__}: {e}"
            ) from None

    @classmethod
    def _load_pretrained(cls, directory: str | Path) -> "ShapeBeliefModel":
        d = Path(directory)
        if d.is_file():
            d = d.parent
        wpath, cpath = d / WEIGHTS_FILE, d / CONFIG_FILE
        for p in (wpath, cpath):
            if not p.is_file():
                raise FileNotFoundError(f"encoder weights folder {str(d)!r} lacks {p.name}")
        doc = read_json(cpath, "encoder config")
        if doc.get("format") != FORMAT:
            raise WeightsMismatchError(f"{str(cpath)!r} has format {doc.get('format')!r}, expected {FORMAT!r}")
        if not isinstance(doc.get("encoder_config"), dict):
            raise WeightsFileError(f"{str(cpath)!r}: encoder_config must be a mapping of EncoderConfig fields")
        try:
            cfg = EncoderConfig.from_dict(doc["encoder_config"])
        except (TypeError, ValueError) as e:
            raise WeightsFileError(f"{str(cpath)!r}: encoder_config is not a valid EncoderConfig: {e}") from None
        got = {k: s for k, s in safetensors_shapes(wpath).items() if k.startswith("vae.")}
        vae = _vae_for(cfg, got)
        expected = {f"vae.{k}": tuple(v.shape) for k, v in vae.state_dict().items()}
        missing = sorted(set(expected) - set(got))
        unexpected = sorted(set(got) - set(expected))
        wrong = sorted(
            f"{k}: file {got[k]} vs config {expected[k]}" for k in set(got) & set(expected) if got[k] != expected[k]
        )
        if missing or unexpected or wrong:
            raise WeightsMismatchError(
                f"weights {str(wpath)!r} do not match {str(cpath)!r}: "
                + "; ".join(
                    s
                    for s in [
                        f"missing {missing[:5]}" if missing else "",
                        f"unexpected {unexpected[:5]}" if unexpected else "",
                        f"wrong shapes {wrong[:5]}" if wrong else "",
                    ]
                    if s
                )
            )
        tensors = load_safetensors(wpath)
        if next(vae.parameters()).is_meta:
            vae = ShapeVAE.from_config(cfg)
        vae.load_state_dict({k[4:]: v for k, v in tensors.items() if k.startswith("vae.")})
        verify(doc, cpath, wpath)
        model = cls(cfg, vae, meta=doc.get("meta"))
        names = doc.get("memory_names") or []
        if "memory.patterns" in tensors:
            pat = tensors["memory.patterns"]
            if pat.ndim != 2 or pat.shape[1] != cfg.latent_dim or pat.shape[0] != len(names):
                raise WeightsMismatchError(
                    f"memory.patterns in {str(wpath)!r} has shape {tuple(pat.shape)}, expected "
                    f"({len(names)}, {cfg.latent_dim}) for memory_names {names}"
                )
            model.memory = model._make_memory(pat, names)
        if "completion.patterns" in tensors:
            pat = tensors["completion.patterns"]
            if pat.ndim != 2 or pat.shape[1] != cfg.latent_dim or pat.shape[0] != cfg.completion_patterns:
                raise WeightsMismatchError(
                    f"completion.patterns in {str(wpath)!r} has shape {tuple(pat.shape)}, expected "
                    f"({cfg.completion_patterns}, {cfg.latent_dim}) for completion_patterns"
                )
            model.completion_memory = model._make_completion_memory(pat)
        return model
