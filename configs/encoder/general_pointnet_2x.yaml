# general_pointnet's recipe (configs/encoder/general_pointnet.yaml) trained twice as long,
# 56,000 steps instead of 28,000, and nothing else changed.
# On 200 of its own training shapes general_pointnet's refined reconstruction is 10.54, on 200
# validation shapes 10.97: it underfits rather than overfits, so more shapes will not help,
# and its loss was still falling when its cosine schedule ended. Rule, fixed before it was
# trained: adopted if its mean Chamfer distance on full clouds of corpus:val:200 is more than
# 0.1 below general_pointnet's 10.965; of the two twice-as-long recipes the lower
# (docs/general_encoder.md, "Twice the training"). Result: 10.22, adopted (the product's
# general encoder, models/encoder/general_pointnet_2x).
#   drake-tactile train-encoder --config configs/encoder/general_pointnet_2x.yaml --out models/encoder/general_pointnet_2x
seed: 0
steps: 56000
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
