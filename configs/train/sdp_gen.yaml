# sdp_gen (models/policies/sdp_gen): the shape-dependent policy trained on the shape
# corpus with the general encoder (observation: robot state, z and z' from its
# completion memory), by the faster recipe of configs/train/dr_fast.yaml; a new corpus
# training shape at every reset. Differs from dr_gen only in the shape input.
#   drake-tactile train-policy --config configs/train/sdp_gen.yaml --out runs/sdp_gen
variant: sdp
objects: corpus:train
encoder: models/encoder/general
algo: crossq
seed: 0
contact_reward: 10.0
n_envs: 2
gradient_steps: 1
total_steps: 60000
