# dr_gen_touch_120k: recipe 3's dr_gen_touch fine-tuned twice as long on the shape corpus
# (120,000 steps from the committed DR, to 350,000), the DR twin of recipe 9
# (docs/corpus_policies.md, "Recipe 9"). Differs from dr_gen_touch only in total_steps.
#   drake-tactile train-policy --config configs/train/dr_gen_touch_120k.yaml --out runs/dr_gen_touch_120k
policy_name: dr_gen_touch_120k
variant: dr
objects: corpus:train
init_from: models/policies/dr
algo: sac
seed: 0
reward_scale: 0.005
contact_reward: 100.0
n_envs: 2
gradient_steps: 2
total_steps: 350000
selection:
  objects: corpus:val:20
  every: 10000
  trials: 1
