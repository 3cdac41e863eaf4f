# sdp_gen_pointnet: recipe 5's sdp_gen_long reading the PointNet-encoder general encoder
# (models/encoder/general_pointnet: Chamfer x1000 on 200 validation shapes 14.5 against
# general_long's 17.5), so that the shape codes the policy reads say more about the shape
# (docs/corpus_policies.md, "Recipe 7"). Its DR twin is recipe 3's dr_gen_touch, which
# reads no shape codes. Differs from sdp_gen_long only in the encoder.
#   drake-tactile train-policy --config configs/train/sdp_gen_pointnet.yaml --out runs/sdp_gen_pointnet
policy_name: sdp_gen_pointnet
variant: sdp
objects: corpus:train
encoder: models/encoder/general_pointnet
init_from: models/policies/dr
algo: sac
seed: 0
reward_scale: 0.005
contact_reward: 100.0
shape_input_scale: 0.1
n_envs: 2
gradient_steps: 2
total_steps: 290000
selection:
  objects: corpus:val:20
  every: 10000
  trials: 1
