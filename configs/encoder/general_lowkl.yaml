# general_long's recipe (configs/encoder/general_long.yaml) with the KL weight 100x lower
# (1e-5 instead of the default 1e-3): general_long's KL fell from about 75 to 57 nats while
# its likelihood still rose, so the KL term may be what limits how much z says about the
# shape. Everything else is general_long's. Rule, fixed before it was trained: adopted if
# its mean Chamfer distance on full clouds of corpus:val:200 is below general_long's 17.5
# (docs/general_encoder.md, "A lower KL weight").
#   drake-tactile train-encoder --config configs/encoder/general_lowkl.yaml --out models/encoder/general_lowkl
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
kl_weight: 1.0e-5
