# Station encoder that also sees sparse contact-like clouds (1..32 touches of up to 8
# points within 1 cm) in a quarter of its training inputs, besides patches and subsets.
patch_probability: 0.25
contact_probability: 0.25
