# The general encoder (models/encoder/general): the station encoder's architecture trained
# on 2,000 shapes of the procedural corpus (19 families, drake_tactile.shapes) and the five
# station training objects, with touch-like inputs a quarter of the time and a Chamfer term
# that keeps GMM samples on the surface; z' comes from a completion memory of 256 k-means
# centres of the training shapes' codes (beta chosen on 50 validation shapes), the belief
# stays over the five training objects (Fig. 11). 64 GMM components at 4,700 steps replaced
# 32 at 6,000 (similar CPU time) by their Chamfer distance on validation shapes 100-199
# (21.9 against 25.5); docs/general_encoder.md gives both on the test split.
#   drake-tactile train-encoder --config configs/encoder/general.yaml --out models/encoder/general
seed: 0
steps: 4700
n_components: 64
train_objects: [box, ball, cylinder, bell, cone]
train_corpus: "corpus:train:2000"
memory_objects: [box, ball, cylinder, bell, cone]
completion_patterns: 256
val_corpus: "corpus:val:50"
min_fraction: 0.125
patch_probability: 0.25
contact_probability: 0.25
chamfer_weight: 0.1
