# The adopted PointNet-encoder recipe (configs/encoder/general_pointnet.yaml) without the KL
# term (kl_weight: 0), so that z is as good as deterministic, as TopNet's code is: nothing
# holds log sigma_z^2 up, and the reparameterised sample is mu_z plus noise the encoder is
# free to shrink to its floor. Everything else is general_pointnet's (28,000 steps).
# Rule, fixed before it was trained: adopted if its mean Chamfer distance on full clouds of
# corpus:val:200 is below general_pointnet's 14.5 (docs/general_encoder.md, "A code without
# the KL term behind the PointNet").
#   drake-tactile train-encoder --config configs/encoder/general_pointnet_nokl.yaml --out models/encoder/general_pointnet_nokl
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
kl_weight: 0.0
