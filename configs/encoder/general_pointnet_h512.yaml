# general_pointnet's recipe (configs/encoder/general_pointnet.yaml) with a wider GMM decoder,
# two hidden layers of 512 units instead of 256 (decoder_hidden), and nothing else changed but
# the steps, which keep it within the baselines' 2,411 CPU s (between the 256-unit decoder's and the 1024-unit one's, 6% more).
# A 64-component GMM fitted to each test cloud directly comes close to the sampling floor,
# so the way from z to the Gaussians, not the GMM, is what holds the reconstruction back.
# Rule, fixed before it was trained: adopted if its mean Chamfer distance on full clouds of
# corpus:val:200 is more than 0.1 below general_pointnet's in the same run; of the two
# widths the lower (docs/general_encoder.md, "A wider decoder").
#   drake-tactile train-encoder --config configs/encoder/general_pointnet_h512.yaml --out models/encoder/general_pointnet_h512
seed: 0
steps: 27000
decoder_hidden: 512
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
