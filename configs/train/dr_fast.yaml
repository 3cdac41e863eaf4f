# The faster recipe (issue: time to a trained policy), on the five training objects:
# DR as in configs/train/dr.yaml but sb3-contrib's CrossQ with [256, 256] critics, two
# SubprocVecEnv workers (both cores) and one gradient step per vector step (0.5 updates
# per transition), one stage. Measured against the committed DR by
#   python benchmarks/bench_time_to_policy.py --run runs/dr_fast
# after
#   drake-tactile train-policy --config configs/train/dr_fast.yaml --out runs/dr_fast
variant: dr
algo: crossq
seed: 0
contact_reward: 10.0
n_envs: 2
gradient_steps: 1
total_steps: 60000
