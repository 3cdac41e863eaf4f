# The general encoder's longer recipe (configs/encoder/general_long.yaml) with TopNet's
# tree decoder in place of the paper's GMM decoder: z -> 1,024 points, trained like the
# point-set baselines by the Chamfer distance to 512 samples of the whole shape (plus the
# same KL term). Same encoder, data, input distribution and memories; it trains for
# general_long's own CPU seconds (2410.87), the budget its baselines had.
# Rule, fixed before it was trained: adopted if its mean Chamfer distance on full clouds
# of corpus:val:200 is below general_long's 17.5 (docs/general_encoder.md, "A point-set
# decoder").
#   drake-tactile train-encoder --config configs/encoder/general_tree.yaml --out models/encoder/general_tree
seed: 0
decoder: tree
cpu_seconds: 2410.87
train_objects: [box, ball, cylinder, bell, cone]
train_corpus: "corpus:train"
memory_objects: [box, ball, cylinder, bell, cone]
completion_patterns: 256
val_corpus: "corpus:val:50"
min_fraction: 0.125
patch_probability: 0.25
contact_probability: 0.25
chamfer_weight: 0.0
