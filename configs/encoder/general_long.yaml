# The general encoder's recipe (configs/encoder/general.yaml) trained longer on more
# shapes: all 4,000 shapes of the corpus's training split (general.yaml: 2,000) and 30,000
# steps (general.yaml: 4,700, where its loss was still falling). Everything else is
# general.yaml's. Adopted by its mean Chamfer distance on corpus:val:200 (full clouds):
# docs/general_encoder.md, "A longer training".
#   drake-tactile train-encoder --config configs/encoder/general_long.yaml --out models/encoder/general_long
seed: 0
steps: 30000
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
