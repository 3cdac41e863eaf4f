# dr_gen (models/policies/dr_gen): the robot-state-only policy trained on the shape
# corpus, by the committed learner (SAC, one update per transition) on two envs; a new corpus training
# shape at every reset. Differs from sdp_gen only in the shape input.
#   drake-tactile train-policy --config configs/train/dr_gen.yaml --out runs/dr_gen
policy_name: dr_gen
variant: dr
objects: corpus:train
algo: sac
seed: 0
contact_reward: 10.0
n_envs: 2
gradient_steps: 2
total_steps: 60000
