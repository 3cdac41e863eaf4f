# The committed DR (models/policies/dr): domain-randomised SAC policy (robot state only),
# seed 0, Eq. 7 plus 10 nats per new contact point; all other settings TrainConfig's
# defaults. The same recipe as SDP's but for the shape input and stage 1's length.
#   drake-tactile train-policy --config configs/train/dr.yaml --out runs/dr
variant: dr
seed: 0
contact_reward: 10.0
total_steps: 230000
stages:
  # stage 1: the five training objects drawn uniformly
  - total_steps: 100000
  # stage 2: from stage 1's end (model and replay buffer), the cone drawn 3x as often
  # (weights in TRAINING_OBJECTS order: box, ball, cylinder, bell, cone)
  - total_steps: 230000
    object_weights: [1.0, 1.0, 1.0, 1.0, 3.0]
