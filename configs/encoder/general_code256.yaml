# general_long's recipe (configs/encoder/general_long.yaml) with the latent code z 256
# numbers instead of 32, the code size of the TopNet, PCN and FoldingNet baselines (68 ms
# a step against 80, so about 2,050 CPU s).
# Everything else is general_long's. Rule, fixed before it was trained: adopted if its mean
# Chamfer distance on full clouds of corpus:val:200 is below general_long's 17.5 (and,
# should both of this session's recipes pass, the lower of the two is adopted);
# docs/general_encoder.md, "A larger code and finer projections".
#   drake-tactile train-encoder --config configs/encoder/general_code256.yaml --out models/encoder/general_code256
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
latent_dim: 256
