# The committed single-object policy models/policies/cylinder: SAC on the cylinder alone (robot
# state only), seed 0, Eq. 7 plus 10 nats per new contact point, 100,000 steps (its learning curve:
# models/policies/cylinder/learning_curve.png); all other settings TrainConfig's defaults.
#   drake-tactile train-policy --config configs/train/cylinder.yaml --out runs/cylinder
variant: single
object: cylinder
seed: 0
contact_reward: 10.0
total_steps: 100000
