"""The smallest SAC recipe a training test runs in seconds: ten-step episodes, 16-unit
layers, a 1,000-transition buffer and a checkpoint every 10 steps. A test names only what it
checks, as keyword arguments of ``tiny_config``."""

from drake_tactile.rl.train import TrainConfig

TINY_SAC = dict(
    variant="dr",
    episode_steps=10,
    learning_starts=10,
    batch_size=8,
    net_arch=[16, 16],
    checkpoint_every=10,
    buffer_size=1000,
)


def tiny_config(**changes) -> TrainConfig:
    """A TrainConfig of ``TINY_SAC`` with ``changes`` applied."""
    return TrainConfig(**{**TINY_SAC, **changes})
