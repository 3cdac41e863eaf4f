# general_long's recipe (configs/encoder/general_long.yaml) with TopNet's PointNet on the
# coordinates in place of the paper's local-projection encoder (encoder: pointnet), the one
# part of the architecture that the four single changes before it left as the paper's. At
# 70 ms a step against 63, 28,000 steps keep it within the baselines' 2,411 CPU s. Everything
# else is general_long's. Rule, fixed before it was trained: adopted if its mean Chamfer
# distance on full clouds of corpus:val:200 is below general_long's 17.5
# (docs/general_encoder.md, "A PointNet encoder").
#   drake-tactile train-encoder --config configs/encoder/general_pointnet.yaml --out models/encoder/general_pointnet
# Reconstructions are drawn in each component's principal plane, truncated at 2 standard
# deviations: of eight decodings of the trained weights the lowest Chamfer distance on
# corpus:val:200 in the decoding table, 12.7 against the plain GMM's 14.4 (docs/general_encoder.md, "How the GMM
# is drawn"; drake-tactile encoder-decoding-table, docs/results/general-encoder-pointnet/decoding).
# Reconstructions from z refine the code to its cloud first: 100 Adam steps of lr 0.03 on z
# alone. Of four settings, the lowest Chamfer distance on corpus:val:200 in the refinement
# table, 11.0 against the unrefined 12.7 (docs/general_encoder.md, "Codes refined to the
# cloud"; drake-tactile encoder-refinement-table, docs/results/general-encoder-pointnet/refinement).
seed: 0
steps: 28000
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
