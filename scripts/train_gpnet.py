#!/usr/bin/python3
"""Train GPNet (Yang et al.) on graspforge labels and export the ONNX weights contract.

  scripts/train_gpnet.py --labels DATASET/*/labels/manifest.jsonl --out weights/ [--arch resnet18]
      [--device cuda] [--epochs N] [--resume] [--tiny | --preset cpu]

Writes OUT/gpnet.onnx, OUT/gpnet.json (the contract, docs/weights.md), OUT/gpnet.reference.json (saved
inputs and PyTorch outputs for the C++ check), OUT/gpnet.log.json and OUT/gpnet.ckpt.pt.
"""
import json
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import graspforge_nets as gn  # noqa: E402


# --tiny (CI, docs/weights.md): the tiny trunk at 32x32, a fixed budget of 1,000 steps with cosine
# decay, validation only at the end, and heavy dropout on the embedding: with four training objects a
# network otherwise learns which box it sees and extrapolates badly to a held-out one (measured
# leaving one training object out, docs/weights.md).
TINY = {"size": 32, "batch": 32, "lr": 2e-3, "lr_schedule": "cosine", "epochs": 1000, "max_steps": 1000,
        "validate_every": 0}
TINY_DROPOUT, TINY_LAMBDA_R = 0.8, 0.001
# --preset cpu (`make reproduce`, docs/weights.md): ResNet-18 trunks at 64x64 (96 px cost 2-2.5x a step
# for the same budget), a fixed step budget sized so that GPNet and SRNet, side by side with one thread
# each, train on the protocol dataset within an hour on 2 cores; the tiny preset's regularisation (the
# same four training boxes, the same held-out one).
CPU = {"size": 64, "batch": 32, "lr": 1e-3, "lr_schedule": "cosine", "epochs": 1000, "max_steps": 1500,
       "validate_every": 0}
# --contract: the depth input's reference and label12's translation reference (docs/weights.md).
CONTRACTS = {"absolute": ("none", "none"), "relative": ("visible_median", "visible_median_depth")}


