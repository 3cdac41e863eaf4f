# dr_gen_warm: the committed five-object DR (models/policies/dr, 230,000 steps) trained on
# for 60,000 more steps on the shape corpus, a new corpus training shape at every reset,
# by SAC with one update per transition on two envs; it starts from DR's actor, critics
# and entropy coefficient, with an empty replay buffer. Its policy is then the checkpoint
# with the most contact points on corpus:val:20 (docs/corpus_policies.md, "Recipe 2").
# Differs from sdp_gen_warm only in the shape input.
# train-policy trains it and then chooses the checkpoint (runs/dr_gen_warm/selection/best):
#   drake-tactile train-policy --config configs/train/dr_gen_warm.yaml --out runs/dr_gen_warm
policy_name: dr_gen_warm
variant: dr
objects: corpus:train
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
