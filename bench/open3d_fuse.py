#!/usr/bin/python3
"""Reference fusion for `graspforge bench fuse`: Open3D's ScalableTSDFVolume and marching cubes fed
the same masked depth and poses as graspforge fuse/mesh (Debian python3-open3d 0.16).

Usage: open3d_fuse.py --capture DIR --out mesh.ply [--voxel 0.002] [--trunc 0.006]
Prints one JSON line: seconds (reading + integration + extraction, the work graspforge's segment +
fuse + mesh replaces), triangle count and Open3D's own watertightness checks.
"""
import argparse
import json
import os
import sys
import time

import numpy as np
import open3d as o3d


def rot_z(deg):
    a = np.radians(deg)
    c, s = np.cos(a), np.sin(a)
    T = np.eye(4)
    T[0, 0], T[0, 1], T[1, 0], T[1, 1] = c, -s, s, c
    return T


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--capture", required=True, help="segmented capture folder (frames[].mask set)")
    ap.add_argument("--out", required=True, help="output mesh (PLY)")
    ap.add_argument("--voxel", type=float, default=0.002, help="TSDF voxel (m)")
    ap.add_argument("--trunc", type=float, default=0.006, help="TSDF truncation (m)")
    args = ap.parse_args()

    t0 = time.perf_counter()
    with open(os.path.join(args.capture, "capture.json")) as f:
        cap = json.load(f)
    cams = {c["id"]: c for c in cap["cameras"]}
    T_table_obj = np.array(cap.get("T_table_obj", np.eye(4)), dtype=float)
    scale = float(cap.get("depth_scale", 0.001))
    vol = o3d.pipelines.integration.ScalableTSDFVolume(
        voxel_length=args.voxel, sdf_trunc=args.trunc,
        color_type=o3d.pipelines.integration.TSDFVolumeColorType.NoColor)
    intrinsics, blanks, extr = {}, {}, {}
    for cid, c in cams.items():
        w, h = int(c["width"]), int(c["height"])
        intrinsics[cid] = o3d.camera.PinholeCameraIntrinsic(w, h, c["fx"], c["fy"], c["cx"], c["cy"])
        blanks[cid] = o3d.geometry.Image(np.zeros((h, w, 3), np.uint8))
        extr[cid] = np.linalg.inv(np.array(c["T_table_cam"], dtype=float))
    frames = 0
    for fr in cap["frames"]:
        if not fr.get("mask"):
            sys.exit("open3d_fuse: frame without mask; run graspforge segment first")
        depth = np.asarray(o3d.io.read_image(os.path.join(args.capture, fr["depth"])))
        mask = np.asarray(o3d.io.read_image(os.path.join(args.capture, fr["mask"])))
        depth = np.where(mask > 0, depth, 0).astype(np.uint16)
        cid = fr["camera"]
        rgbd = o3d.geometry.RGBDImage.create_from_color_and_depth(
            blanks[cid], o3d.geometry.Image(depth), depth_scale=1.0 / scale, depth_trunc=3.0,
            convert_rgb_to_intensity=False)
        T_cam_obj = extr[cid] @ rot_z(fr["turntable_deg"]) @ T_table_obj
        vol.integrate(rgbd, intrinsics[cid], T_cam_obj)
        frames += 1
    mesh = vol.extract_triangle_mesh()
    seconds = time.perf_counter() - t0
    o3d.io.write_triangle_mesh(args.out, mesh, write_ascii=False)
    print(json.dumps({
        "seconds": seconds,
        "frames": frames,
        "triangles": len(mesh.triangles),
        "vertices": len(mesh.vertices),
        "watertight": bool(mesh.is_watertight()),
        "edge_manifold": bool(mesh.is_edge_manifold()),
        "vertex_manifold": bool(mesh.is_vertex_manifold()),
    }))


if __name__ == "__main__":
    main()
