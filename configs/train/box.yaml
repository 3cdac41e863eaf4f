# The committed single-object policy models/policies/box: SAC on the box alone (robot
# state only), seed 0, Eq. 7 plus 10 nats per new contact point, 100,000 steps (its learning curve:
# models/policies/box/learning_curve.png); all other settings TrainConfig's defaults.
#   drake-tactile train-policy --config configs/train/box.yaml --out runs/box
variant: single
object: box
seed: 0
contact_reward: 10.0
total_steps: 100000
