"""VoxelEntropyMap: the paper's voxel occupancy counters and the information-gain reward.

Section IV-C of the paper: the workspace is voxelised; each cell c holds two counters,
N_o (the sensors touched the object in c) and N_f (a sensor was in c and felt nothing).
Its occupancy estimate is p_c = N_o / (N_o + N_f) (Eq. 5; p_c = 0.5 for a cell never
observed), its entropy H(c) = -p_c log p_c - (1 - p_c) log(1 - p_c) (Eq. 6, natural log,
0 log 0 = 0), and the reward over one action step is the information gain
I_t = sum_c H_{t-1}(c) - H_t(c) (Eq. 7).

Which cells a sample marks (per pad, at every sample of the sensing rate):

* pad not touching (touch flag 0): every cell whose volume overlaps the pad's volume
  (the oriented box ``pad_size`` centred at the pad frame P, pose X_WP; an exact
  separating-axis test of the box against each cell's axis-aligned box; cells that
  only share a face, edge or corner with the pad are not marked) gets N_f += 1 (a
  cell that both non-touching pads overlap gets 2);
* pad touching (touch flag 1): only the cell that contains the contact point p_WC gets
  N_o += 1, and nothing is marked free by that pad in that sample.

Cells outside the grid are ignored (a pad or contact outside it marks nothing).
A sample costs in proportion to the cells near the pads, never the grid size: the
running total entropy is updated by the changes of the marked cells only.

Storage and cost. The counters are large (two int32 per cell) and live in the Context
as an abstract *parameter* (a ``VoxelCounters``), while the small summary (sample count,
entropy, entropy at the start of the action step, explored and observed cell counts)
is discrete state. The periodic discrete update writes the summary and increments the
counters of the marked cells in place. This keeps a sample's cost independent of the
grid size: Drake deep-copies abstract *state* twice per event, which for a 64^3 grid
would cost more than the update itself, whereas parameters are not copied by events.
``SetDefaultContext`` (which DrakeGymEnv calls at every reset) restores both to the
empty map; a context whose state was reset to defaults without its parameters is
detected at its next sample (the summary's sample count is 0 while the counters'
is not) and its counters are cleared then; the opposite (parameters reset, state not)
raises RuntimeError at the next sample. Cloned contexts own independent counters. As
the counters change during the update's calculation, a simulator step aborted by an
exception after this update ran leaves them one sample ahead, which the next sample
reports (RuntimeError); reset the context after such a failure (DrakeGymEnv does).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_tactile import checks

LN2 = math.log(2.0)

# Indices into the discrete summary state.
_SAMPLES, _ENTROPY, _ENTROPY_STEP_START, _EXPLORED, _OBSERVED = range(5)
_SUMMARY_SIZE = 5


def _separating_axes(R: np.ndarray) -> np.ndarray:
    """The 12 candidate separating axes of a box of rotation R against axis-aligned
    cells beyond the world axes: the box's axes u_i (the columns of R) and e_k x u_i."""
    U = R.T
    return np.vstack([U] + [np.cross(np.eye(3)[k], U) for k in range(3)])


# The axes are linear in R: _AXES_OF_R @ R.reshape(9) gives them, flattened.
_AXES_OF_R = np.column_stack([_separating_axes(np.eye(9)[j].reshape(3, 3)).reshape(36) for j in range(9)])
_EMPTY = np.empty(0, dtype=np.int64)
_EMPTY.flags.writeable = False


def cell_entropy(n_o, n_f) -> np.ndarray:
    """H(c) of Eq. 6 (nats) for counters ``n_o``, ``n_f`` (arrays or scalars).

    p = n_o / (n_o + n_f), with p = 0.5 where both are 0; 0 log 0 = 0.
    """
    n_o = np.asarray(n_o, dtype=float)
    n_f = np.asarray(n_f, dtype=float)
    total = n_o + n_f
    with np.errstate(divide="ignore", invalid="ignore"):
        p = np.where(total > 0, n_o / np.where(total > 0, total, 1.0), 0.5)
        q = 1.0 - p
        h = -np.where(p > 0, p * np.log(np.where(p > 0, p, 1.0)), 0.0) - np.where(
            q > 0, q * np.log(np.where(q > 0, q, 1.0)), 0.0
        )
    return h