def main():
    ap = gn.common_args(__doc__.splitlines()[1])
    ap.add_argument("--lambda-t", type=float, default=1.0, help="weight of the translation loss (per m^2)")
    ap.add_argument("--lambda-r", type=float,
                    help="weight of the rotation loss (default 0.01; 0.001 with --tiny or --preset cpu)")
    ap.add_argument("--hidden", type=int, default=256, help="width of the first FC layer")
    ap.add_argument("--dropout", type=float,
                    help=f"dropout on the embedding (default 0; {TINY_DROPOUT} with --tiny or --preset cpu)")
    ap.add_argument("--label-frame", choices=("view", "cam"), default="view",
                    help="frame of the regressed pose: view (the camera turned to look through the image "
                         "centre, which a crop's pixels determine) or cam (docs/weights.md)")
    ap.add_argument("--contract", choices=tuple(CONTRACTS), default="absolute",
                    help="input and output relative to the visible object's median depth (relative: robust to "
                         "the camera's distance) or absolute (weights before it) (docs/weights.md)")
    ap.add_argument("--grasp-symmetry", choices=("half-turn", "none"), default="half-turn",
                    help="rotation loss and error against the nearer of the label and its half turn about the "
                         "approach axis (the same parallel-jaw grasp), or the label alone")
    ap.add_argument("--check-baseline", action="store_true",
                    help="exit 1 unless the final test figures beat the baselines: translation below the Naive "
                         "proposal's, rotation below the best constant rotation's (CI)")
    ap.add_argument("--graspforge", help="the graspforge binary, whose `infer` defaults place the Naive baseline "
                                         "[default: $GRASPFORGE, build/bin/graspforge, or PATH]")
    args = ap.parse_args()
    try:
        naive = gn.runtime_defaults("infer", args.graspforge)
    except gn.GraspforgeNotFound as e:
        sys.stderr.write(f"error: {e}\n")
        raise SystemExit(3)
    train, val, test = gn.setup(args, TINY, cpu_preset=CPU)
    preset = args.tiny or args.preset == "cpu"
    if args.dropout is None:
        args.dropout = TINY_DROPOUT if preset else 0.0
    if args.lambda_r is None:
        args.lambda_r = TINY_LAMBDA_R if preset else 0.01
    half_turn = args.grasp_symmetry == "half-turn"
    t0 = time.time()
    images = gn.load_images(train)
    depth_reference, t_reference = CONTRACTS[args.contract]
    specs = gn.input_specs_from_data(train, args.size, args.background, images, depth_reference)
    ds_args = {"label_frame": args.label_frame, "translation_reference_kind": t_reference}
    train_ds = gn.LabelsDataset(train, specs, images=images, **ds_args)
    del images
    test_ds = gn.LabelsDataset(test, specs, **ds_args)
    val_ds = gn.LabelsDataset(val, specs, **ds_args) if val else None
    labels = train_ds.labels
    std = labels.std(0).clamp_min(1e-2) if len(labels) > 1 else torch.ones(12)
    model = gn.GPNet(args.arch, args.hidden, labels.mean(0), std, args.dropout)
    # The rotation baseline: the best constant rotation (the training labels' mean, half-turn aware),
    # what a network that ignores its input learns (demo dataset, sugar box: 50.8 deg; tiny GPNet 21 deg).
    const_R = gn.mean_rotation(labels[:, 3:].double().numpy(), half_turn)
    const_err = {split: float(np.median(gn.rotation_errors_deg(np.tile(const_R.reshape(1, 9), (len(ds), 1)),
                                                                ds.labels[:, 3:].double().numpy(), half_turn)))
                 for split, ds in (("test", test_ds), ("val", val_ds)) if ds is not None and len(ds)}
    naive_rng = np.random.default_rng(args.seed)
    naive_t = lambda s: gn.naive_translation(s, naive_rng, naive["naive_height_m"], naive["naive_offset_m"])  # noqa: E731
    naive_err = {split: [float(np.linalg.norm(naive_t(s) - np.asarray(s["label12"][:3]))) for s in ss]
                 for split, ss in (("test", test), ("val", val))}
    if not args.quiet:
        sys.stderr.write(f"gpnet: {len(train)} train, {len(val)} val, {len(test)} test samples read in "
                         f"{time.time() - t0:.1f} s\n")

    def step_loss(m, batch, gen):
        return gn.gpnet_loss(m(*batch["inputs"]), batch["label12"], args.lambda_t, args.lambda_r, half_turn).mean()

    dev = torch.device(args.device)

    def figures(m, ds, split):
        def one(p, b):
            loss = gn.gpnet_loss(p, b["label12"], args.lambda_t, args.lambda_r, half_turn)
            return p.cpu().double().numpy(), b["label12"].cpu().double().numpy(), loss.cpu().numpy()
        parts = gn.batched(m, ds, one, dev)
        p, y, loss = (np.concatenate([q[k] for q in parts]) for k in range(3))
        te = np.linalg.norm(p[:, :3] - y[:, :3], axis=1)
        re = gn.rotation_errors_deg(p[:, 3:], y[:, 3:], half_turn)
        return {f"{split}_loss": float(np.mean(loss)), f"{split}_median_t_err_m": float(np.median(te)),
                f"{split}_median_r_err_deg": float(np.median(re))}

    def validate(m):
        out = figures(m, test_ds, "test")
        out["naive_median_t_err_m"] = float(np.median(naive_err["test"]))
        out["const_median_r_err_deg"] = const_err.get("test", float("nan"))
        if val_ds is not None:
            out.update(figures(m, val_ds, "val"))
            out["val_naive_median_t_err_m"] = float(np.median(naive_err["val"]))
            out["val_const_median_r_err_deg"] = const_err.get("val", float("nan"))
        return out

    t1 = time.time()
    log = gn.fit(args, "gpnet", model, train_ds, step_loss, validate)
    train_s = time.time() - t1

    onnx_path = os.path.join(args.out, "gpnet.onnx")
    gn.export_onnx(model, onnx_path, specs, "label12")
    contract = {
        "graspforge_weights": gn.CONTRACT_VERSION, "model": "gpnet", "onnx": "gpnet.onnx", "arch": args.arch,
        "inputs": specs,
        "output": {"name": "label12", "size": 12, "frame": args.label_frame, "units": "m",
                   "layout": "tx ty tz r00 r01 r02 r10 r11 r12 r20 r21 r22",
                   **({"translation_reference": t_reference, "reference_mask_threshold": 128}
                      if t_reference != "none" else {})},
        "training": {"epochs": len(log), "steps": log[-1]["steps"] if log else 0, "seed": args.seed,
                     "lambda_t": args.lambda_t, "lambda_r": args.lambda_r, "dropout": args.dropout,
                     "label_frame": args.label_frame, "grasp_symmetry": args.grasp_symmetry,
                     "contract": args.contract,
                     "train_samples": len(train), "val_samples": len(val), "test_samples": len(test),
                     "final": log[-1] if log else {}},
    }
    # The label crop the training images are (infer --raw makes it of a raw frame; docs/weights.md).
    crop, why = gn.label_crop(train)
    if crop:
        contract["crop"] = crop
    elif not args.quiet:
        sys.stderr.write(f"train_gpnet: the contract declares no label crop ({why})\n")
    gn.write_contract(os.path.join(args.out, "gpnet.json"), contract)
    refs = []
    with torch.no_grad():
        for i, (s, x) in enumerate(gn.reference_inputs(test_ds, args.reference_count)):
            y = model(*x)
            refs.append({"id": s["id"], "manifest": os.path.relpath(s["_manifest"], os.path.abspath(args.out)),
                         "inputs": {sp["name"]: gn.flat(t) for sp, t in zip(specs, x)},
                         "output": gn.flat(y)})
            if t_reference != "none":
                refs[-1]["translation_reference_cam"] = [float(v) for v in test_ds.references[i]]
    gn.atomic_write(os.path.join(args.out, "gpnet.reference.json"), json.dumps({"samples": refs}) + "\n")
    gn.atomic_write(os.path.join(args.out, "gpnet.log.json"), json.dumps(log, indent=1) + "\n")
    f = log[-1] if log else {}
    nan = float("nan")
    val_note = (f"; val {f['val_median_t_err_m'] * 1000:.1f} mm (naive {f['val_naive_median_t_err_m'] * 1000:.1f} mm)"
                if "val_median_t_err_m" in f else "")
    print(f"train_gpnet: {args.arch} {args.size}px, {f.get('steps', 0)} steps in {train_s:.0f} s "
          f"({time.time() - t0:.0f} s in all), test median translation error "
          f"{f.get('test_median_t_err_m', nan) * 1000:.1f} mm (naive "
          f"{f.get('naive_median_t_err_m', nan) * 1000:.1f} mm), rotation "
          f"{f.get('test_median_r_err_deg', nan):.1f} deg (constant {f.get('const_median_r_err_deg', nan):.1f} deg)"
          f"{val_note} -> {onnx_path}")

    if args.check_baseline:
        failures = check_baseline(f)
        for why in failures:
            sys.stderr.write(f"error: {why}\n")
        if failures:
            raise SystemExit(1)


def check_baseline(f):
    """The --check-baseline criteria on the final figures `f`: the test median translation error below
    the Naive proposal's, and the test median rotation error below the best constant rotation's.
    Returns the reasons it fails (empty when it passes); a missing figure fails."""
    failures = []
    if not f.get("test_median_t_err_m", float("inf")) < f.get("naive_median_t_err_m", float("-inf")):
        failures.append("GPNet median translation error is not below the Naive proposal's")
    if not f.get("test_median_r_err_deg", float("inf")) < f.get("const_median_r_err_deg", float("-inf")):
        failures.append("GPNet median rotation error is not below the best constant rotation's")
    return failures


if __name__ == "__main__":
    main()
