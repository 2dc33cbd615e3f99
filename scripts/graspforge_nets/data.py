"""The labels manifest and its images, the visible cloud of a sample, meshes and SRNet targets, and the
samples as tensors (LabelsDataset)."""
import json
import os

import numpy as np
import torch
from PIL import Image

from .contract import label12_target, preprocess, translation_reference
from .files import png_size, read_png


class ManifestError(Exception):
    pass


def read_manifests(paths, splits=None):
    """All samples of the given manifest files (optionally only the given splits), each a dict with
    absolute image paths. Raises ManifestError listing every missing file and every sample whose
    image sizes disagree with its intrinsics or with the other samples."""
    samples, problems = [], []
    for mpath in paths:
        if not os.path.isfile(mpath):
            raise ManifestError(f"{mpath}: no such manifest")
        base = os.path.dirname(os.path.abspath(mpath))
        with open(mpath) as f:
            for lineno, line in enumerate(f, 1):
                if not line.strip():
                    continue
                try:
                    s = json.loads(line)
                    for key in ("id", "split", "gray", "depth", "mask", "depth_scale", "intrinsics",
                                "T_cam_obj", "label12"):
                        if key not in s:
                            raise KeyError(key)
                except (ValueError, KeyError) as e:
                    problems.append(f"{mpath}:{lineno}: malformed sample ({e})")
                    continue
                if splits and s["split"] not in splits:
                    continue
                s["_manifest"] = mpath
                for key in ("gray", "depth", "mask"):
                    s["_" + key] = os.path.join(base, s[key])
                if s.get("srnet_target"):
                    s["_srnet_target"] = os.path.join(base, s["srnet_target"])
                samples.append(s)
    sizes = {}
    for s in samples:
        intr = s["intrinsics"]
        want = (int(intr["width"]), int(intr["height"]))
        for key in ("gray", "depth", "mask"):
            p = s["_" + key]
            if not os.path.isfile(p):
                problems.append(f"{s['id']}: missing {key} file {p}")
                continue
            try:
                got = png_size(p)
            except Exception as e:  # corrupt PNG
                problems.append(f"{s['id']}: unreadable {key} file {p} ({e})")
                continue
            if got != want:
                problems.append(f"{s['id']}: {key} {p} is {got[0]}x{got[1]}, intrinsics say "
                                f"{want[0]}x{want[1]}")
            sizes.setdefault(got, []).append(s["id"])
        if s.get("_srnet_target") and not os.path.isfile(s["_srnet_target"]):
            problems.append(f"{s['id']}: missing srnet_target file {s['_srnet_target']}")
    if len(sizes) > 1:
        common = max(sizes, key=lambda k: len(sizes[k]))
        for size, ids in sizes.items():
            if size != common:
                problems.append(f"samples of size {size[0]}x{size[1]} (most are {common[0]}x{common[1]}): "
                                + ", ".join(sorted(set(ids))[:20]))
    if problems:
        raise ManifestError(f"{len(problems)} problem(s) in the manifest:\n  " + "\n  ".join(problems))
    if not samples:
        raise ManifestError(f"{', '.join(paths)}: no samples" + (f" in splits {splits}" if splits else ""))
    return samples


def table_up_and_origin(s):
    T = np.asarray(s["T_cam_obj"], dtype=np.float64)
    return T[:3, 2], T[:3, 3]


def visible_cloud(s, gray=None, depth=None, mask=None, max_points=4000):
    """Back-projected masked depth (camera frame, metres)."""
    if depth is None:
        depth = read_png(s["_depth"])
        mask = read_png(s["_mask"])
    intr = s["intrinsics"]
    vs, us = np.nonzero((mask >= 128) & (depth > 0))
    if len(vs) > max_points:
        sel = np.linspace(0, len(vs) - 1, max_points).astype(np.int64)
        vs, us = vs[sel], us[sel]
    z = depth[vs, us].astype(np.float64) * s["depth_scale"]
    x = (us - intr["cx"]) / intr["fx"] * z
    y = (vs - intr["cy"]) / intr["fy"] * z
    return np.stack([x, y, z], 1)


def naive_translation(s, rng, height_m, offset_m):
    """The Naive proposal's position as lib/runtime makes it: `height_m` above the table at the visible
    centroid, with a uniform +-`offset_m` offset in the table plane (gf::InferOptions' naive_height_m and
    naive_offset_m: read them with runtime_defaults("infer"))."""
    up, origin = table_up_and_origin(s)
    c = visible_cloud(s).mean(0)
    c_plane = c - np.dot(c - origin, up) * up
    T = np.asarray(s["T_cam_obj"], dtype=np.float64)
    ex, ey = T[:3, 0], T[:3, 1]
    return (c_plane + height_m * up + rng.uniform(-offset_m, offset_m) * ex
            + rng.uniform(-offset_m, offset_m) * ey)


