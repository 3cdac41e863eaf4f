# general_pointnet's recipe (configs/encoder/general_pointnet.yaml) with a 256-number code z
# (latent_dim, TopNet's code size) instead of 32, and nothing else changed: a 300-step probe
# beside general_pointnet's recipe costs the same CPU per step, so 28,000 steps keep the
# baselines' 2,410.87 CPU s. A 64-component GMM fitted to each cloud directly comes close to
# the sampling floor and a wider decoder did not help, so what is left between the code
# and the Gaussians is how much the code holds. Rule, fixed before it was trained: adopted
# if its mean Chamfer distance on full clouds of corpus:val:200 is more than 0.1 below
# general_pointnet's 10.965 (docs/general_encoder.md, "A 256-number code behind the PointNet").
#   drake-tactile train-encoder --config configs/encoder/general_pointnet_z256.yaml --out models/encoder/general_pointnet_z256
seed: 0
steps: 28000
latent_dim: 256
n_components: 64
train_objects: [box, ball, cylinder, bell, cone]
train_corpus: "corpus:train"
memory_objects: [box, ball, cylinder, bell, cone]
completion_patterns: 256
val_corpus: "corpus:val:50"
min_fraction: 0.125
patch_probability: 0.25
contact_probability: 0.25
chamfer_weight: 0.1
encoder: pointnet
sample_truncation: 2.0
sample_in_plane: true
refine_steps: 100
refine_lr: 0.03
