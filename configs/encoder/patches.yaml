# Station encoder that also sees connected surface patches (touch-like partial clouds)
# in a quarter of its training inputs.
patch_probability: 0.25
