# How this policy was trained: its recipe configs/train/cylinder.yaml (this file is a copy of it;
# tests/test_configs.py checks that the two agree).
variant: single
object: cylinder
seed: 0
contact_reward: 10.0
total_steps: 10000
