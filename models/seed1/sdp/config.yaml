# How this policy was trained: its recipe configs/train/sdp.yaml with seed 1
# (drake-tactile train-policy --config configs/train/sdp.yaml --seed 1; tests/test_configs.py checks it).
variant: sdp
seed: 1
contact_reward: 10.0
total_steps: 230000
stages:
  - total_steps: 130000
  - total_steps: 230000
    object_weights: [1.0, 1.0, 1.0, 1.0, 3.0]
