# sdp_gen_touch: recipe 2's sdp_gen_warm (the committed five-object DR with the general
# encoder's z and z' appended at zero weights, trained on for 60,000 steps on the shape
# corpus, 2 envs, the checkpoint chosen on corpus:val:20) with the reward weighted
# towards touching: reward_scale 0.005 and 100 nats per new contact point, so that in
# SAC's units a contact point pays what it paid before (0.5) and Eq. 7 pays a tenth
# (docs/corpus_policies.md, "Recipe 3"). Differs from dr_gen_touch only in the shape
# input, and from sdp_gen_warm only in the reward.
#   drake-tactile train-policy --config configs/train/sdp_gen_touch.yaml --out runs/sdp_gen_touch
policy_name: sdp_gen_touch
variant: sdp
objects: corpus:train
encoder: models/encoder/general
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
