#!/usr/bin/python3
"""A tiny synthetic labels dataset (docs/formats.md manifest) for testing the training scripts and the
runtime without the rest of the pipeline: boxes on a turntable seen by three ray-cast cameras.

  scripts/make_fixture_labels.py --out DIR [--size 96x72] [--steps 12]

Writes DIR/<object>/mesh.ply and DIR/<object>/labels/{manifest.jsonl,images/...}; the first object's
samples carry `srnet_target` (an .npy of object-frame points), the others fall back to mesh.ply.
"""
import argparse
import json
import math
import os
import struct

import numpy as np
from PIL import Image

OBJECTS = {"box_a": (0.06, 0.04, 0.10), "box_b": (0.08, 0.05, 0.05)}


def look_at(eye, target, up=(0, 0, 1)):
    z = np.asarray(target, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, z], 1)
    T[:3, 3] = eye
    return T  # T_table_cam


def rotz(a):
    T = np.eye(4)
    c, s = math.cos(a), math.sin(a)
    T[:2, :2] = [[c, -s], [s, c]]
    return T


def box_mesh(dims):
    a, b, c = dims[0] / 2, dims[1] / 2, dims[2]
    V = np.array([[x, y, z] for z in (0, c) for y in (-b, b) for x in (-a, a)], float)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    F = []
    for q in quads:
        F += [(q[0], q[1], q[2]), (q[0], q[2], q[3])]
    return V, np.array(F)


def write_ply(path, V, F):
    with open(path, "wb") as f:
        f.write((f"ply\nformat binary_little_endian 1.0\nelement vertex {len(V)}\nproperty float x\n"
                 f"property float y\nproperty float z\nelement face {len(F)}\n"
                 "property list uchar int vertex_indices\nend_header\n").encode())
        for v in V:
            f.write(struct.pack("<3f", *v))
        for t in F:
            f.write(struct.pack("<B3i", 3, *t))


def render_box(dims, T_cam_obj, K, w, h):
    """Depth (m, 0 = miss), normals of the hit (object frame) per pixel: slab ray-box intersection."""
    lo = np.array([-dims[0] / 2, -dims[1] / 2, 0.0])
    hi = np.array([dims[0] / 2, dims[1] / 2, dims[2]])
    us, vs = np.meshgrid(np.arange(w), np.arange(h))
    d_cam = np.stack([(us - K[0, 2]) / K[0, 0], (vs - K[1, 2]) / K[1, 1], np.ones_like(us, float)], -1)
    T_obj_cam = np.linalg.inv(T_cam_obj)
    o = T_obj_cam[:3, 3]
    d = d_cam @ T_obj_cam[:3, :3].T
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - o) / d, (hi - o) / d
    tmin = np.minimum(t1, t2)
    tnear, tfar = tmin.max(-1), np.maximum(t1, t2).min(-1)
    hit = (tnear <= tfar) & (tnear > 0)
    axis = tmin.argmax(-1)
    n = np.zeros(d.shape)
    for k in range(3):
        sel = axis == k
        n[sel, k] = -np.sign(d[sel, k])
    depth = np.where(hit, tnear, 0.0)  # d_cam has z = 1, so the ray parameter is the depth
    return depth, n, hit


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--out", required=True)
    ap.add_argument("--size", default="96x72")
    ap.add_argument("--steps", type=int, default=12, help="turntable steps per camera")
    args = ap.parse_args()
    w, h = (int(x) for x in args.size.split("x"))
    f = 0.95 * w
    K = np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1]])
    cams = {"cam0": (0.45, 25), "cam1": (0.50, 45), "cam2": (0.42, 65)}
    light = np.array([0.3, -0.4, 0.85])
    light /= np.linalg.norm(light)
    for oi, (obj, dims) in enumerate(OBJECTS.items()):
        root = os.path.join(args.out, obj)
        img_dir = os.path.join(root, "labels", "images")
        os.makedirs(img_dir, exist_ok=True)
        V, F = box_mesh(dims)
        write_ply(os.path.join(root, "mesh.ply"), V, F)
        target_rel = None
        if oi == 0:
            rng = np.random.default_rng(0)
            tri = V[F]
            area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
            idx = rng.choice(len(F), 4096, p=area / area.sum())
            r1, r2 = np.sqrt(rng.random(4096)), rng.random(4096)
            t = tri[idx]
            pts = (1 - r1)[:, None] * t[:, 0] + (r1 * (1 - r2))[:, None] * t[:, 1] + (r1 * r2)[:, None] * t[:, 2]
            np.save(os.path.join(img_dir, "srnet_target.npy"), pts.astype(np.float32))
            target_rel = "images/srnet_target.npy"
        # top-down grasp on the top face centre, jaws closing across the object's x
        T_obj_grasp = np.eye(4)
        T_obj_grasp[:3, :3] = np.stack([[0, 1, 0], [1, 0, 0], [0, 0, -1]], 1)  # columns x = y cross z, y, z
        T_obj_grasp[:3, 3] = [0, 0, dims[2] - 0.01]
        lines = []
        for cam, (dist, elev) in cams.items():
            e = math.radians(elev)
            T_table_cam = look_at(np.array([dist * math.cos(e), 0.0, dist * math.sin(e)]), [0, 0, 0.04])
            for step in range(args.steps):
                deg = step * 360.0 / args.steps
                T_cam_obj = np.linalg.inv(T_table_cam) @ rotz(math.radians(deg))
                depth, n, hit = render_box(dims, T_cam_obj, K, w, h)
                shade = np.clip(n @ light, 0, 1) * 0.7 + 0.2
                gray = np.where(hit, shade * 255, 70).astype(np.uint8)
                stem = f"{cam}_{step:03d}"
                Image.fromarray(gray).save(os.path.join(img_dir, stem + "_gray.png"))
                Image.fromarray(np.round(depth * 1000).astype(np.uint16)).save(os.path.join(img_dir, stem + "_depth.png"))
                Image.fromarray(np.where(hit, 255, 0).astype(np.uint8)).save(os.path.join(img_dir, stem + "_mask.png"))
                T_cam_grasp = T_cam_obj @ T_obj_grasp
                s = {"id": f"{obj}/{stem}", "object": obj, "camera": cam, "turntable_deg": deg,
                     "split": "test" if step % 4 == 1 else "train",
                     "gray": f"images/{stem}_gray.png", "depth": f"images/{stem}_depth.png",
                     "mask": f"images/{stem}_mask.png", "depth_scale": 0.001,
                     "intrinsics": {"fx": f, "fy": f, "cx": K[0, 2], "cy": K[1, 2], "width": w, "height": h},
                     "T_cam_obj": T_cam_obj.tolist(), "T_cam_grasp": T_cam_grasp.tolist(),
                     "label12": list(T_cam_grasp[:3, 3]) + list(T_cam_grasp[:3, :3].ravel()),
                     "augmentation": None}
                if target_rel:
                    s["srnet_target"] = target_rel
                lines.append(json.dumps(s))
        with open(os.path.join(root, "labels", "manifest.jsonl"), "w") as fo:
            fo.write("\n".join(lines) + "\n")
    print(f"make_fixture_labels: {len(OBJECTS)} objects x {len(cams) * args.steps} views -> {args.out}")


if __name__ == "__main__":
    main()
