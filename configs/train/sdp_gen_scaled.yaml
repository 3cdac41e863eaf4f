# sdp_gen_scaled: recipe 3's sdp_gen_touch with the shape codes z, z' multiplied by 0.1
# inside SAC's actor and critics (drake_tactile.rl.input_scale), so that their weights,
# zero at the start from the committed DR, change the networks' features about as slowly
# as the robot state's do (docs/corpus_policies.md, "Recipe 4"). Its DR twin is recipe
# 3's dr_gen_touch, which has no shape input and so no factor. Differs from sdp_gen_touch
# only in shape_input_scale.
#   drake-tactile train-policy --config configs/train/sdp_gen_scaled.yaml --out runs/sdp_gen_scaled
policy_name: sdp_gen_scaled
variant: sdp
objects: corpus:train
encoder: models/encoder/general
init_from: models/policies/dr
algo: sac
seed: 0
reward_scale: 0.005
contact_reward: 100.0
shape_input_scale: 0.1
n_envs: 2
gradient_steps: 2
total_steps: 290000
selection:
  objects: corpus:val:20
  every: 10000
  trials: 1
