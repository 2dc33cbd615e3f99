"""Shared code of scripts/train_gpnet.py and scripts/train_srnet.py: the labels manifest as a torch
Dataset, the image preprocessing of the weights contract (docs/weights.md), the two networks, the
losses, training loop with checkpoints, and ONNX export with the contract JSON and reference outputs.

The preprocessing here and in lib/runtime/weights.cc must stay identical: nearest-neighbour resize
at pixel centres, mask >= 128, value = (v - offset) / divisor on masked pixels with a reading and
`background` elsewhere (v = gray / 255, or depth in metres).
"""
import argparse
import json
import math
import os

# OpenMP threads that spin while waiting make PyTorch ~10x slower on a shared machine.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
import ctypes
import random
import sys
import time

import numpy as np
import torch
import torch.nn as nn
import torchvision
from PIL import Image

CONTRACT_VERSION = 1


def keep_freed_memory():
    """glibc returns freed blocks above 32 MB (the largest mmap threshold) and the top of the heap to
    the system, so every training step faults the same memory in again; on the CI machine (a sandbox
    where page faults are slow) that made a tiny SRNet step 20x slower. Keep it instead."""
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return
    M_TRIM_THRESHOLD, M_TOP_PAD, M_MMAP_THRESHOLD = -1, -2, -3
    libc.mallopt(M_MMAP_THRESHOLD, 1 << 25)
    libc.mallopt(M_TRIM_THRESHOLD, 1 << 30)
    libc.mallopt(M_TOP_PAD, 1 << 26)


keep_freed_memory()


class ManifestError(Exception):
    pass


# ----------------------------------------------------------------------------------------------
# Manifest and images


def read_png(path):
    """uint8 (gray/mask) or uint16/int32 (16-bit depth) 2-D array."""
    im = Image.open(path)
    if im.mode in ("I;16", "I;16B", "I;16L", "I"):
        return np.asarray(im, dtype=np.int32).astype(np.uint16)
    if im.mode not in ("L", "P", "1"):
        im = im.convert("L")
    return np.asarray(im, dtype=np.uint8)


def png_size(path):
    with Image.open(path) as im:
        return im.size  # (width, height)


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


def nearest_indices(src, dst):
    """Source index of each destination pixel, sampled at pixel centres (same as the C++ runtime)."""
    return np.minimum((np.floor((np.arange(dst) + 0.5) * src / dst)).astype(np.int64), src - 1)


def preprocess(gray, depth, mask, depth_scale, spec):
    """One network input (1 x H x W float32) per contract input `spec`."""
    h, w = spec["height"], spec["width"]
    iy = nearest_indices(gray.shape[0], h)
    ix = nearest_indices(gray.shape[1], w)
    m = mask[np.ix_(iy, ix)] >= 128
    if spec["source"] == "gray":
        v = gray[np.ix_(iy, ix)].astype(np.float64) / 255.0
        valid = m
    elif spec["source"] == "depth":
        d = depth[np.ix_(iy, ix)]
        v = d.astype(np.float64) * depth_scale
        valid = m & (d > 0)
    else:
        raise ValueError(spec["source"])
    out = np.where(valid, (v - spec["offset"]) / spec["divisor"], spec["background"])
    return out.astype(np.float32)[None]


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


def naive_translation(s, rng):
    """The Naive proposal's position (issue 7): 20 cm above the table at the visible centroid with a
    uniform +-2 cm offset in the table plane."""
    up, origin = table_up_and_origin(s)
    c = visible_cloud(s).mean(0)
    c_plane = c - np.dot(c - origin, up) * up
    T = np.asarray(s["T_cam_obj"], dtype=np.float64)
    ex, ey = T[:3, 0], T[:3, 1]
    return c_plane + 0.20 * up + rng.uniform(-0.02, 0.02) * ex + rng.uniform(-0.02, 0.02) * ey


# ----------------------------------------------------------------------------------------------
# Meshes and SRNet targets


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


# ----------------------------------------------------------------------------------------------
# Dataset


