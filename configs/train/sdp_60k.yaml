# sdp_60k: the committed SDP's recipe (configs/train/sdp.yaml: SAC, one env, one update per
# transition, Eq. 7 plus 10 nats per new contact point, seed 0) stopped at 60,000 steps,
# the five training objects drawn uniformly throughout (no cone stage): the candidate
# default recipe of docs/learner.md, "A cheaper recipe for Table III", and its rule.
#   drake-tactile train-policy --config configs/train/sdp_60k.yaml --out runs/sdp_60k
policy_name: sdp_60k
variant: sdp
seed: 0
contact_reward: 10.0
total_steps: 60000
