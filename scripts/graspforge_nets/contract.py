"""The weights contract (docs/weights.md): the network inputs exactly as lib/runtime/weights.cc makes
them (nearest-neighbour resize at pixel centres, mask >= 128, value = (v - offset) / divisor on masked pixels
with a reading and `background` elsewhere), the GPNet view frame, ONNX export and the contract JSON."""
import json
import os
import shutil
import subprocess

import numpy as np
import torch
import yaml

from .files import atomic_write, read_png


CONTRACT_VERSION = 1


class GraspforgeNotFound(Exception):
    pass


def find_graspforge(explicit=None):
    """The graspforge binary: `explicit`, else $GRASPFORGE, else the build folder beside these scripts
    (build/bin/graspforge), else `graspforge` on PATH."""
    here = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    for candidate in (explicit, os.environ.get("GRASPFORGE"), os.path.join(here, "build", "bin", "graspforge"),
                      shutil.which("graspforge")):
        if candidate and os.path.isfile(candidate) and os.access(candidate, os.X_OK):
            return candidate
    raise GraspforgeNotFound("graspforge binary not found (build it with `make build`, or give --graspforge / "
                        "$GRASPFORGE)")


def runtime_defaults(stage, graspforge=None):
    """The C++ runtime's option defaults of `stage` (`graspforge <stage> --print-defaults`), a dict by
    dotted key, so that baselines computed here use the runtime's own values rather than copies."""
    binary = find_graspforge(graspforge)
    out = subprocess.run([binary, stage, "--print-defaults"], check=True, capture_output=True, text=True).stdout
    return yaml.safe_load(out)


def nearest_indices(src, dst):
    """Source index of each destination pixel, sampled at pixel centres (same as the C++ runtime)."""
    return np.minimum((np.floor((np.arange(dst) + 0.5) * src / dst)).astype(np.int64), src - 1)


def visible_median_depth(depth, mask, depth_scale, mask_threshold=128):
    """The median depth (m) of the object's pixels with a reading, at full resolution: the median of the
    16-bit values (the mean of the two middle ones for an even count) times depth_scale
    (gf::VisibleMedianDepth). The reference of the contract robust to camera distance."""
    d = depth[(mask >= mask_threshold) & (depth > 0)]
    if d.size == 0:
        raise ValueError("no object pixel has a depth reading")
    return float(np.median(d.astype(np.float64))) * depth_scale


def translation_reference(s, depth, mask, mask_threshold=128):
    """The point (camera frame of sample `s`) a "visible_median_depth" GPNet translation is relative to
    (gf::GpnetTranslationReference): the ray through the image centre at the visible median depth."""
    intr = s["intrinsics"]
    z = visible_median_depth(depth, mask, s["depth_scale"], mask_threshold)
    return z * np.array([((intr["width"] - 1) / 2.0 - intr["cx"]) / intr["fx"],
                         ((intr["height"] - 1) / 2.0 - intr["cy"]) / intr["fy"], 1.0])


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
        if spec.get("depth_reference", "none") == "visible_median":
            v = v - visible_median_depth(depth, mask, depth_scale, spec.get("mask_threshold", 128))
        valid = m & (d > 0)
    else:
        raise ValueError(spec["source"])
    out = np.where(valid, (v - spec["offset"]) / spec["divisor"], spec["background"])
    return out.astype(np.float32)[None]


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
    return label12_target(s, "view")


def label12_target(s, frame, reference_cam=None):
    """What GPNet regresses for sample `s`: its label T_cam_grasp in `frame` ("view": R_view_cam ·, or
    "cam"), the translation taken relative to `reference_cam` (translation_reference; None: absolute).
    gf::GpnetGraspInCamera inverts it."""
    R = view_rotation(s["intrinsics"]) if frame == "view" else np.eye(3)
    y = np.asarray(s["label12"], dtype=np.float64)
    t = y[:3] if reference_cam is None else y[:3] - np.asarray(reference_cam, dtype=np.float64)
    t, Rl = R @ t, R @ y[3:].reshape(3, 3)
    return list(np.concatenate([t, Rl.reshape(-1)]))


