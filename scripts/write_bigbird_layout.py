#!/usr/bin/env python3
"""Writes a BigBIRD / YCB berkeley_rgbd object folder from two graspforge renders of one turntable:
one with the depth cameras (depth/, truth masks unused) and one with the RGB cameras (rgb/,
truth/mask/), camera k of each being sensor NP<sensors[k]>. For the importer's tests: the layout of
../shared/EXTERNAL_FORMATS.md (calibration.h5, NP<i>_<a>.h5 'depth' uint16 (480, 640), NP<i>_<a>.jpg,
masks/NP<i>_<a>_mask.pbm with the object black, poses/NP5_<a>_pose.h5, poses/turntable.h5), arrays
row-major float64, H_A_from_B mapping B into A, the reference camera NP5's RGB camera, and the pose
files' "table" frame the board: T_board_obj (--board x y yaw_deg) from the render's object frame.
"""
import argparse
import json
import math
import os

import h5py
import numpy as np
from PIL import Image


def rigid(m):
    return np.array(m, dtype=np.float64)


def rot_z(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--depth-capture", required=True)
    ap.add_argument("--rgb-capture", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--sensors", default="1,5", help="NP numbers of the renders' cameras, in order")
    ap.add_argument("--depth-scales", default="0.97,1.03", help="NPi_ir_depth_scale per sensor")
    ap.add_argument("--board", default="0.03,-0.02,20", help="T_board_obj: x, y (m), yaw (deg)")
    a = ap.parse_args()

    dcap = json.load(open(os.path.join(a.depth_capture, "capture.json")))
    rcap = json.load(open(os.path.join(a.rgb_capture, "capture.json")))
    sensors = [int(s) for s in a.sensors.split(",")]
    scales = [float(s) for s in a.depth_scales.split(",")]
    bx, by, byaw = [float(v) for v in a.board.split(",")]
    T_board_obj = rot_z(byaw)
    T_board_obj[:2, 3] = [bx, by]
    T_table_obj = rigid(dcap.get("T_table_obj", np.eye(4).tolist()))
    assert 5 in sensors, "NP5 is the reference camera"
    dcams = {c["id"]: c for c in dcap["cameras"]}
    rcams = {c["id"]: c for c in rcap["cameras"]}
    ids = [c["id"] for c in dcap["cameras"]]
    T_table_ref = rigid(rcams[ids[sensors.index(5)]]["T_table_cam"])
    os.makedirs(os.path.join(a.out, "masks"), exist_ok=True)
    os.makedirs(os.path.join(a.out, "poses"), exist_ok=True)

    with h5py.File(os.path.join(a.out, "calibration.h5"), "w") as f:
        for k, cid in enumerate(ids):
            i = sensors[k]
            dc, rc = dcams[cid], rcams[cid]
            Kd = np.array([[dc["fx"], 0, dc["cx"]], [0, dc["fy"], dc["cy"]], [0, 0, 1]], dtype=np.float64)
            Kr = np.array([[rc["fx"], 0, rc["cx"]], [0, rc["fy"], rc["cy"]], [0, 0, 1]], dtype=np.float64)
            f["NP%d_rgb_K" % i] = Kr
            f["NP%d_rgb_d" % i] = np.zeros(5)
            f["NP%d_depth_K" % i] = Kd
            f["NP%d_ir_K" % i] = Kd
            f["NP%d_ir_depth_scale" % i] = np.array([scales[k]], dtype=np.float64)
            f["H_NP%d_from_NP5" % i] = np.linalg.inv(rigid(rc["T_table_cam"])) @ T_table_ref
            f["H_NP%d_ir_from_NP5" % i] = np.linalg.inv(rigid(dc["T_table_cam"])) @ T_table_ref

    rgb_frames = {(fr["camera"], fr["turntable_deg"]): fr for fr in rcap["frames"]}
    masks = {os.path.basename(m)[:-4]: m for m in rcap["truth"]["masks"]}
    angles = set()
    for fr in dcap["frames"]:
        k = ids.index(fr["camera"])
        i, deg = sensors[k], fr["turntable_deg"]
        angle = int(round(deg))
        angles.add(angle)
        name = "NP%d_%d" % (i, angle)
        mm = np.array(Image.open(os.path.join(a.depth_capture, fr["depth"])), dtype=np.float64)
        z = mm * dcap.get("depth_scale", 0.001)
        raw = np.where(z > 0, np.round(z / (scales[k] * 1e-4)), 0).astype(np.uint16)
        assert raw.shape == (480, 640), raw.shape
        with h5py.File(os.path.join(a.out, name + ".h5"), "w") as f:
            f["depth"] = raw
        rf = rgb_frames[(fr["camera"], deg)]
        Image.open(os.path.join(a.rgb_capture, rf["rgb"])).convert("RGB").save(
            os.path.join(a.out, name + ".jpg"), quality=95)
        stem = os.path.basename(rf["rgb"])[:-4]
        m = np.array(Image.open(os.path.join(a.rgb_capture, masks[stem])))
        Image.fromarray(np.where(m > 127, 0, 255).astype(np.uint8)).convert("1").save(
            os.path.join(a.out, "masks", name + "_mask.pbm"))
    for angle in sorted(angles):
        T_ref_obj = np.linalg.inv(T_table_ref) @ rot_z(angle) @ T_table_obj
        with h5py.File(os.path.join(a.out, "poses", "NP5_%d_pose.h5" % angle), "w") as f:
            f["H_table_from_reference_camera"] = T_board_obj @ np.linalg.inv(T_ref_obj)
            f["board_frame_offset"] = np.zeros(3)
    with h5py.File(os.path.join(a.out, "poses", "turntable.h5"), "w") as f:
        f["center"] = np.zeros(3)  # its frame is undocumented; the importer does not read it
        f["normal"] = np.array([0.0, 0.0, 1.0])
    print(json.dumps({"frames": len(dcap["frames"]), "angles": sorted(angles), "sensors": sensors,
                      "T_board_obj": T_board_obj.tolist()}))


if __name__ == "__main__":
    main()