# Tables for the entropy of integer counters: x ln x, ln t (ln 2 at t = 0, the value of
# an unobserved cell) and 1 / t (0 at t = 0). Grown on demand.
_TABLE = np.empty(0)
_XLOGX = _LOG = _INV = _TABLE


def _grow_tables(size: int) -> None:
    global _TABLE, _XLOGX, _LOG, _INV
    size = max(size, 2 * _TABLE.size, 1 << 12)
    n = np.arange(size, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        _XLOGX = np.where(n > 0, n * np.log(np.maximum(n, 1.0)), 0.0)
        _LOG = np.where(n > 0, np.log(np.maximum(n, 1.0)), LN2)
        _INV = np.where(n > 0, 1.0 / np.maximum(n, 1.0), 0.0)
    _TABLE = n


_grow_tables(1 << 14)


def _disjoint(blocks: list) -> bool:
    """Whether no two candidate blocks (per-axis index ranges) intersect."""
    for a in range(len(blocks)):
        for b in range(a + 1, len(blocks)):
            if all(lo_a < hi_b and lo_b < hi_a for (lo_a, hi_a), (lo_b, hi_b) in zip(blocks[a], blocks[b])):
                return False
    return True


def _entropy_of(o: int, f: int) -> float:
    """H(c) of Eq. 6 for one cell's integer counters (scalar, plain floats)."""
    t = o + f
    if t == 0:
        return LN2
    h = math.log(t)
    if o:
        h -= o * math.log(o) / t
    if f:
        h -= f * math.log(f) / t
    return h


class NonFiniteBoxError(ValueError):
    """A box given to VoxelGrid.cells_overlapping_boxes has a non-finite pose."""

    def __init__(self, box: int, message: str):
        super().__init__(message)
        self.box = box
        """Index of the offending box."""


class VoxelGrid:
    """An axis-aligned grid of cubic cells: geometry and index arithmetic.

    The grid has ``n_k = ceil(extent_k / resolution)`` cells along each world axis k,
    centred at ``centre`` (so it spans ``n_k * resolution``, at least ``extent_k``).
    Cells are numbered flat in C order: ``flat = (i * n_y + j) * n_z + k``.
    """

    def __init__(self, centre, extent, resolution: float):
        centre = np.asarray(centre, dtype=float).reshape(-1)
        extent = np.asarray(extent, dtype=float).reshape(-1)
        if extent.size == 1:
            extent = np.repeat(extent, 3)
        if centre.shape != (3,) or not np.all(np.isfinite(centre)):
            raise ValueError(f"voxel grid centre {centre.tolist()} must be 3 finite values (m)")
        if extent.shape != (3,) or not np.all(np.isfinite(extent)) or np.any(extent <= 0):
            raise ValueError(f"voxel grid extent {extent.tolist()} must be 3 finite values > 0 (m)")
        resolution = float(resolution)
        if not math.isfinite(resolution) or resolution <= 0:
            raise ValueError(f"voxel grid resolution {resolution!r} must be a finite cell size > 0 (m)")
        n = np.ceil(extent / resolution - 1e-9).astype(np.int64)
        if np.prod(n) > 2**28:
            raise ValueError(
                f"voxel grid of {n.tolist()} cells (extent {extent.tolist()} m at resolution {resolution} m) "
                "is too large; use at most 2^28 cells"
            )
        self.centre = centre
        self.resolution = resolution
        self.shape = tuple(int(v) for v in n)
        self.num_cells = int(np.prod(n))
        self.lower = centre - 0.5 * resolution * n
        """World position of the grid's lower corner (m)."""
        self.upper = centre + 0.5 * resolution * n
        self._strides = np.array([self.shape[1] * self.shape[2], self.shape[2], 1], dtype=np.int64)
        self._radius_cache = {}
        self._block_cache = {}
        self._lower_floats = self.lower.tolist()
        self._stride_ints = [int(v) for v in self._strides]

    def cell_of(self, p_W) -> int:
        """Flat index of the cell that contains world point ``p_W``, or -1 outside."""
        return self._cell_of_floats([float(v) for v in np.asarray(p_W, dtype=float).reshape(3)])

    def _cell_of_floats(self, p_W) -> int:
        flat = 0
        for v, l_k, n_k, stride in zip(p_W, self._lower_floats, self.shape, self._stride_ints):
            i = (v - l_k) / self.resolution
            if not (0.0 <= i < n_k):  # also False for NaN
                return -1
            flat += min(int(i), n_k - 1) * stride
        return flat

    def unflatten(self, flat) -> np.ndarray:
        """(M, 3) integer cell coordinates of flat indices."""
        return np.stack(np.unravel_index(np.asarray(flat, dtype=np.int64), self.shape), axis=-1)

    def cell_centres(self, flat) -> np.ndarray:
        """(M, 3) world positions of the centres of cells ``flat``."""
        return self.lower + (self.unflatten(flat) + 0.5) * self.resolution

    def cells_overlapping_box(self, X_WB: RigidTransform, size) -> np.ndarray:
        """Sorted flat indices of the cells whose volume overlaps the box of edge
        lengths ``size`` centred at frame B (pose X_WB), by the separating-axis test.

        Cost is proportional to the number of cells near the box, not the grid size.
        """
        R = X_WB.rotation().matrix()
        c = X_WB.translation()
        return self.cells_overlapping_boxes(R[None], c[None], size)[0]

    def _radius_map(self, size: np.ndarray):
        """(L, r0) with radius = L @ |R|.reshape(9) + r0: for each separating axis a of
        ``_AXES_OF_R``, the sum of the projected half-widths of a cell and of the box
        (edges ``size``, rotation R) on a, less a relative tolerance of 1e-9, plus
        1e-300 (so that a zero axis separates nothing). Cached per box size.

        With M = |R| and u_i the box axes (columns of R): on u_i the box projects h_i
        and a cell (s/2) sum_m M[m, i]; on e_k x u_i, since (e_k x u_i) . u_j =
        e_k . (u_i x u_j) = +-R[k, l] ({i, j, l} = {0, 1, 2}), the box projects
        sum_{j != i} h_j M[k, l] and a cell (s/2) (sum_m M[m, i] - M[k, i]).
        """
        key = tuple(size.tolist())
        cached = self._radius_cache.get(key)
        if cached is not None:
            return cached
        h, s = 0.5 * np.asarray(size, dtype=float), self.resolution

        def radius(M):
            r = np.empty(12)
            for i in range(3):
                r[i] = h[i] + 0.5 * s * M[:, i].sum()
            for k in range(3):
                for i in range(3):
                    j1, j2 = [j for j in range(3) if j != i]
                    r[3 + 3 * k + i] = h[j1] * M[k, j2] + h[j2] * M[k, j1] + 0.5 * s * (M[:, i].sum() - M[k, i])
            return r

        r0 = radius(np.zeros((3, 3)))
        L = np.column_stack([radius(np.eye(9)[m].reshape(3, 3)) - r0 for m in range(9)])
        cached = (L * (1 - 1e-9), r0 * (1 - 1e-9) + 1e-300)
        self._radius_cache[key] = cached
        return cached

    def cells_overlapping_boxes(self, R_WB: np.ndarray, p_WB: np.ndarray, size):
        """The cells overlapped by any of n boxes of edge lengths ``size``, rotations
        ``R_WB`` (n, 3, 3) and centres ``p_WB`` (n, 3): (sorted flat indices, the number
        of boxes overlapping each). Raises NonFiniteBoxError (a ValueError) naming the
        first non-finite box.
        """
        R_WB = np.asarray(R_WB, dtype=float).reshape(-1, 3, 3)
        p_WB = np.asarray(p_WB, dtype=float).reshape(-1, 3)
        size = np.asarray(size, dtype=float)
        parts, blocks = [], []
        for b in range(len(p_WB)):
            try:
                cells, block = self._box_cells(R_WB[b], p_WB[b], size)
            except ValueError as e:
                raise NonFiniteBoxError(b, f"box {b}: {e}") from None
            if cells.size:
                parts.append(cells)
                blocks.append(block)
        if not parts:
            return _EMPTY, _EMPTY
        if len(parts) == 1:
            return parts[0], np.ones(parts[0].size, dtype=np.int64)
        if _disjoint(blocks):
            cells = np.concatenate(parts)
            order = np.argsort(cells, kind="stable")
            return cells[order], np.ones(cells.size, dtype=np.int64)
        return np.unique(np.concatenate(parts), return_counts=True)

    def _block_cells(self, nx: int, ny: int, nz: int):
        """(centre of each cell of an nx x ny x nz block relative to the block's lower
        corner (m), (N, 3); its flat index relative to the corner's, (N,)), C order.
        Cached per block shape (a pad meets a handful of shapes)."""
        key = (nx, ny, nz)
        cached = self._block_cache.get(key)
        if cached is None:
            ijk = np.indices(key).reshape(3, -1).T
            cached = ((ijk + 0.5) * self.resolution, ijk @ self._strides)
            self._block_cache[key] = cached
        return cached

    def _box_cells(self, R: np.ndarray, c: np.ndarray, size: np.ndarray):
        """(sorted flat indices of the cells overlapping one box, its candidate block
        as per-axis index ranges).

        The separating-axis test of the box against each cell: a cell overlaps the
        box unless the two separate along one of the 15 axes (3 world axes, 3 box axes,
        9 cross products of a world and a box axis). The world axes give the candidate
        block; the other 12 are tested on every cell of the block in one matrix product
        (a block holds at most a few dozen cells, so one product is cheaper than
        testing the cross axes only on the cells the box axes leave).
        Strict inequalities with a relative tolerance of 1e-9: cells that only touch
        the box are not marked.
        """
        h = 0.5 * size
        M = np.abs(R)
        r_W = M @ h  # half extents of the box's world-aligned bounding box
        s = self.resolution
        # Cells i along axis k overlap the bounding box strictly iff
        # lower + i s < c + r and lower + (i + 1) s > c - r. (3-vectors: plain floats.)
        c_f, r_f = c.tolist(), r_W.tolist()
        block = []
        for c_k, r_k, l_k, n_k in zip(c_f, r_f, self._lower_floats, self.shape):
            if not (math.isfinite(c_k) and math.isfinite(r_k)):
                raise ValueError(f"pose is not finite: position {c_f}, rotation {R.tolist()}")
            lo_k = max(math.floor((c_k - r_k - l_k) / s + 1e-9), 0)
            hi_k = min(math.ceil((c_k + r_k - l_k) / s - 1e-9), n_k)
            if hi_k <= lo_k:
                return _EMPTY, None
            block.append((lo_k, hi_k))
        (x0, x1), (y0, y1), (z0, z1) = block
        # The 12 other axes in one product: every candidate cell's centre relative to
        # the box centre, projected on the 3 box axes u_i and the 9 cross products
        # e_k x u_i (the rows of _AXES_OF_R @ R), against the closed-form radii.
        offsets, flat_offsets = self._block_cells(x1 - x0, y1 - y0, z1 - z0)
        corner = [l_k + i_k * s - c_k for l_k, i_k, c_k in zip(self._lower_floats, (x0, y0, z0), c_f)]
        axes = (_AXES_OF_R @ R.reshape(9)).reshape(12, 3)
        L, r0 = self._radius_map(size)
        radius = L @ M.reshape(9) + r0
        inside = (np.abs((offsets + corner) @ axes.T) < radius).all(axis=1)
        strides = self._stride_ints
        cells = flat_offsets[inside] + (x0 * strides[0] + y0 * strides[1] + z0 * strides[2])
        return cells, block


class VoxelCounters:
    """The per-cell counters N_o and N_f (flat int32 arrays) and the number of samples
    they have absorbed (to detect a state reset that left them behind)."""

    def __init__(self, num_cells: int):
        self.n_o = np.zeros(num_cells, dtype=np.int32)
        self.n_f = np.zeros(num_cells, dtype=np.int32)
        self.samples = 0

    def clear(self) -> None:
        """Back to a map that observed nothing."""
        self.n_o[:] = 0
        self.n_f[:] = 0
        self.samples = 0

    def __deepcopy__(self, memo):
        other = VoxelCounters.__new__(VoxelCounters)
        other.n_o = self.n_o.copy()
        other.n_f = self.n_f.copy()
        other.samples = self.samples
        return other


class VoxelSnapshot:
    """The observed cells of a map at one time, for visualisation.

    Attributes: ``flat`` (M,) cell indices, ``p_W`` (M, 3) cell centres (m), ``p``
    (M,) occupancy estimates (Eq. 5), ``n_o`` and ``n_f`` (M,) counters, and
    ``resolution`` (the cell edge, m).
    """

    def __init__(self, flat=None, p_W=None, p=None, n_o=None, n_f=None, resolution: float = 0.0):
        self.flat = np.empty(0, np.int64) if flat is None else flat
        self.p_W = np.empty((0, 3)) if p_W is None else p_W
        self.p = np.empty(0) if p is None else p
        self.n_o = np.empty(0, np.int32) if n_o is None else n_o
        self.n_f = np.empty(0, np.int32) if n_f is None else n_f
        self.resolution = resolution


class VoxelEntropyMap(LeafSystem):
    """Voxel counters N_o / N_f over the workspace and the entropy reward (Eqs. 5-7).

    Samples its inputs periodically (``sample_period``, at t = 0, dt, 2 dt, ...) and
    marks the cells documented in this module's docstring. The action step is
    ``samples_per_step`` samples long: the sample that starts a step (at a time that
    is a multiple of ``samples_per_step * sample_period``, the action period, where the
    station's commander also steps) first latches the total entropy as the step's
    start value. So after ``AdvanceTo(k * T)`` with T the action period,
    ``information_gain`` is the gain of the samples at k T - T, ..., k T - dt: the gain
    of the step just simulated (DrakeGymEnv's reward), and the step gains of an episode
    sum to ``cumulative_gain``.

    .. pydrake_system::

        name: VoxelEntropyMap
        input_ports:
        - touch
        - p_WC
        - X_WP
        output_ports:
        - information_gain
        - cumulative_gain
        - entropy
        - explored_cells
        - observed_cells
        - voxel_cells

    Input ports:
      touch (2): per pad (left, right), 1 for a touch, 0 for none.
      p_WC (6): per pad, the contact point in the world (m).
      X_WP (abstract list of 2 RigidTransform): per pad, the pad's box pose.
    Output ports:
      information_gain (1): I_t of Eq. 7 over the current action step (nats).
      cumulative_gain (1): entropy drop since the episode start (nats).
      entropy (1): total entropy sum_c H(c) (nats); n ln 2 for a fresh grid.
      explored_cells (1): number of distinct cells with N_o > 0.
      observed_cells (1): number of distinct cells with N_o + N_f > 0.
      voxel_cells (abstract VoxelSnapshot): the observed cells and their p.
    """

    def __init__(
        self,
        grid: VoxelGrid,
        sample_period: float,
        samples_per_step: int,
        pad_size,
        num_pads: int = 2,
    ):
        super().__init__()
        sample_period = checks.period("sample_period", sample_period)
        if int(samples_per_step) != samples_per_step or samples_per_step < 1:
            raise ValueError(f"samples_per_step {samples_per_step!r} must be an integer >= 1")
        pad_size = np.asarray(pad_size, dtype=float)
        if pad_size.shape != (3,) or not np.all(np.isfinite(pad_size)) or np.any(pad_size <= 0):
            raise ValueError(f"pad_size {pad_size.tolist()} must be 3 finite lengths > 0 (m)")
        self.grid = grid
        self.sample_period = sample_period
        self.samples_per_step = int(samples_per_step)
        self.pad_size = pad_size
        self.num_pads = int(num_pads)
        self.initial_entropy = grid.num_cells * LN2
        """Entropy of a fresh grid, n ln 2 (nats)."""

        self._touch = self.DeclareVectorInputPort("touch", self.num_pads)
        self._p_WC = self.DeclareVectorInputPort("p_WC", 3 * self.num_pads)
        self._X_WP = self.DeclareAbstractInputPort("X_WP", AbstractValue.Make([RigidTransform()] * self.num_pads))
        summary0 = np.zeros(_SUMMARY_SIZE)
        summary0[_ENTROPY] = summary0[_ENTROPY_STEP_START] = self.initial_entropy
        self._summary = self.DeclareDiscreteState(summary0)
        self._counters_model = VoxelCounters(grid.num_cells)
        self._counters = self.DeclareAbstractParameter(AbstractValue.Make(self._counters_model))
        self.DeclarePeriodicDiscreteUpdateEvent(sample_period, 0.0, self._sample)

        summary = {self.discrete_state_ticket(self._summary)}
        self.DeclareVectorOutputPort("information_gain", 1, self._calc_gain, summary)
        self.DeclareVectorOutputPort("cumulative_gain", 1, self._calc_cumulative, summary)
        self.DeclareVectorOutputPort("entropy", 1, self._calc_entropy, summary)
        self.DeclareVectorOutputPort("explored_cells", 1, self._calc_explored, summary)
        self.DeclareVectorOutputPort("observed_cells", 1, self._calc_observed, summary)
        self.DeclareAbstractOutputPort(
            "voxel_cells",
            lambda: AbstractValue.Make(VoxelSnapshot(resolution=grid.resolution)),
            self._calc_snapshot,
            summary | {self.all_parameters_ticket()},
        )

    # ---- the update -----------------------------------------------------------------

    def _counters_in(self, context) -> VoxelCounters:
        return context.get_abstract_parameter(self._counters).get_value()

    def _sample(self, context, discrete_state) -> EventStatus:
        x = context.get_discrete_state(self._summary).get_value()
        counters = self._counters_in(context)
        samples = int(x[_SAMPLES])
        if counters.samples != samples:
            if samples == 0:
                counters.clear()  # the state was reset to defaults without the parameters
            else:
                raise RuntimeError(
                    f"VoxelEntropyMap: the context's counters have absorbed {counters.samples} samples but its "
                    f"state says {samples}; reset state and parameters together (SetDefaultContext)"
                )
        touch, p_WC, X_WP = self._read_inputs(context)
        entropy, explored, observed = float(x[_ENTROPY]), int(x[_EXPLORED]), int(x[_OBSERVED])
        index = round(context.get_time() / self.sample_period)
        step_start = entropy if index % self.samples_per_step == 0 else float(x[_ENTROPY_STEP_START])
        n_o, n_f = counters.n_o, counters.n_f
        free = []
        for pad in range(self.num_pads):
            if touch[pad]:
                c = self.grid._cell_of_floats(p_WC[3 * pad : 3 * pad + 3])
                if c < 0:
                    continue
                o, f = int(n_o[c]), int(n_f[c])
                if o == 0:
                    explored += 1
                    if f == 0:
                        observed += 1
                n_o[c] = o + 1
                entropy += _entropy_of(o + 1, f) - _entropy_of(o, f)
            else:
                free.append(pad)
        for pad in free:
            # Each free pad adds 1 to N_f of each cell it overlaps, pad after pad (a cell
            # that both overlap gets 2; the second pass sees the first's counts).
            X = X_WP[pad]
            cells, _ = self.grid._box_cells(X.rotation().matrix(), X.translation(), self.pad_size)
            if not cells.size:
                continue
            o, f = n_o[cells], n_f[cells]
            n_f[cells] = f + 1
            # A cell with N_o = 0 has H = ln 2 if never observed, else 0, and 0 after
            # this free observation: the gain is ln 2 per new cell. Only cells that
            # also hold object counts need Eq. 6 evaluated (few: near surfaces).
            new = int(np.count_nonzero((o + f) == 0))
            observed += new
            entropy -= new * LN2
            mixed = o > 0
            if mixed.any():
                o, f = o[mixed], f[mixed]
                t = o + f
                if t.max() + 1 >= _TABLE.size:
                    _grow_tables(int(t.max()) + 2)
                # H = ln t - (o ln o + f ln f) / t, tabulated (t > 0 here).
                xlx_o = _XLOGX[o]
                h_before = _LOG[t] - (xlx_o + _XLOGX[f]) * _INV[t]
                h_after = _LOG[t + 1] - (xlx_o + _XLOGX[f + 1]) * _INV[t + 1]
                entropy += float(h_after.sum() - h_before.sum())
        counters.samples = samples + 1
        discrete_state.set_value(self._summary, [samples + 1, entropy, step_start, explored, observed])
        return EventStatus.Succeeded()

    def _read_inputs(self, context):
        """(touch flags, p_WC as 3 n floats, X_WP), checked."""
        touch = self._touch.Eval(context).tolist()
        flags = []
        for v in touch:
            if not math.isfinite(v):
                raise ValueError(f"VoxelEntropyMap input touch = {touch} is not finite; valid are 0 and 1")
            flags.append(v > 0.5)
        p_WC = self._p_WC.Eval(context).tolist()
        for pad in range(self.num_pads):
            if flags[pad] and not all(math.isfinite(v) for v in p_WC[3 * pad : 3 * pad + 3]):
                raise ValueError(
                    f"VoxelEntropyMap input p_WC of pad {pad} = {p_WC[3 * pad : 3 * pad + 3]} is not finite while it touches"
                )
        X_WP = self._X_WP.Eval(context)
        if len(X_WP) != self.num_pads:
            raise ValueError(f"VoxelEntropyMap input X_WP has {len(X_WP)} poses; it needs {self.num_pads}")
        for pad in range(self.num_pads):
            # Checked before anything is marked: a bad sample changes nothing.
            if not flags[pad] and not math.isfinite(float(X_WP[pad].GetAsMatrix34().sum())):
                raise ValueError(f"VoxelEntropyMap input X_WP of pad {pad} is not finite: {X_WP[pad]}")
        return flags, p_WC, X_WP

    # ---- outputs --------------------------------------------------------------------

    def _x(self, context) -> np.ndarray:
        return context.get_discrete_state(self._summary).get_value()

    def _calc_gain(self, context, output: BasicVector) -> None:
        x = self._x(context)
        output.SetAtIndex(0, x[_ENTROPY_STEP_START] - x[_ENTROPY])

    def _calc_cumulative(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self.initial_entropy - self._x(context)[_ENTROPY])

    def _calc_entropy(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._x(context)[_ENTROPY])

    def _calc_explored(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._x(context)[_EXPLORED])

    def _calc_observed(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self._x(context)[_OBSERVED])

    def _calc_snapshot(self, context, output) -> None:
        output.set_value(self._snapshot_of(context))

    # ---- accessors ------------------------------------------------------------------

    def counters(self, context) -> tuple[np.ndarray, np.ndarray]:
        """Copies of (N_o, N_f), shaped like the grid (``context``: the root context)."""
        c = self._counters_in(self.GetMyContextFromRoot(context))
        return c.n_o.reshape(self.grid.shape).copy(), c.n_f.reshape(self.grid.shape).copy()

    def probability_grid(self, context) -> np.ndarray:
        """p_c of every cell (Eq. 5; 0.5 where unobserved), shaped like the grid."""
        n_o, n_f = self.counters(context)
        total = n_o + n_f
        return np.where(total > 0, n_o / np.maximum(total, 1), 0.5)

    def snapshot(self, context) -> VoxelSnapshot:
        """The observed cells (N_o + N_f > 0) with their centres and p (``context``:
        the root context)."""
        return self._snapshot_of(self.GetMyContextFromRoot(context))

    def _snapshot_of(self, context) -> VoxelSnapshot:
        c = self._counters_in(context)
        flat = np.flatnonzero((c.n_o + c.n_f) > 0)
        o, f = c.n_o[flat].copy(), c.n_f[flat].copy()
        return VoxelSnapshot(flat, self.grid.cell_centres(flat), o / (o + f), o, f, self.grid.resolution)
