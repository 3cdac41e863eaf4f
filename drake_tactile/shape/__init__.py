"""Shape-Belief Encoder, Hopfield memory, data, metrics and baselines (PyTorch)."""
