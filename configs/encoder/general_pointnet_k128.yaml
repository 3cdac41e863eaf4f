# general_pointnet's recipe (configs/encoder/general_pointnet.yaml) with 128 GMM components
# instead of 64, and nothing else changed but the step count: a mixture of more, smaller
# Gaussians lies closer to the surface, whose spread off it the Chamfer distance counts
# (on the first recipe 64 components against 32 gave 21.9 against 25.5). At about
# 143 ms a step (measured beside the other component count), 16000 steps keep it within
# the baselines' 2,411 CPU s. Rule, fixed before it was trained: adopted if its mean Chamfer
# distance on full clouds of corpus:val:200 is below general_pointnet's 14.5, and of the
# 128- and 256-component recipes the lower if both are (docs/general_encoder.md,
# "More GMM components behind the PointNet").
#   drake-tactile train-encoder --config configs/encoder/general_pointnet_k128.yaml --out models/encoder/general_pointnet_k128
seed: 0
steps: 16000
n_components: 128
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
