# sdp_gen_frontier_120k: recipe 6's sdp_gen_frontier (the frontier as the shape input,
# shape_input: frontier, systems/shape_frontier.py, decoded from general_long) fine-tuned
# twice as long on the shape corpus (120,000 steps from the committed DR, to 350,000). Its
# DR twin is dr_gen_touch_120k (docs/corpus_policies.md, "Recipe 9"). Differs from recipe
# 6 only in total_steps, and from dr_gen_touch_120k only in the shape input.
#   drake-tactile train-policy --config configs/train/sdp_gen_frontier_120k.yaml --out runs/sdp_gen_frontier_120k
policy_name: sdp_gen_frontier_120k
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
total_steps: 350000
selection:
  objects: corpus:val:20
  every: 10000
  trials: 1
