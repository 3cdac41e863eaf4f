variant: dr
total_steps: 230000
seed: 1
episode_steps: 120
n_envs: 1
learning_rate: 0.0003
buffer_size: 200000
batch_size: 256
learning_starts: 1000
gamma: 0.98
tau: 0.005
gradient_steps: 1
net_arch: [256, 256]
reward_scale: 0.05
contact_reward: 10.0
object_weights: [1.0, 1.0, 1.0, 1.0, 3.0]
init_from: runs/seed1_same/base_dr
false_completion_probability: 0.0
false_completion_points: 30
checkpoint_every: 2000
