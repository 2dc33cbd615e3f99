# Boxes (the paper's YCB boxes): top-down toward the object centre. Among the grasps whose approach is
# within max_approach_deg of -z of the object and whose jaws close within closing_tolerance_deg of the
# thinner horizontal side of 