def input_specs_from_data(samples, size, background=0.0, images=None, depth_reference="none"):
    """Contract input specs with normalisation from the masked pixels of (up to 200 of) the training
    samples, spread over the whole list. `background` is the value of pixels off the object, in
    normalised units (0 = the object's mean value; far outside the object's values, the silhouette
    stands out). `depth_reference` "visible_median": the depth input relative to each image's
    visible_median_depth (its offset/divisor then those of the relative depths)."""
    pick = np.unique(np.linspace(0, len(samples) - 1, min(len(samples), 200)).astype(np.int64))
    gv, dv = [], []
    for i in pick:
        s = samples[i]
        g, d, m = images[i] if images is not None else (read_png(s["_gray"]), read_png(s["_depth"]),
                                                        read_png(s["_mask"]))
        sel = m >= 128
        gv.append(g[sel].astype(np.float64) / 255.0)
        dd = d[sel & (d > 0)].astype(np.float64) * s["depth_scale"]
        if depth_reference == "visible_median":
            dd = dd - visible_median_depth(d, m, s["depth_scale"])
        dv.append(dd)
    gv, dv = np.concatenate(gv), np.concatenate(dv)
    common = {"height": size, "width": size, "resize": "nearest", "mask_threshold": 128,
              "background": float(background)}
    return [dict(name="gray", source="gray", offset=float(gv.mean()), divisor=float(max(gv.std(), 1e-3)),
                 **common),
            dict(name="depth", source="depth", offset=float(dv.mean()), divisor=float(max(dv.std(), 1e-3)),
                 **common, depth_reference=depth_reference)]


# The labels options that frame a label crop (gf::CropOptions, LabelsOptions::Serialize's names).
LABEL_CROP_KEYS = ("size", "crop_margin", "depth_scale", "depth_discontinuity_m")


def labels_folder(s):
    """The labels folder sample `s`'s images were written in (`images/<kind>/<file>` under it)."""
    return os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(s["_gray"]))))


def label_crop(samples):
    """The label crop `samples` were made with, for the contract's "crop" key (gf::NetContract::crop:
    what `infer --raw` makes of a raw camera frame): the labels options size, crop_margin, depth_scale
    and depth_discontinuity_m of each sample's labels folder (its labels.options.yaml, the resolved
    options `labels` wrote). Returns (crop, None), or (None, why) when a folder has no options file
    (images that are not label crops, such as scripts/make_fixture_labels.py's), or the folders or the
    samples disagree with them: then the contract declares no crop and the runtime uses its defaults."""
    crops = {}
    for s in samples:
        folder = labels_folder(s)
        if folder not in crops:
            path = os.path.join(folder, "labels.options.yaml")
            if not os.path.isfile(path):
                return None, f"{path}: no such file (not label crops?)"
            with open(path) as f:
                opts = yaml.safe_load(f) or {}
            missing = [k for k in LABEL_CROP_KEYS if k not in opts]
            if missing:
                return None, f"{path}: no {', '.join(missing)}"
            crops[folder] = {"size": int(opts["size"]), "crop_margin": float(opts["crop_margin"]),
                             "depth_scale": float(opts["depth_scale"]),
                             "depth_discontinuity_m": float(opts["depth_discontinuity_m"])}
        c = crops[folder]
        intr = s["intrinsics"]
        if (int(intr["width"]), int(intr["height"])) != (c["size"], c["size"]) or s["depth_scale"] != c["depth_scale"]:
            return None, f"{s['id']}: its image is not a crop of {folder}'s size {c['size']} and depth_scale"
    distinct = {json.dumps(c, sort_keys=True) for c in crops.values()}
    if len(distinct) != 1:
        return None, "the labels folders were made with different crops: " + "; ".join(sorted(distinct))
    return next(iter(crops.values())), None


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
