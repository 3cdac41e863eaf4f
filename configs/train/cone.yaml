# The committed single-object policy models/policies/cone: SAC on the cone alone (robot
# state only), seed 0, Eq. 7 plus 10 nats per new contact point, 100,000 steps (its learning curve:
# models/policies/cone/learning_curve.png); all other settings TrainConfig's defaults.
#   drake-tactile train-policy --config configs/train/cone.yaml --out runs/cone
variant: single
object: cone
seed: 0
contact_reward: 10.0
total_steps: 100000
