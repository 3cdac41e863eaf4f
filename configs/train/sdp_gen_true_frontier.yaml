# sdp_gen_true_frontier: recipe 6's sdp_gen_frontier with the frontier on the object's true
# surface instead of the one decoded from z' (shape_input: true_frontier,
# systems/shape_frontier.py): what the frontier gives a policy when the encoder is perfect.
# A diagnostic, not a candidate sdp_gen: it reads the true shape, which a robot does not
# have. Fine-tuned 60,000 steps from the committed DR on the shape corpus; its DR twin is
# recipe 3's dr_gen_touch (docs/corpus_policies.md, "Recipe 10"). The encoder is kept for
# the belief that training and evaluation report, as every SDP's.
#   drake-tactile train-policy --config configs/train/sdp_gen_true_frontier.yaml --out runs/sdp_gen_true_frontier
policy_name: sdp_gen_true_frontier
variant: sdp
shape_input: true_frontier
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
