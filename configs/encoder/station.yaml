# The committed station encoder (models/encoder/station, the one SDP observes): EncoderConfig's
# defaults, trained on the five station training objects (box, ball, cylinder, bell, cone),
# inputs random subsets (1/8..1) and, a quarter of the time, connected surface patches;
# the memory holds the same five objects.
#   drake-tactile train-encoder --config configs/encoder/station.yaml --out models/encoder/station
seed: 0
steps: 1800
train_objects: [box, ball, cylinder, bell, cone]
memory_objects: [box, ball, cylinder, bell, cone]
min_fraction: 0.125
patch_probability: 0.25
