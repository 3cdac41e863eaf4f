"""FalseCompletion: a training-time augmentation that shows SDP a wrong shape belief.

On an unseen object the Hopfield completion can settle on the wrong training object
after the first few touches (``results/table3/README.md``: on the tetrahedron, z' is
the ball's code from 1 to ~20 contact points), and a policy that trusts z' then keeps
doing what finds points on a ball, which finds nothing new there. On the five training
objects that happens too rarely to be learnt from. This wrapper makes it happen: in a
fraction ``probability`` of the episodes, from the first contact point until there are
``until_points`` of them, the z' part of the observation is replaced by the completed
code of another training object (drawn per episode). z, the reward and ``info`` are left
as they are, so the policy is trained to keep finding points while its belief is wrong.

Not in the paper; off unless ``TrainConfig.false_completion_probability`` > 0. Evaluation
and ``PolicySystem`` never wrap the env.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np


def _wrapper_rng(seed: int | None) -> np.random.Generator:
    # A stream of its own: the same seed as the env's, but not the env's numbers.
    return np.random.default_rng(None if seed is None else [seed, 0x5D9])


class FalseCompletion(gym.Wrapper):
    """Args:
    env: a TactileExploreEnv with the "shape" observation (robot state, z, z').
    probability: fraction of episodes with a false z', in [0, 1].
    until_points: the false z' is shown while 1 <= contact points < until_points.
    seed: seed of the wrapper's own draws (which episodes, which wrong object), so
      the env's object draws and sensor noise are the same as without the wrapper.
    """

    def __init__(self, env, probability: float, until_points: int, seed: int | None = None):
        super().__init__(env)
        if not 0.0 <= probability <= 1.0:
            raise ValueError(f"probability = {probability!r} must be in [0, 1]")
        if int(until_points) != until_points or until_points < 2:
            raise ValueError(f"until_points = {until_points!r} must be an integer >= 2")
        exploration = env.unwrapped.exploration
        if exploration.shape_belief is None or exploration.observation_assembler.robot_size == \
                env.observation_space.shape[0]:  # fmt: skip
            raise ValueError("FalseCompletion needs the 'shape' observation (it replaces z')")
        self.probability = float(probability)
        self.until_points = int(until_points)
        latent = exploration.shape_belief.latent_size
        start = exploration.observation_assembler.robot_size + latent
        self._z_completed = slice(start, start + latent)
        memory = exploration.shape_belief.model.memory
        self.codes = {name: code.numpy().astype(float) for name, code in memory.completed_patterns().items()}
        self._rng = _wrapper_rng(seed)
        self.false_object: str | None = None
        """The object whose z' this episode shows (None: the true z' throughout)."""

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._rng = _wrapper_rng(seed)
        observation, info = self.env.reset(seed=seed, options=options)
        self.false_object = None
        if self._rng.random() < self.probability:
            others = [name for name in self.codes if name != info["object"]]
            self.false_object = others[int(self._rng.integers(len(others)))]
        info["false_completion"] = self.false_object
        return self._observe(observation, info), info

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        info["false_completion"] = self.false_object
        return self._observe(observation, info), reward, terminated, truncated, info

    def _observe(self, observation: np.ndarray, info: dict) -> np.ndarray:
        if self.false_object is None or not 1 <= info["contact_points"] < self.until_points:
            return observation
        observation = np.array(observation, copy=True)
        observation[self._z_completed] = self.codes[self.false_object]
        return observation
