algo: sac
variant: sdp
objects: corpus:train
total_steps: 290000
seed: 0
episode_steps: 120
n_envs: 2
learning_rate: 0.0003
buffer_size: 200000
batch_size: 256
learning_starts: 1000
gamma: 0.98
tau: 0.005
gradient_steps: 2
net_arch: [256, 256]
shape_input_scale: 0.1
reward_scale: 0.005
contact_reward: 100.0
init_from: models/policies/dr
checkpoint_every: 2000
encoder: models/encoder/general_long
policy_name: sdp_gen_long
selection:
  objects: corpus:val:20
  every: 10000
  trials: 1
stages: []