def view_rotation(intr):
    """R_view_cam (gf::ViewRotation): the smallest rotation taking the ray through the image centre
    onto the optical axis. A crop re-centred on its object looks the same wherever it lay in the
    original image; only its intrinsics say where, and the network never sees them."""
    r = np.array([((intr["width"] - 1) / 2.0 - intr["cx"]) / intr["fx"],
                  ((intr["height"] - 1) / 2.0 - intr["cy"]) / intr["fy"], 1.0])
    r /= np.linalg.norm(r)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(r, z)
    s, c = np.linalg.norm(axis), float(r @ z)
    if s < 1e-12:
        return np.eye(3)
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def label12_in_view(s):
    """The sample's label T_cam_grasp expressed in the view frame: T_view_grasp = R_view_cam T_cam_grasp."""
    R = view_rotation(s["intrinsics"])
    y = np.asarray(s["label12"], dtype=np.float64)
    t, Rl = R @ y[:3], R @ y[3:].reshape(3, 3)
    return list(np.concatenate([t, Rl.reshape(-1)]))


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
    already has them."""

    def __init__(self, samples, input_specs, targets=None, frame="obj", images=None, label_frame="cam"):
        self.samples = samples
        images = images if images is not None else load_images(samples)
        xs = [np.empty((len(samples), 1, sp["height"], sp["width"]), np.float32) for sp in input_specs]
        for i, (s, (g, d, m)) in enumerate(zip(samples, images)):
            if not np.any(m >= 128):
                raise ManifestError(f"{s['id']}: empty mask {s['_mask']}")
            for x, sp in zip(xs, input_specs):
                x[i] = preprocess(g, d, m, s["depth_scale"], sp)
        self.x = [torch.from_numpy(x) for x in xs]
        labels = [s["label12"] if label_frame == "cam" else label12_in_view(s) for s in samples]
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


def input_specs_from_data(samples, size, background=0.0, images=None):
    """Contract input specs with normalisation from the masked pixels of (up to 200 of) the training
    samples, spread over the whole list. `background` is the value of pixels off the object, in
    normalised units (0 = the object's mean value; far outside the object's values, the silhouette
    stands out)."""
    pick = np.unique(np.linspace(0, len(samples) - 1, min(len(samples), 200)).astype(np.int64))
    gv, dv = [], []
    for i in pick:
        s = samples[i]
        g, d, m = images[i] if images is not None else (read_png(s["_gray"]), read_png(s["_depth"]),
                                                        read_png(s["_mask"]))
        sel = m >= 128
        gv.append(g[sel].astype(np.float64) / 255.0)
        dd = d[sel & (d > 0)].astype(np.float64) * s["depth_scale"]
        dv.append(dd)
    gv, dv = np.concatenate(gv), np.concatenate(dv)
    common = {"height": size, "width": size, "resize": "nearest", "mask_threshold": 128,
              "background": float(background)}
    return [dict(name="gray", source="gray", offset=float(gv.mean()), divisor=float(max(gv.std(), 1e-3)),
                 **common),
            dict(name="depth", source="depth", offset=float(dv.mean()), divisor=float(max(dv.std(), 1e-3)),
                 **common)]


# ----------------------------------------------------------------------------------------------
# Networks


class TinyResNet(nn.Module):
    """ResNet-10 with widths 16-32-64-128 (one BasicBlock a stage): the `--tiny` trunk, small
    enough to commit as a test fixture and to train in CI."""

    def __init__(self, in_ch=1, width=16):
        super().__init__()
        from torchvision.models.resnet import BasicBlock
        w = width
        self.stem = nn.Sequential(nn.Conv2d(in_ch, w, 3, 2, 1, bias=False), nn.BatchNorm2d(w), nn.ReLU(inplace=True))
        layers, cin = [], w
        for i, cout in enumerate([w, 2 * w, 4 * w, 8 * w]):
            stride = 1 if i == 0 else 2
            down = None
            if stride != 1 or cin != cout:
                down = nn.Sequential(nn.Conv2d(cin, cout, 1, stride, bias=False), nn.BatchNorm2d(cout))
            layers.append(BasicBlock(cin, cout, stride, down))
            cin = cout
        self.layers = nn.Sequential(*layers)
        self.pool = nn.AdaptiveAvgPool2d(1)
        self.out_features = cin

    def forward(self, x):
        return torch.flatten(self.pool(self.layers(self.stem(x))), 1)


def make_trunk(arch, in_ch=1):
    if arch == "tiny":
        return TinyResNet(in_ch)
    ctor = {"resnet18": torchvision.models.resnet18, "resnet34": torchvision.models.resnet34}[arch]
    m = ctor(weights=None)
    m.conv1 = nn.Conv2d(in_ch, 64, 7, 2, 3, bias=False)
    m.out_features = m.fc.in_features
    m.fc = nn.Identity()
    return m


class GPNet(nn.Module):
    """Two parallel trunks (masked gray, masked depth), embeddings concatenated, two FC layers to
    the 12-vector [t, R row-major] in the camera frame; the output is de-normalised in the graph
    (label mean and spread of the training set) so the ONNX output is the label itself. `dropout`
    on the concatenated embedding (training only; not in the exported graph) is off by default."""

    def __init__(self, arch, hidden=256, label_mean=None, label_std=None, dropout=0.0):
        super().__init__()
        self.gray = make_trunk(arch)
        self.depth = make_trunk(arch)
        f = self.gray.out_features * 2
        drop = [nn.Dropout(dropout)] if dropout > 0 else []
        self.head = nn.Sequential(*drop, nn.Linear(f, hidden), nn.ReLU(inplace=True), nn.Linear(hidden, 12))
        self.register_buffer("label_mean", torch.zeros(12) if label_mean is None else label_mean.clone())
        self.register_buffer("label_std", torch.ones(12) if label_std is None else label_std.clone())

    def forward(self, gray, depth):
        e = torch.cat([self.gray(gray), self.depth(depth)], 1)
        return self.head(e) * self.label_std + self.label_mean


def mlp_param_count(layers):
    return sum(layers[i + 1] * layers[i] + layers[i + 1] for i in range(len(layers) - 1))


class SRNet(nn.Module):
    """Higher-Order Function network: an encoder (one trunk over gray and depth stacked as two
    channels) outputs θ, the weights and biases of the mapping MLP f_θ: R^3 -> R^3 that maps unit
    sphere points onto the object's surface. θ layout (the contract): per layer, weights out x in
    row-major then biases; ReLU between layers, none after the last."""

    def __init__(self, arch, mlp_layers, out_scale=0.05):
        super().__init__()
        self.mlp_layers = list(mlp_layers)
        self.trunk = make_trunk(arch, in_ch=2)
        n = mlp_param_count(self.mlp_layers)
        self.head = nn.Linear(self.trunk.out_features, n)
        nn.init.normal_(self.head.weight, std=1e-3)
        nn.init.zeros_(self.head.bias)
        # A learned base θ (the mean shape) plus an image-dependent part: standard initialisation,
        # the last layer scaled so that initial outputs are object sized (metres).
        base, scale = [], []
        for i in range(len(self.mlp_layers) - 1):
            lin = nn.Linear(self.mlp_layers[i], self.mlp_layers[i + 1])
            s = out_scale if i == len(self.mlp_layers) - 2 else 1.0
            base += [lin.weight.detach().flatten() * s, lin.bias.detach().flatten() * s]
            scale.append(torch.full((lin.weight.numel() + lin.bias.numel(),), s))
        self.theta_base = nn.Parameter(torch.cat(base).unsqueeze(0))
        self.register_buffer("theta_scale", torch.cat(scale).unsqueeze(0))

    def forward(self, gray, depth):
        return self.theta_base + self.head(self.trunk(torch.cat([gray, depth], 1))) * self.theta_scale


def hof_apply(theta, points, layers):
    """f_θ(points): theta B x P, points B x N x 3 -> B x N x 3."""
    x, off = points, 0
    for i in range(len(layers) - 1):
        fin, fout = layers[i], layers[i + 1]
        W = theta[:, off:off + fin * fout].view(-1, fout, fin)
        off += fin * fout
        b = theta[:, off:off + fout].view(-1, 1, fout)
        off += fout
        x = torch.bmm(x, W.transpose(1, 2)) + b
        if i < len(layers) - 2:
            x = torch.relu(x)
    return x


def sphere_points(b, n, generator=None):
    p = torch.randn(b, n, 3, generator=generator)
    return p / p.norm(dim=2, keepdim=True).clamp_min(1e-9)


def chamfer(a, b, chunk_elems=1 << 21):
    """Symmetric Chamfer distance (mean squared nearest distances both ways), per batch item."""
    # Distance matrices of at most chunk_elems floats (8 MB), below glibc's mmap threshold: bigger
    # temporaries are mapped and unmapped on every use, and the page faults cost more than the
    # arithmetic (20x on the CI machine).
    step = max(1, chunk_elems // max(a.shape[1] * b.shape[1], 1))
    if a.shape[0] > step:
        return torch.cat([chamfer(a[i:i + step], b[i:i + step], chunk_elems) for i in range(0, a.shape[0], step)])
    # |a|^2 + |b|^2 - 2 a.b by one batched product: torch.cdist's backward is ~50x slower on CPU.
    d = (a.pow(2).sum(2, keepdim=True) + b.pow(2).sum(2).unsqueeze(1) - 2 * torch.bmm(a, b.transpose(1, 2))).clamp_min(0)
    return d.min(2).values.mean(1) + d.min(1).values.mean(1)


def gpnet_loss(pred, label, lam_t, lam_r, half_turn=False):
    """lam_t |t - t*|^2 + lam_r |R R*^T - I|_F^2. With `half_turn`, against the nearer of R* and R* Rz(pi):
    a parallel-jaw grasp turned half way about its approach axis is the same grasp, and a symmetric
    object (a box) shows both in the same image, so the plain loss would teach their average."""
    t, R = pred[:, :3], pred[:, 3:].view(-1, 3, 3)
    t_star, R_star = label[:, :3], label[:, 3:].view(-1, 3, 3)
    eye = torch.eye(3, dtype=pred.dtype).expand_as(R)
    lt = ((t - t_star) ** 2).sum(1)
    lr = ((R @ R_star.transpose(1, 2) - eye) ** 2).sum((1, 2))
    if half_turn:
        flip = torch.tensor([-1.0, -1.0, 1.0], dtype=pred.dtype, device=pred.device)  # R* Rz(pi): columns x, y negated
        lr = torch.minimum(lr, ((R @ (R_star * flip).transpose(1, 2) - eye) ** 2).sum((1, 2)))
    return lam_t * lt + lam_r * lr


def nearest_rotation(M):
    U, _, Vt = np.linalg.svd(M)
    D = np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))])
    return U @ D @ Vt


HALF_TURN = np.array([-1.0, -1.0, 1.0])  # R Rz(pi): columns x, y negated


def rotation_errors_deg(pred, label, half_turn=False):
    """Angle (degrees) between the nearest rotation of each predicted 3x3 (N x 9 or N x 3 x 3) and its
    label; with `half_turn`, against the nearer of the label and its half turn about the approach axis
    (the rule of gpnet_loss and of `graspforge evaluate`)."""
    P = np.asarray(pred, dtype=np.float64).reshape(-1, 3, 3)
    Y = np.asarray(label, dtype=np.float64).reshape(-1, 3, 3)
    out = []
    for p, y in zip(P, Y):
        R = nearest_rotation(p)
        c = (np.trace(R @ y.T) - 1) / 2
        if half_turn:
            c = max(c, (np.trace(R @ (y * HALF_TURN).T) - 1) / 2)
        out.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
    return np.asarray(out)


def mean_rotation(rotations, half_turn=False, iterations=3):
    """The rotation nearest the mean of `rotations` (N x 9 or N x 3 x 3): the best constant answer, what
    a network that ignores its input learns. With `half_turn`, each rotation first takes the branch
    (R or R Rz(pi)) nearer the current mean, so the two halves of a symmetric grasp do not cancel."""
    Rs = np.asarray(rotations, dtype=np.float64).reshape(-1, 3, 3)
    mean = nearest_rotation(Rs.sum(0)) if not half_turn else Rs[0]
    for _ in range(iterations if half_turn else 0):
        aligned = [r if np.trace(mean @ r.T) >= np.trace(mean @ (r * HALF_TURN).T) else r * HALF_TURN for r in Rs]
        mean = nearest_rotation(np.sum(aligned, 0))
    return mean


# ----------------------------------------------------------------------------------------------
# Training loop shared by both scripts


def common_args(description):
    """Arguments of both scripts. Those left unset take the script's defaults, or with --tiny its
    CI preset (see setup())."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--labels", nargs="+", required=True,
                    help="labels/manifest.jsonl file(s), or folders holding labels/manifest.jsonl")
    ap.add_argument("--out", required=True, help="output folder (weights, checkpoints, logs)")
    ap.add_argument("--arch", choices=["resnet34", "resnet18", "tiny"],
                    help="trunk (default resnet34 as the paper; tiny = ResNet-10 width 16)")
    ap.add_argument("--size", type=int, help="network input size, pixels (square; default 128)")
    ap.add_argument("--epochs", type=int, help="passes over the training split (default 30)")
    ap.add_argument("--batch", type=int, help="batch size (default 16)")
    ap.add_argument("--lr", type=float, help="Adam learning rate (default 1e-3)")
    ap.add_argument("--lr-schedule", choices=["const", "cosine"],
                    help="constant, or cosine decay to 0 over the run (default const)")
    ap.add_argument("--background", type=float,
                    help="input value off the object, in normalised units (default 0 = the object mean)")
    ap.add_argument("--validate-every", type=int,
                    help="validate every N epochs (0 = only after the last; default 1)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=0,
                    help="torch CPU threads (0 = all cores; 1 with --tiny, robust on shared CI machines)")
    ap.add_argument("--device", default="cpu", help="cpu or cuda")
    ap.add_argument("--resume", action="store_true", help="continue from OUT/<net>.ckpt.pt")
    ap.add_argument("--max-steps", type=int, help="stop after this many steps (0 = no limit)")
    ap.add_argument("--tiny", action="store_true",
                    help="CI preset: tiny trunk, small inputs, a fixed step budget (docs/weights.md)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--reference-count", type=int, default=2,
                    help="test samples whose inputs and outputs are saved for the C++ check")
    return ap


