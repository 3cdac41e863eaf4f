# sdp_gen_frontier: recipe 5's sdp_gen_long with the frontier as its shape input instead of
# the codes z and z' (shape_input: frontier, systems/shape_frontier.py): where the surface
# decoded from z' is still unexplored, seen from the hand, four numbers that mean the same
# on any shape. The codes' scale (shape_input_scale 0.1) goes with the codes: the frontier
# is in metres, as the robot state's positions are. Its DR twin is recipe 3's dr_gen_touch
# (docs/corpus_policies.md, "Recipe 6").
#   drake-tactile train-policy --config configs/train/sdp_gen_frontier.yaml --out runs/sdp_gen_frontier
policy_name: sdp_gen_frontier
variant: sdp
shape_input: frontier
objects: corpus:train
encoder: models/encoder/general_long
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
