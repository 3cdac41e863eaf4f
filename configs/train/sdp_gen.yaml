# sdp_gen (models/policies/sdp_gen): the shape-dependent policy trained on the shape
# corpus with the general encoder (observation: robot state, z and z' from its
# completion memory), by the committed learner (SAC, one update per transition) on two envs; a new corpus
# training shape at every reset. Differs from dr_gen only in the shape input.
#   drake-tactile train-policy --config configs/train/sdp_gen.yaml --out runs/sdp_gen
policy_name: sdp_gen
variant: sdp
objects: corpus:train
encoder: models/encoder/general
algo: sac
seed: 0
contact_reward: 10.0
n_envs: 2
gradient_steps: 2
total_steps: 60000
