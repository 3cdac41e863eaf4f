# general_pointnet's recipe (configs/encoder/general_pointnet.yaml) trained four times as
# long, 112,000 steps instead of 28,000, and nothing else changed.
# Twice the steps (general_pointnet_2x) took validation shapes from 10.965 to 10.22 and the
# test split from 11.1 to 10.6; whether another doubling reaches the issue's 10 is open.
# Rule, fixed before it was trained: adopted if its mean Chamfer distance on full clouds of
# corpus:val:200 (refined codes, the weights' decoding) is more than 0.1 below
# general_pointnet_2x's 10.218 (docs/general_encoder.md, "Four times the training").
#   drake-tactile train-encoder --config configs/encoder/general_pointnet_4x.yaml --out models/encoder/general_pointnet_4x --threads 2
seed: 0
steps: 112000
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
