# Time-to-policy candidate (docs/learner.md, "Time to a policy"): configs/train/dr_fast.yaml
# (CrossQ with [256, 256] critics, two SubprocVecEnv workers) at the committed recipe's
# update-to-data ratio: two gradient steps per vector step (1 update per transition), one
# stage of 20,000 steps (the committed DR reached its final level at 15,600). Measured by
#   python benchmarks/bench_time_to_policy.py --run runs/dr_crossq_utd1
# after
#   drake-tactile train-policy --config configs/train/dr_crossq_utd1.yaml --out runs/dr_crossq_utd1
variant: dr
algo: crossq
seed: 0
contact_reward: 10.0
n_envs: 2
gradient_steps: 2
total_steps: 20000
