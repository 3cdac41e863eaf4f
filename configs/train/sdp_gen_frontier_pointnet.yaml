# sdp_gen_frontier_pointnet: recipe 6's sdp_gen_frontier (the frontier as the shape input,
# shape_input: frontier, systems/shape_frontier.py) reading the PointNet-encoder general
# encoder (models/encoder/general_pointnet: Chamfer x1000 on the test split 14.7 against
# general_long's 17.9), so that the surface the frontier is taken from lies nearer the true
# one. Its DR twin is recipe 3's dr_gen_touch (docs/corpus_policies.md, "Recipe 8").
# Differs from recipe 6 only in the encoder.
#   drake-tactile train-policy --config configs/train/sdp_gen_frontier_pointnet.yaml --out runs/sdp_gen_frontier_pointnet
policy_name: sdp_gen_frontier_pointnet
variant: sdp
shape_input: frontier
objects: corpus:train
encoder: models/encoder/general_pointnet
init_from: models/policies/dr
algo: sac
seed: 0
reward_scale: 0.005
contact_reward: 100.0
n_envs: 2
gradient_steps: 2
total_steps: 290000
selection:
  objects: corpus:val:20
  every: 10000
  trials: 1
