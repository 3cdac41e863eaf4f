"""Gymnasium env, SAC training, policies and evaluation.

Importing this package registers ``drake_tactile/TactileExplore-v0`` with Gymnasium.
"""

from drake_tactile.rl.env import ENV_ID, TactileExploreEnv, make_env, register

register()

__all__ = ["ENV_ID", "TactileExploreEnv", "make_env", "register"]
