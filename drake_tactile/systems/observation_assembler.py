"""ObservationAssembler: the policy's state vector, as in the paper's Section IV-C/D."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem

LINK_NAMES: tuple[str, ...] = (
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)
"""Arm links whose origins enter the observation (p_WL, 3 values each)."""


class ObservationAssembler(LeafSystem):
    """Concatenates the robot's configuration and, optionally, the shape codes.

    observation = [q (8), v (8), p_WL for the six arm links (18), p_WPadFace for the two
    pads (6), z (n_latent), z_completed (n_latent)]: 40 + 2 n_latent values. The
    shape-independent variant (``latent_size=0``) has no z inputs and 40 values.

    .. pydrake_system::

        name: ObservationAssembler
        input_ports:
        - state
        - body_poses
        - z (optional)
        - z_completed (optional)
        output_ports:
        - observation

    Input ports:
      state: the plant's state [q, v].
      body_poses: the plant's body poses (vector of RigidTransform).
      z, z_completed (latent_size each; only when latent_size > 0).
    Output ports:
      observation.
    """

    def __init__(self, plant, model_instances, pad_bodies, p_BPadFace, latent_size: int = 0):
        super().__init__()
        if latent_size < 0:
            raise ValueError(f"latent_size = {latent_size!r} must be >= 0")
        q_idx, v_idx = [], []
        for m in model_instances:
            for j in plant.GetJointIndices(m):
                joint = plant.get_joint(j)
                q_idx += range(joint.position_start(), joint.position_start() + joint.num_positions())
                v_idx += range(joint.velocity_start(), joint.velocity_start() + joint.num_velocities())
        nq = plant.num_positions()
        self._state_idx = np.array(q_idx + [nq + i for i in v_idx], dtype=int)
        self._link_idx = [int(plant.GetBodyByName(n).index()) for n in LINK_NAMES]
        self._pad_idx = [int(b.index()) for b in pad_bodies]
        self._p_BPadFace = np.asarray(p_BPadFace, dtype=float)
        self._latent_size = int(latent_size)
        sizes = [("q", len(q_idx)), ("v", len(v_idx)), ("p_WL", 3 * len(self._link_idx))]
        sizes += [("p_WPadFace", 3 * len(self._pad_idx))]
        sizes += [("z", self._latent_size), ("z_completed", self._latent_size)] if self._latent_size else []
        ends = np.cumsum([n for _, n in sizes])
        self.layout: dict[str, slice] = {name: slice(int(e - n), int(e)) for (name, n), e in zip(sizes, ends)}
        """The observation's parts by name, in order: q, v, p_WL, p_WPadFace and, with shape
        codes, z and z_completed (the order ``_calc`` concatenates them in)."""
        self.robot_size = int(ends[3])
        self._state = self.DeclareVectorInputPort("state", plant.num_multibody_states())
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        if self._latent_size:
            self._z = self.DeclareVectorInputPort("z", self._latent_size)
            self._z_completed = self.DeclareVectorInputPort("z_completed", self._latent_size)
        self.DeclareVectorOutputPort("observation", int(ends[-1]), self._calc)

    @property
    def latent_size(self) -> int:
        """Size of each of z and z_completed in the observation (0: the robot state alone)."""
        return self._latent_size

    def _calc(self, context, output: BasicVector) -> None:
        x = self._state.Eval(context)
        X_WB = self._poses.Eval(context)
        parts = [x[self._state_idx]]
        parts += [X_WB[i].translation() for i in self._link_idx]
        parts += [X_WB[i] @ self._p_BPadFace for i in self._pad_idx]
        if self._latent_size:
            parts += [self._z.Eval(context), self._z_completed.Eval(context)]
        output.SetFromVector(np.concatenate(parts))
