# Time-to-policy candidate (docs/learner.md, "Time to a policy"): DR as in
# configs/train/dr.yaml (SAC, [256, 256], seed 0, 10 nats per new contact point) on the
# five training objects drawn uniformly, with two SubprocVecEnv workers (both cores) and
# one gradient step per vector step (0.5 updates per transition), one stage of 20,000
# steps (the committed DR reached its final level at 15,600). Measured by
#   python benchmarks/bench_time_to_policy.py --run runs/dr_sac_2envs
# after
#   drake-tactile train-policy --config configs/train/dr_sac_2envs.yaml --out runs/dr_sac_2envs
variant: dr
algo: sac
seed: 0
contact_reward: 10.0
n_envs: 2
gradient_steps: 1
total_steps: 20000
