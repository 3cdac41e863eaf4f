# The committed single-object policy models/policies/ball: SAC on the ball alone (robot
# state only), seed 0, Eq. 7 plus 10 nats per new contact point, 100,000 steps (its learning curve:
# models/policies/ball/learning_curve.png); all other settings TrainConfig's defaults.
#   drake-tactile train-policy --config configs/train/ball.yaml --out runs/ball
variant: single
object: ball
seed: 0
contact_reward: 10.0
total_steps: 100000
