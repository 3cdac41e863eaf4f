# general_long's recipe (configs/encoder/general_long.yaml) with each of the 24 local
# projections 32x32 pixels instead of 16x16 (finer input; 106 ms a step against 80, so
# 20,000 steps, about 2,130 CPU s, to stay within the baselines' 2,411 CPU s).
# Everything else is general_long's. Rule, fixed before it was trained: adopted if its mean
# Chamfer distance on full clouds of corpus:val:200 is below general_long's 17.5 (and,
# should both of this session's recipes pass, the lower of the two is adopted);
# docs/general_encoder.md, "A larger code and finer projections".
#   drake-tactile train-encoder --config configs/encoder/general_res32.yaml --out models/encoder/general_res32
seed: 0
steps: 20000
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
resolution: 32