DEFAULTS = {"arch": "resnet34", "size": 128, "epochs": 30, "batch": 16, "lr": 1e-3, "lr_schedule": "const",
            "background": 0.0, "validate_every": 1, "max_steps": 0}


def resolve_manifests(paths):
    out = []
    for p in paths:
        if os.path.isdir(p):
            cand = os.path.join(p, "labels", "manifest.jsonl")
            out.append(cand if os.path.isfile(cand) else os.path.join(p, "manifest.jsonl"))
        else:
            out.append(p)
    return out


def setup(args, tiny_preset, defaults=None):
    """Fills unset arguments (the script's `defaults` over DEFAULTS, or `tiny_preset` first with
    --tiny), seeds, threads; reads every split. Returns the train, val (maybe empty) and test samples."""
    tiny_preset = {"arch": "tiny", **tiny_preset}
    for k, v in DEFAULTS.items():
        if getattr(args, k) is None:
            v = (tiny_preset if args.tiny else {}).get(k, (defaults or {}).get(k, v))
            setattr(args, k, v)
    threads = args.threads or (1 if args.tiny else os.cpu_count() or 1)
    torch.set_num_threads(threads)
    random.seed(args.seed)
    np.random.seed(args.seed)
    torch.manual_seed(args.seed)
    if args.device == "cpu":
        torch.use_deterministic_algorithms(True)
    elif args.device.startswith("cuda") and not torch.cuda.is_available():
        raise SystemExit("error: --device cuda but no GPU is available")
    os.makedirs(args.out, exist_ok=True)
    args.labels = resolve_manifests(args.labels)
    try:
        samples = read_manifests(args.labels)  # every split, so that all offenders are listed at once
        train = [s for s in samples if s["split"] == "train"]
        val = [s for s in samples if s["split"] == "val"]
        test = [s for s in samples if s["split"] == "test"]
        if not train or not test:
            raise ManifestError(f"{', '.join(args.labels)}: {len(train)} train and {len(test)} test samples; "
                                "both splits are needed")
    except ManifestError as e:
        sys.stderr.write(f"error: {e}\n")
        raise SystemExit(3)
    return train, val, test


