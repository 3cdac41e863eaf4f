# The adopted PointNet-encoder recipe (configs/encoder/general_pointnet.yaml) with TopNet's
# tree decoder in place of the paper's GMM decoder: z -> 1,024 points, trained like the
# point-set baselines by the Chamfer distance to 512 samples of the whole shape (plus the
# same KL term). Same PointNet encoder, 32-number z, data, input distribution and memories;
# it trains for the baselines' own CPU seconds (2410.87) instead of a step count.
# Rule, fixed before it was trained: adopted if its mean Chamfer distance on full clouds of
# corpus:val:200 is below general_pointnet's 14.5 (docs/general_encoder.md, "A point-set
# decoder behind the PointNet").
#   drake-tactile train-encoder --config configs/encoder/general_pointnet_tree.yaml --out models/encoder/general_pointnet_tree
seed: 0
encoder: pointnet
decoder: tree
cpu_seconds: 2410.87
n_components: 64
train_objects: [box, ball, cylinder, bell, cone]
train_corpus: "corpus:train"
memory_objects: [box, ball, cylinder, bell, cone]
completion_patterns: 256
val_corpus: "corpus:val:50"
min_fraction: 0.125
patch_probability: 0.25
contact_probability: 0.25
chamfer_weight: 0.0
