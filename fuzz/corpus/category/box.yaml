# Boxes (the paper's YCB boxes): top-down toward the object centre. Among the grasps whose approach is
# within max_approach_deg of -z of the object and whose jaws close within closing_tolerance_deg of the
# thinner horizontal side of the bounding box, the one whose tool point is nearest the vertical axis
# through the top face's centre (ties within tie_m: the higher robust epsilon).
rule: box
max_approach_deg: 15
closing_tolerance_deg: 15
tie_m: 0.001
fallback: ""
