# Published masses of YCB objects (kg), keyed by YCB's folder names (the names of the downloads:
# <id>_<name>_berkeley_rgbd.tgz, <id>_<name>_google_16k.tgz). From the YCB object set's table of
# objects (Calli et al., "The YCB Object and Model Set", 2015; ycb-benchmarks.org), here for the 21
# objects of YCB-Video, the set most labs use. datasets/ycb-real gives each object its mass from
# here (the mesh stage records it in mesh.json; sim, validate-labels and evaluate simulate with it).
# An object missing here stops that recipe with a message: add its mass (kg) in the same form.
# The five boxes agree with lib/objects' procedural YCB boxes (objects_test checks it).
002_master_chef_can: 0.414
003_cracker_box: 0.411
004_sugar_box: 0.514
005_tomato_soup_can: 0.349
006_mustard_bottle: 0.603
007_tuna_fish_can: 0.171
008_pudding_box: 0.187
009_gelatin_box: 0.097
010_potted_meat_can: 0.370
011_banana: 0.066
019_pitcher_base: 0.178
021_bleach_cleanser: 1.131
024_bowl: 0.147
025_mug: 0.118
035_power_drill: 0.895
036_wood_block: 0.729
037_scissors: 0.082
040_large_marker: 0.0158
051_large_clamp: 0.125
052_extra_large_clamp: 0.202
061_foam_brick: 0.028
