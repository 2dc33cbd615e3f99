# The five YCB boxes of the paper, published sizes (x thinnest, y, z height as it stands) and masses.
- {name: cracker, family: ycb_box, category: box}
- {name: sugar, family: ycb_box, category: box}
- {name: pudding, family: ycb_box, category: box}
- {name: gelatin, family: ycb_box, category: box}
- {name: potted_meat, family: ycb_box, category: box}
