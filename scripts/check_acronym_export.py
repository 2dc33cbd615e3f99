#!/usr/bin/env python3
"""Reads an ACRONYM grasp file the way ACRONYM's own tools do (h5py; acronym_tools.load_grasps and
load_mesh) and checks it against the graspforge grasps.json and sim.json it was exported from.

Independent of the C++ exporter: the frame conversion is written here from docs/formats.md
("ACRONYM export"): T_mesh_acronym = T_mesh_obj @ T_obj_grasp @ T_grasp_acronym, with
T_grasp_acronym's columns (+y, -x, +z) of our tool frame and its origin base_offset behind the pads.

Prints one JSON line (max transform error, flags compared, keys) and exits 0 when the file matches
within --tol, 1 when it does not.
"""
import argparse
import json
import sys

import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("h5")
    ap.add_argument("--grasps", required=True)
    ap.add_argument("--sim", required=True)
    ap.add_argument("--base-offset", type=float, required=True)
    ap.add_argument("--up", default="z", choices=["z", "y"])
    ap.add_argument("--tol", type=float, default=1e-9)
    a = ap.parse_args()

    problems = []
    with h5py.File(a.h5, "r") as f:
        # As acronym_tools.load_grasps reads them.
        T = np.array(f["grasps/transforms"])
        success = np.array(f["grasps/qualities/flex/object_in_gripper"])
        if f["grasps/transforms"].dtype != np.float64:
            problems.append("grasps/transforms dtype %s" % f["grasps/transforms"].dtype)
        if f["grasps/qualities/flex/object_in_gripper"].dtype != np.int64:
            problems.append("object_in_gripper dtype %s" % f["grasps/qualities/flex/object_in_gripper"].dtype)
        # As acronym_tools.load_mesh reads them.
        mesh_file = f["object/file"][()].decode("utf-8")
        scale = float(f["object/scale"][()])
        for key, shape in [("object/mass", ()), ("object/density", ()), ("object/friction", ()),
                           ("object/volume", ()), ("object/com", (3,)), ("object/inertia", (3, 3)),
                           ("gripper/configuration", (1,))]:
            if f[key].shape != shape or f[key].dtype != np.float64:
                problems.append("%s: shape %s dtype %s" % (key, f[key].shape, f[key].dtype))
        gripper_type = f["gripper/type"][()].decode("utf-8")
        mass = float(f["object/mass"][()])

    grasps = json.load(open(a.grasps))["grasps"]
    sim = json.load(open(a.sim))
    n = len(grasps)
    if T.shape != (n, 4, 4):
        problems.append("grasps/transforms shape %s, expected %s" % (T.shape, (n, 4, 4)))
    T_grasp_acronym = np.array([[0.0, -1.0, 0.0, 0.0],
                                [1.0, 0.0, 0.0, 0.0],
                                [0.0, 0.0, 1.0, -a.base_offset],
                                [0.0, 0.0, 0.0, 1.0]])
    T_mesh_obj = np.eye(4)
    if a.up == "y":  # graspforge turned the file +90 deg about x; undo it
        T_mesh_obj[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
    max_err = 0.0
    if T.shape == (n, 4, 4):
        for i, g in enumerate(grasps):
            expected = T_mesh_obj @ np.array(g["T_obj_grasp"], dtype=np.float64) @ T_grasp_acronym
            max_err = max(max_err, float(np.abs(T[i] - expected).max()))
    if not max_err <= a.tol:
        problems.append("transforms differ by %.3g" % max_err)
    flags = np.array([1 if r["success"] else 0 for r in sim["results"]], dtype=np.int64)
    if success.shape != flags.shape or not np.array_equal(success, flags):
        problems.append("object_in_gripper differs from sim.json's success flags")
    if abs(mass - float(sim["settings"]["mass_kg"])) > 1e-12:
        problems.append("object/mass %g, sim.json %g" % (mass, sim["settings"]["mass_kg"]))

    print(json.dumps({"grasps": n, "max_transform_error": max_err, "successes": int(success.sum()),
                      "object_file": mesh_file, "scale": scale, "gripper_type": gripper_type,
                      "problems": problems}))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
