# sdp_gen_warm: the shape-dependent policy on the shape corpus, started from the committed
# five-object DR (models/policies/dr): the general encoder's z and z' follow DR's robot
# state in the observation and start with zero weights, so at its first step it is that
# DR; then 60,000 steps on the corpus as dr_gen_warm, and the checkpoint with the most
# contact points on corpus:val:20 (docs/corpus_policies.md, "Recipe 2").
# Differs from dr_gen_warm only in the shape input.
# train-policy trains it and then chooses the checkpoint (runs/sdp_gen_warm/selection/best):
#   drake-tactile train-policy --config configs/train/sdp_gen_warm.yaml --out runs/sdp_gen_warm
policy_name: sdp_gen_warm
variant: sdp
objects: corpus:train
encoder: models/encoder/general
init_from: models/policies/dr
algo: sac
seed: 0
contact_reward: 10.0
n_envs: 2
gradient_steps: 2
total_steps: 290000
selection:
  objects: corpus:val:20
  every: 10000
  trials: 1
