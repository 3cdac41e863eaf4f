# models/encoder/full_only, the ablation of the Fig. 7 analogue: trained on full clouds
# only (no random subsets, no patches), as the paper's encoder presumably was.
#   drake-tactile train-encoder --config configs/encoder/full_only.yaml --out models/encoder/full_only
seed: 0
min_fraction: 1.0
patch_probability: 0.0