def read_ply(path):
    """Vertices (N x 3) and triangles (M x 3) of an ASCII or binary little-endian PLY."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"end_header")
    if end < 0:
        raise ValueError(f"{path}: not a PLY file")
    header = data[:end].decode("ascii", "replace").splitlines()
    body = data[data.index(b"\n", end) + 1:]
    fmt = "ascii"
    elements = []
    for line in header:
        t = line.split()
        if not t:
            continue
        if t[0] == "format":
            fmt = t[1]
        elif t[0] == "element":
            elements.append([t[1], int(t[2]), []])
        elif t[0] == "property":
            elements[-1][2].append(t[1:])
    types = {"char": "i1", "uchar": "u1", "int8": "i1", "uint8": "u1", "short": "i2", "ushort": "u2",
             "int16": "i2", "uint16": "u2", "int": "i4", "uint": "u4", "int32": "i4", "uint32": "u4",
             "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
    V, F = None, None
    if fmt == "ascii":
        lines = body.decode("ascii").split("\n")
        pos = 0
        for name, count, props in elements:
            rows = [lines[pos + i].split() for i in range(count)]
            pos += count
            if name == "vertex":
                names = [p[-1] for p in props]
                arr = np.array([[float(r[names.index(k)]) for k in "xyz"] for r in rows])
                V = arr.reshape(-1, 3)
            elif name == "face":
                F = np.array([[int(x) for x in r[1:4]] for r in rows], dtype=np.int64).reshape(-1, 3)
        return V, F
    if fmt != "binary_little_endian":
        raise ValueError(f"{path}: unsupported PLY format {fmt}")
    off = 0
    for name, count, props in elements:
        if all(p[0] != "list" for p in props):
            dt = np.dtype([(p[-1], "<" + types[p[0]]) for p in props])
            arr = np.frombuffer(body, dtype=dt, count=count, offset=off)
            off += dt.itemsize * count
            if name == "vertex":
                V = np.stack([arr["x"], arr["y"], arr["z"]], 1).astype(np.float64)
        else:
            # face lists: assume every face is a triangle when the sizes allow a fast path
            p = props[0]
            ct, it = np.dtype("<" + types[p[1]]), np.dtype("<" + types[p[2]])
            rowsize = ct.itemsize + 3 * it.itemsize
            dt = np.dtype([("n", ct), ("v", it, (3,))])
            arr = np.frombuffer(body, dtype=dt, count=count, offset=off)
            if count and not np.all(arr["n"] == 3):
                raise ValueError(f"{path}: only triangle faces are supported")
            off += rowsize * count
            if name == "face":
                F = arr["v"].astype(np.int64)
    return V, F


def sample_mesh(V, F, n, rng):
    tri = V[F]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    idx = rng.choice(len(F), size=n, p=area / area.sum())
    r1, r2 = rng.random(n), rng.random(n)
    s1 = np.sqrt(r1)
    a, b, c = 1 - s1, s1 * (1 - r2), s1 * r2
    t = tri[idx]
    return a[:, None] * t[:, 0] + b[:, None] * t[:, 1] + c[:, None] * t[:, 2]


def load_points(path):
    """Object-frame points from .npy (N x 3), .ply (vertices) or .bin (float32 x, y, z triples)."""
    if path.endswith(".npy"):
        return np.load(path).reshape(-1, 3).astype(np.float64)
    if path.endswith(".ply"):
        V, F = read_ply(path)
        return V
    if path.endswith(".bin"):
        return np.fromfile(path, dtype="<f4").reshape(-1, 3).astype(np.float64)
    raise ValueError(f"{path}: unknown point file type (.npy, .ply or .bin)")


def srnet_targets(samples, n_points, mesh_override=None, seed=0):
    """Target points (object frame) of each sample: the manifest's `srnet_target` file, else
    points sampled on `<manifest dir>/../mesh.ply` (the object's mesh stage output), else on
    `mesh_override`. Returns a list of float32 arrays, n_points x 3 each (resampled to n_points)."""
    cache, out, problems = {}, [], []
    rng = np.random.default_rng(seed)
    for s in samples:
        key = s.get("_srnet_target")
        if key is None:
            cand = [mesh_override] if mesh_override else []
            cand.append(os.path.join(os.path.dirname(os.path.abspath(s["_manifest"])), "..", "mesh.ply"))
            key = next((c for c in cand if c and os.path.isfile(c)), None)
            if key is None:
                problems.append(f"{s['id']}: no srnet_target and no mesh ({', '.join(c for c in cand if c)})")
                continue
            key = "mesh:" + key
        if key not in cache:
            if key.startswith("mesh:"):
                V, F = read_ply(key[5:])
                pts = sample_mesh(V, F, max(n_points, 4096), rng)
            else:
                pts = load_points(key)
            if len(pts) == 0 or not np.all(np.isfinite(pts)):
                problems.append(f"{s['id']}: {key} has no usable points")
                continue
            cache[key] = pts
        pts = cache[key]
        sel = rng.choice(len(pts), size=n_points, replace=len(pts) < n_points)
        out.append(pts[sel].astype(np.float32))
    if problems:
        raise ManifestError(f"{len(problems)} problem(s) with SRNet targets:\n  " + "\n  ".join(problems))
    return out


def load_images(samples, threads=2):
    """(gray, depth, mask) arrays of every sample, decoded once (PIL's decoder releases the GIL)."""
    from concurrent.futures import ThreadPoolExecutor

    def one(s):
        return read_png(s["_gray"]), read_png(s["_depth"]), read_png(s["_mask"])
    if threads <= 1 or len(samples) < 64:
        return [one(s) for s in samples]
    with ThreadPoolExecutor(threads) as ex:
        return list(ex.map(one, samples, chunksize=32))


class LabelsDataset:
    """Every sample's preprocessed network inputs (one N x 1 x H x W float32 tensor per contract input,
    decoded and resized once: the demo datasets fit in memory), 12-vector labels (N x 12) and, for
    SRNet, the target points (N x P x 3). `images` are the decoded PNGs (load_images) when the caller
    already has them. `translation_reference` "visible_median_depth": GPNet labels relative to each
    sample's translation_reference (kept in self.references, camera frame; zeros otherwise)."""

    def __init__(self, samples, input_specs, targets=None, frame="obj", images=None, label_frame="cam",
                 translation_reference_kind="none"):
        self.samples = samples
        images = images if images is not None else load_images(samples)
        xs = [np.empty((len(samples), 1, sp["height"], sp["width"]), np.float32) for sp in input_specs]
        for i, (s, (g, d, m)) in enumerate(zip(samples, images)):
            if not np.any(m >= 128):
                raise ManifestError(f"{s['id']}: empty mask {s['_mask']}")
            for x, sp in zip(xs, input_specs):
                x[i] = preprocess(g, d, m, s["depth_scale"], sp)
        self.x = [torch.from_numpy(x) for x in xs]
        self.references = np.zeros((len(samples), 3))
        if translation_reference_kind == "visible_median_depth":
            for i, (s, (g, d, m)) in enumerate(zip(samples, images)):
                self.references[i] = translation_reference(s, d, m)
        elif translation_reference_kind != "none":
            raise ValueError(translation_reference_kind)
        labels = [label12_target(s, label_frame, r if translation_reference_kind != "none" else None)
                  for s, r in zip(samples, self.references)]
        self.labels = torch.tensor(labels, dtype=torch.float32).reshape(-1, 12)
        self.targets = None
        if targets is not None:
            pts = []
            for s, p in zip(samples, targets):
                if frame == "cam":
                    T = np.asarray(s["T_cam_obj"], dtype=np.float64)
                    p = (p.astype(np.float64) @ T[:3, :3].T + T[:3, 3]).astype(np.float32)
                pts.append(p)
            self.targets = torch.from_numpy(np.stack(pts).astype(np.float32))

    def __len__(self):
        return len(self.samples)

    def batch(self, idx):
        out = {"inputs": [x[idx] for x in self.x], "label12": self.labels[idx]}
        if self.targets is not None:
            out["target"] = self.targets[idx]
        return out


def batched(model, ds, fn, dev, size=128):
    """fn(model_output, batch) over ds in chunks, results concatenated (eval mode, no grad)."""
    outs = []
    for a in range(0, len(ds), size):
        b = ds.batch(slice(a, a + size))
        b = {k: ([t.to(dev) for t in v] if k == "inputs" else v.to(dev)) for k, v in b.items()}
        outs.append(fn(model(*b["inputs"]), b))
    return outs
