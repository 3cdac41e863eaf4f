# The committed single-object policy models/policies/bell: SAC on the bell alone (robot
# state only), seed 0, Eq. 7 plus 10 nats per new contact point, 120,000 steps: its run collapsed at 97,768
# steps and had recovered by 102,000, so it trained on to 120,000, as fixed before (docs/REPORT.md,
# deviations; its learning curve: models/policies/bell/learning_curve.png); all other settings
# TrainConfig's defaults.
#   drake-tactile train-policy --config configs/train/bell.yaml --out runs/bell
variant: single
object: bell
seed: 0
contact_reward: 10.0
total_steps: 120000
