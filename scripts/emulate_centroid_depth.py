#!/usr/bin/env python3
"""Emulates, without retraining, a GPNet contract whose depth input and translation are relative to the
visible object's depth (issue 13's proposed camera-distance-robust contract), for measuring it:
copies a labels folder, moving every sample's object along the camera's optical axis by -delta so that
its median visible depth becomes the contract's depth `offset` (the training set's mean object depth):
depth pixels - delta, and T_cam_grasp, T_cam_obj, label12 z - delta. `evaluate` on the copy then scores
"network on centroid-relative depth, delta added back to the translation" against the true labels
(the crop already normalises the object's image size, so only the depth values carry the distance).

    emulate_centroid_depth.py LABELS_DIR GPNET_JSON OUT_DIR
"""
import json
import os
import shutil
import sys

import numpy as np
from PIL import Image


def main():
    labels, contract_file, out = sys.argv[1:4]
    contract = json.load(open(contract_file))
    offset = next(i["offset"] for i in contract["inputs"] if i["source"] == "depth")
    if os.path.exists(out):
        shutil.rmtree(out)
    shutil.copytree(labels, out)
    lines = []
    for line in open(os.path.join(labels, "manifest.jsonl")):
        s = json.loads(line)
        path = os.path.join(out, s["depth"])
        depth = np.array(Image.open(path)).astype(np.int64)
        mask = np.array(Image.open(os.path.join(out, s["mask"]))) >= 128
        valid = mask & (depth > 0)
        scale = s["depth_scale"]
        delta_units = int(round(np.median(depth[valid]) - offset / scale))
        delta = delta_units * scale
        depth[valid] -= delta_units
        Image.fromarray(np.clip(depth, 0, 65535).astype(np.uint16)).save(path)
        for key in ("T_cam_grasp", "T_cam_obj"):
            s[key][2][3] -= delta
        s["label12"][2] -= delta
        lines.append(json.dumps(s))
    with open(os.path.join(out, "manifest.jsonl"), "w") as f:
        f.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
