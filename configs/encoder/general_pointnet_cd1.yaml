# general_pointnet's recipe (configs/encoder/general_pointnet.yaml) with the Chamfer term
# weighted 1.0 instead of 0.1 and nothing else changed: the likelihood alone lets components'
# tails leave the surface, and the Chamfer distance of the reconstruction is what the tables
# score; at 0.1 the term and the likelihood are of about equal size, at 1.0 the term rules,
# as the point-set baselines' Chamfer loss does. Same 28,000 steps (the term is computed at
# either weight, so a step costs the same). Rule, fixed before it was trained: adopted if its
# mean Chamfer distance on full clouds of corpus:val:200, drawn with the decoding it shares
# with general_pointnet, is below general_pointnet's 12.755 (its val/corpus_table.json; docs/general_encoder.md,
# "A heavier Chamfer term").
#   drake-tactile train-encoder --config configs/encoder/general_pointnet_cd1.yaml --out models/encoder/general_pointnet_cd1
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
chamfer_weight: 1.0
encoder: pointnet
sample_truncation: 2.0
sample_in_plane: true
