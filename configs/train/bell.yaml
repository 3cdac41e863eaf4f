# The committed single-object policy models/policies/bell: SAC on the bell alone (robot
# state only), seed 0, Eq. 7 plus 10 nats per new contact point, 10,000 steps; all other
# settings TrainConfig's defaults.
#   drake-tactile train-policy --config configs/train/bell.yaml --out runs/bell
variant: single
object: bell
seed: 0
contact_reward: 10.0
total_steps: 10000
