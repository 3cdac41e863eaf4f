# How this policy was trained: its recipe configs/train/sdp.yaml (this file is a copy of it;
# tests/test_configs.py checks that the two agree).
variant: sdp
seed: 0
contact_reward: 10.0
total_steps: 230000
stages:
  - total_steps: 130000
  - total_steps: 230000
    object_weights: [1.0, 1.0, 1.0, 1.0, 3.0]
