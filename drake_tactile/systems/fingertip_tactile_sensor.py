"""FingertipTactileSensor: per-pad touch flag, contact point, normal and force.

The paper's gripper carries one force-sensitive resistor per finger (Section V-F) and
reports a contact when its force exceeds a threshold. Here each fingertip pad is a
compliant-hydroelastic box; this system reads the plant's ContactResults and, per pad,
finds every contact that involves the pad's geometry:

* a hydroelastic contact (the usual case: pad against a rigid object or the table):
  its contact surface gives the contact point (the surface centroid, weighted by face
  area or by pressure) and the normal (the area-weighted mean face normal, over at
  most ``NORMAL_FACES`` faces spread over the surface), and ``F_Ac_W`` the force;
* a point contact (Drake's fallback, which happens only when both geometries are rigid,
  so not for the default pads, but handled): the midpoint of the two witness points,
  ``nhat_BA_W`` and ``contact_force``.

The normal force is the component of the force on the pad along the normal; the touch
flag is set when it exceeds ``touch_threshold``. Several contacts on one pad (the pad
pressing the object and the table at once) are combined: forces add, the point and
normal are their normal-force-weighted means, the normal force is the sum of theirs.

Optional noise, deterministic given a seed: Gaussian noise on the reported contact
point, missed touches (the flag drops although the force is above the threshold) and
false touches (the flag rises without contact; the point is then the pad's face centre
and the normal faces the pad). The noise is a function of (seed, sample index, pad),
with the sample index ``floor(t / sample_period)``, so every evaluation within one
sensing period reads the same values; the seed is a numeric parameter of the Context
(``set_seed``), so DrakeGymEnv's reset handler can draw a new one per episode.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import QueryObject
from pydrake.math import RigidTransform
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_tactile import checks

CENTROID_WEIGHTINGS = ("area", "pressure")
NORMAL_FACES = 12
"""Most faces of a contact surface whose normals are averaged for the contact normal."""


class TactileReading:
    """One evaluation of the sensor, for ``num_pads`` pads (left, right).

    Attributes (arrays, row per pad): ``touch`` (bool), ``p_WC`` (m), ``n_W`` (unit
    normal of the touched surface, pointing out of it towards the pad; zero without
    contact), ``force`` (normal force magnitude, N), ``in_contact`` (any contact,
    whatever its force), and ``X_WP`` (list of pad poses).
    """

    def __init__(self, num_pads: int = 2):
        self.touch = np.zeros(num_pads, dtype=bool)
        self.in_contact = np.zeros(num_pads, dtype=bool)
        self.p_WC = np.zeros((num_pads, 3))
        self.n_W = np.zeros((num_pads, 3))
        self.force = np.zeros(num_pads)
        self.X_WP = [RigidTransform() for _ in range(num_pads)]


class FingertipTactileSensor(LeafSystem):
    """Touch sensing on the fingertip pads, from the plant's contact results.

    Without contact (or with a contact whose force is below the threshold and no
    touch), p_WC is the centre of the pad's outer face and n_W is zero.

    .. pydrake_system::

        name: FingertipTactileSensor
        input_ports:
        - contact_results
        - query_object
        output_ports:
        - touch
        - p_WC
        - n_W
        - contact_force
        - X_WP

    Input ports:
      contact_results (abstract ContactResults): the plant's contact results.
      query_object (abstract QueryObject): SceneGraph's query object, for the pads'
        poses (the pad frame P is the pad geometry's frame).
    Output ports (pads in the order of ``pad_names``, by default left then right):
      touch (2): 1 where the (noisy) sensor reports a touch, else 0.
      p_WC (6): contact point per pad in the world (m).
      n_W (6): contact normal per pad (unit, out of the touched surface).
      contact_force (2): normal force magnitude per pad (N).
      X_WP (abstract list of 2 RigidTransform): pose of each pad's box frame P.
    """

    def __init__(
        self,
        pad_geometry_ids: dict,
        pad_size,
        *,
        touch_threshold: float = 0.2,
        centroid_weighting: str = "area",
        position_noise: float = 0.0,
        miss_probability: float = 0.0,
        false_touch_probability: float = 0.0,
        seed: int = 0,
        sample_period: float = 0.05,
        pad_names=("left", "right"),
    ):
        super().__init__()
        self.pad_names = tuple(pad_names)
        for name in self.pad_names:
            if name not in pad_geometry_ids:
                raise ValueError(f"pad {name!r} needs a geometry id; given pads {sorted(pad_geometry_ids)}")
        checks.nonnegative("touch_threshold", touch_threshold)
        if centroid_weighting not in CENTROID_WEIGHTINGS:
            raise ValueError(f"centroid_weighting {centroid_weighting!r}; valid are {CENTROID_WEIGHTINGS}")
        checks.nonnegative("position_noise", position_noise)
        for name, value in (
            ("miss_probability", miss_probability),
            ("false_touch_probability", false_touch_probability),
        ):
            checks.nonnegative(name, value)
            if value > 1:
                raise ValueError(f"{name} = {value!r} must be a probability in [0, 1]")
        checks.period("sample_period", sample_period)
        pad_size = np.asarray(pad_size, dtype=float)
        if pad_size.shape != (3,) or not np.all(np.isfinite(pad_size)) or np.any(pad_size <= 0):
            raise ValueError(f"pad_size {pad_size.tolist()} must be 3 finite lengths > 0 (m)")
        self._pad_of_geometry = {pad_geometry_ids[name]: i for i, name in enumerate(self.pad_names)}
        self._pad_ids = [pad_geometry_ids[name] for name in self.pad_names]
        self._p_PFace = np.array([0.0, 0.0, 0.5 * pad_size[2]])
        self.touch_threshold = float(touch_threshold)
        self.centroid_weighting = centroid_weighting
        self.position_noise = float(position_noise)
        self.miss_probability = float(miss_probability)
        self.false_touch_probability = float(false_touch_probability)
        self.sample_period = float(sample_period)
        self._noisy = self.position_noise > 0 or self.miss_probability > 0 or self.false_touch_probability > 0
        n = len(self.pad_names)

        self._contact_results = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._query_object = self.DeclareAbstractInputPort("query_object", AbstractValue.Make(QueryObject()))
        self._seed = self.DeclareNumericParameter(BasicVector([float(seed)]))
        prerequisites = {self.all_input_ports_ticket(), self.all_parameters_ticket()}
        if self._noisy:
            prerequisites.add(self.time_ticket())
        model = AbstractValue.Make(TactileReading(n))
        self._reading = self.DeclareCacheEntry(
            "tactile reading", ValueProducer(allocate=model.Clone, calc=self._calc_reading), prerequisites
        )
        reading = {self._reading.ticket()}
        self.DeclareVectorOutputPort("touch", n, self._out_touch, reading)
        self.DeclareVectorOutputPort("p_WC", 3 * n, self._out_p_WC, reading)
        self.DeclareVectorOutputPort("n_W", 3 * n, self._out_n_W, reading)
        self.DeclareVectorOutputPort("contact_force", n, self._out_force, reading)
        self.DeclareAbstractOutputPort(
            "X_WP", lambda: AbstractValue.Make([RigidTransform()] * n), self._out_X_WP, reading
        )

    # ---- the reading ----------------------------------------------------------------

    def set_seed(self, context, seed: int) -> None:
        """Sets the noise seed in the root ``context`` (an integer in [0, 2^53))."""
        if int(seed) != seed or not 0 <= seed < 2**53:
            raise ValueError(f"seed {seed!r} must be an integer in [0, 2^53)")
        mine = self.GetMyMutableContextFromRoot(context)
        mine.get_mutable_numeric_parameter(self._seed).SetAtIndex(0, float(seed))

    def reading(self, context) -> TactileReading:
        """The reading of this system's ``context``."""
        return self._reading.Eval(context)

    def _calc_reading(self, context, value) -> None:
        r: TactileReading = value.get_mutable_value()
        n = len(self.pad_names)
        query_object = self._query_object.Eval(context)
        for i in range(n):
            # (SceneGraph itself rejects non-finite poses with a RuntimeError.)
            r.X_WP[i] = query_object.GetPoseInWorld(self._pad_ids[i])
        contacts = [[] for _ in range(n)]  # per pad: (p_WC, unit normal, normal force)
        results = self._contact_results.Eval(context)
        pads = self._pad_of_geometry
        for k in range(results.num_hydroelastic_contacts()):
            info = results.hydroelastic_contact_info(k)
            surface = info.contact_surface()
            for pad_id, sign in ((surface.id_M(), 1.0), (surface.id_N(), -1.0)):
                i = pads.get(pad_id)
                if i is None:
                    continue
                # Face normals point out of N into M. The pad is M (sign +1): they point
                # out of the object into the pad, as n_W should; else flip them.
                # F_Ac_W is the force on M.
                p, nrm = self._surface_point_and_normal(surface)
                self._add_contact(contacts[i], i, p, sign * nrm, sign * np.asarray(info.F_Ac_W().translational()))
        for k in range(results.num_point_pair_contacts()):
            info = results.point_pair_contact_info(k)
            pair = info.point_pair()
            for pad_id, sign in ((pair.id_A, 1.0), (pair.id_B, -1.0)):
                i = pads.get(pad_id)
                if i is None:
                    continue
                # nhat_BA_W points out of B into A; contact_force is the force on B.
                p = 0.5 * (np.asarray(pair.p_WCa) + np.asarray(pair.p_WCb))
                f_pad = -sign * np.asarray(info.contact_force())
                self._add_contact(contacts[i], i, p, sign * np.asarray(pair.nhat_BA_W), f_pad)
        for i in range(n):
            if not contacts[i]:
                # No contact: the face centre, no normal, no force, no touch.
                X = r.X_WP[i].GetAsMatrix34()
                r.p_WC[i] = X[:, 3] + X[:, 2] * self._p_PFace[2]
                r.n_W[i] = 0.0
                r.force[i] = 0.0
                r.in_contact[i] = r.touch[i] = False
                continue
            p = np.array([c[0] for c in contacts[i]])
            nrm = np.array([c[1] for c in contacts[i]])
            w = np.array([c[2] for c in contacts[i]])
            force = float(w.sum())
            r.p_WC[i] = (w @ p) / force if force > 0 else p.mean(axis=0)
            n_sum = (w + 1e-12) @ nrm
            n_norm = math.sqrt(float(n_sum @ n_sum))
            r.n_W[i] = n_sum / n_norm if n_norm > 0 else 0.0
            r.force[i] = force
            r.in_contact[i] = True
            r.touch[i] = force > self.touch_threshold
        if self._noisy:
            self._add_noise(context, r)

    def _surface_point_and_normal(self, surface):
        """(contact point, area-weighted mean face normal, unnormalised) of a surface.

        The normal averages at most NORMAL_FACES faces spread evenly over the face
        list (all faces of a smaller surface): per-face queries are Python calls, and
        a fingertip patch is small and nearly flat.
        """
        n_faces = surface.num_faces()
        if n_faces == 0:
            return np.asarray(surface.centroid()), np.zeros(3)
        faces = range(0, n_faces, -(-n_faces // NORMAL_FACES))
        area = np.array([surface.area(f) for f in faces])
        normals = np.array([surface.face_normal(f) for f in faces])
        nrm = area @ normals
        if self.centroid_weighting == "area":
            p = np.asarray(surface.centroid())
        else:
            if surface.is_triangle():
                mesh, field = surface.tri_mesh_W(), surface.tri_e_MN()
            else:
                mesh, field = surface.poly_mesh_W(), surface.poly_e_MN()
            all_area = np.array([surface.area(f) for f in range(n_faces)])
            centroids = np.array([mesh.element_centroid(f) for f in range(n_faces)])
            pressure = np.array([field.EvaluateCartesian(f, centroids[f]) for f in range(n_faces)])
            w = all_area * np.maximum(pressure, 0.0)
            p = (w @ centroids) / w.sum() if w.sum() > 0 else np.asarray(surface.centroid())
        return p, nrm

    def _add_contact(self, pad_contacts: list, i: int, p, nrm, f_pad) -> None:
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(nrm)) and np.all(np.isfinite(f_pad))):
            raise ValueError(
                f"FingertipTactileSensor: non-finite contact data on pad {self.pad_names[i]!r}: point "
                f"{np.asarray(p).tolist()}, normal {np.asarray(nrm).tolist()}, force {np.asarray(f_pad).tolist()}"
            )
        norm = np.linalg.norm(nrm)
        unit = nrm / norm if norm > 0 else np.zeros(3)
        # The pad is pushed out of the surface: its normal force is f_pad along n_W.
        pad_contacts.append((np.asarray(p, dtype=float), unit, max(0.0, float(unit @ f_pad))))

    def _add_noise(self, context, r: TactileReading) -> None:
        seed = int(context.get_numeric_parameter(self._seed).GetAtIndex(0))
        index = int(math.floor(context.get_time() / self.sample_period + 1e-9))
        rng = np.random.default_rng([seed, max(index, 0)])
        n = len(self.pad_names)
        u_miss, u_false = rng.random(n), rng.random(n)
        noise = rng.normal(0.0, 1.0, (n, 3)) * self.position_noise
        for i in range(n):
            if r.touch[i] and u_miss[i] < self.miss_probability:
                r.touch[i] = False
            elif not r.touch[i] and not r.in_contact[i] and u_false[i] < self.false_touch_probability:
                r.touch[i] = True
                r.p_WC[i] = r.X_WP[i] @ self._p_PFace
                r.n_W[i] = -r.X_WP[i].rotation().matrix()[:, 2]
            if r.touch[i]:
                r.p_WC[i] = r.p_WC[i] + noise[i]

    # ---- outputs --------------------------------------------------------------------

    def _out_touch(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._reading.Eval(context).touch.astype(float))

    def _out_p_WC(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._reading.Eval(context).p_WC.reshape(-1))

    def _out_n_W(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._reading.Eval(context).n_W.reshape(-1))

    def _out_force(self, context, output: BasicVector) -> None:
        output.SetFromVector(self._reading.Eval(context).force)

    def _out_X_WP(self, context, output) -> None:
        output.set_value(list(self._reading.Eval(context).X_WP))