class Progress:
    def __init__(self, quiet):
        self.quiet = quiet or not sys.stderr.isatty()
        self.last = 0

    def __call__(self, done, total, what):
        now = time.time()
        if self.quiet or (now - self.last < 0.2 and done < total):
            return
        self.last = now
        n = 30 * done // max(total, 1)
        sys.stderr.write(f"\r{what} [{'#' * n}{'.' * (30 - n)}] {done}/{total}")
        if done >= total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def atomic_write(path, data, mode="w"):
    d, b = os.path.split(path)
    tmp = os.path.join(d, f".{b}.tmp-{os.getpid()}")
    with open(tmp, mode) as f:
        f.write(data)
    os.replace(tmp, path)


def atomic_torch_save(obj, path):
    d, b = os.path.split(path)
    tmp = os.path.join(d, f".{b}.tmp-{os.getpid()}")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def fit(args, name, model, train_ds, step_loss, validate):
    """Adam over train_ds (in-memory tensors, a fresh permutation each epoch), a checkpoint every
    epoch, `validate(model)` (a dict of figures) every --validate-every epochs and after the last.
    `step_loss(model, batch, generator)` returns the mean loss. --max-steps caps the run (the cosine
    schedule spans min(epochs x steps an epoch, max-steps)). Returns the log."""
    dev = torch.device(args.device)
    model.to(dev)
    opt = torch.optim.Adam(model.parameters(), lr=args.lr)
    bs = min(args.batch, len(train_ds))
    per_epoch = max(len(train_ds) // bs, 1)  # drop the last partial batch: BatchNorm on 1 sample fails
    total_steps = args.epochs * per_epoch
    if args.max_steps:
        total_steps = min(total_steps, args.max_steps)
    epochs = -(-total_steps // per_epoch)
    if args.lr_schedule == "cosine":
        sched = torch.optim.lr_scheduler.LambdaLR(
            opt, lambda k: 0.5 * (1 + math.cos(math.pi * min(k, total_steps) / max(total_steps, 1))))
    else:
        sched = None
    ckpt_path = os.path.join(args.out, f"{name}.ckpt.pt")
    start_epoch, steps, log = 0, 0, []
    gen = torch.Generator().manual_seed(args.seed)
    perm_gen = torch.Generator().manual_seed(args.seed + 1)
    if args.resume and os.path.isfile(ckpt_path):
        ck = torch.load(ckpt_path, map_location=dev)
        model.load_state_dict(ck["model"])
        opt.load_state_dict(ck["opt"])
        if sched is not None and ck.get("sched"):
            sched.load_state_dict(ck["sched"])
        start_epoch, steps, log = ck["epoch"], ck.get("steps", 0), ck["log"]
        gen.set_state(ck["gen"])
        perm_gen.set_state(ck["perm_gen"])
        sys.stderr.write(f"{name}: resumed from {ckpt_path} at epoch {start_epoch}\n")
    progress = Progress(args.quiet)
    for epoch in range(start_epoch, epochs):
        model.train()
        t0, total, n = time.time(), 0.0, 0
        perm = torch.randperm(len(train_ds), generator=perm_gen)
        for i in range(per_epoch):
            if steps >= total_steps:
                break
            batch = train_ds.batch(perm[i * bs:(i + 1) * bs])
            batch = {k: ([t.to(dev) for t in v] if k == "inputs" else v.to(dev)) for k, v in batch.items()}
            opt.zero_grad()
            loss = step_loss(model, batch, gen)
            loss.backward()
            opt.step()
            if sched is not None:
                sched.step()
            total += float(loss)
            n += 1
            steps += 1
            progress(i + 1, per_epoch, f"{name} epoch {epoch + 1}/{epochs}")
        dt = time.time() - t0
        entry = {"epoch": epoch + 1, "steps": steps, "train_loss": total / max(n, 1),
                 "steps_per_s": n / max(dt, 1e-9)}
        last = epoch + 1 == epochs
        if last or (args.validate_every and (epoch + 1) % args.validate_every == 0):
            model.eval()
            with torch.no_grad():
                entry.update(validate(model))
        log.append(entry)
        sys.stderr.write(f"{name} epoch {epoch + 1}: " + ", ".join(
            f"{k} {v:.5g}" for k, v in entry.items() if k != "epoch") + "\n")
        atomic_torch_save({"model": model.state_dict(), "opt": opt.state_dict(), "epoch": epoch + 1,
                           "steps": steps, "log": log, "gen": gen.get_state(), "perm_gen": perm_gen.get_state(),
                           "sched": sched.state_dict() if sched is not None else None}, ckpt_path)
    model.to("cpu").eval()
    return log


def export_onnx(model, path, input_specs, output_name):
    """ONNX opset 13, fixed batch 1 (the C++ runtime runs one image at a time)."""
    dummy = tuple(torch.zeros(1, 1, sp["height"], sp["width"]) for sp in input_specs)
    d, b = os.path.split(path)
    tmp = os.path.join(d, f".{b}.tmp-{os.getpid()}.onnx")
    torch.onnx.export(model, dummy, tmp, opset_version=13, input_names=[sp["name"] for sp in input_specs],
                      output_names=[output_name], do_constant_folding=True)
    os.replace(tmp, path)


def write_contract(path, contract):
    atomic_write(path, json.dumps(contract, indent=1) + "\n")


def reference_inputs(test_ds, count):
    idx = list(range(min(count, len(test_ds))))
    return [(test_ds.samples[i], [x[i:i + 1] for x in test_ds.x]) for i in idx]


def flat(t):
    return [float(v) for v in t.detach().cpu().numpy().astype(np.float64).ravel()]
