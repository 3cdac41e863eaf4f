# Ablation for the Fig. 7 analogue: trained on full clouds only (no random subsets,
# no patches), as the paper's encoder presumably was.
min_fraction: 1.0
patch_probability: 0.0
