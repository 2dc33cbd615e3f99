#!/usr/bin/python3
"""Train SRNet (a Higher-Order Function network) on graspforge labels and export the ONNX contract.

  scripts/train_srnet.py --labels DATASET/*/labels/manifest.jsonl --out weights/ [--arch resnet18]
      [--frame obj|cam] [--mlp 3,56,56,56,3] [--device cuda] [--resume] [--tiny | --preset cpu]

Targets: each sample's `srnet_target` (object-frame points, .npy/.ply/.bin) from the manifest, else
points sampled on the object's mesh (<manifest dir>/../mesh.ply, or --mesh). Writes OUT/srnet.onnx,
OUT/srnet.json (contract with the θ layout), OUT/srnet.reference.json, OUT/srnet.log.json.
"""
import json
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import graspforge_nets as gn  # noqa: E402


# --tiny (CI, docs/weights.md): the tiny trunk at 32x32, 512 sphere points, a fixed step budget with
# cosine decay, validation only at the end.
TINY = {"size": 32, "batch": 32, "lr": 2e-3, "lr_schedule": "cosine", "epochs": 1000, "max_steps": 600,
        "validate_every": 0, "warmup_steps": 0}
# --preset cpu (`make reproduce`, docs/weights.md): a ResNet-18 trunk at 64x64 and 512 sphere points (the
# Chamfer matrices are half of a step's time at 1,024), a fixed step budget: see train_gpnet.py.
CPU = {"size": 64, "batch": 32, "lr": 1e-3, "lr_schedule": "cosine", "epochs": 1000, "max_steps": 2000,
       "validate_every": 0}
# Every run but --tiny (kept as CI and the committed fixtures were trained): the head starts at zero
# around the fitted mean shape, its output scaled by HEAD_GAIN, and the learning rate warms up. Without
# them the ResNet-18 SRNet blew up in its first epoch and ended worse than a sphere (docs/weights.md).
NOT_TINY = {"warmup_steps": 100}
HEAD_GAIN = 0.02
MEAN_SHAPE_STEPS = 300


def resolve(argv=None):
    """The arguments with the presets filled in, the MLP layers, and the train, val and test samples."""
    ap = gn.common_args(__doc__.splitlines()[1])
    ap.add_argument("--frame", default="obj", choices=["obj", "cam"],
                    help="frame of the reconstruction (obj as the paper)")
    ap.add_argument("--mlp", default="3,56,56,56,3", help="mapping MLP layer sizes (3,...,3); "
                    "the default has 6,779 parameters, as the HOF paper's smallest")
    ap.add_argument("--points", type=int, default=1024,
                    help="sphere points per sample and step (at most 512 with --tiny or --preset cpu)")
    ap.add_argument("--target-points", type=int, default=2048, help="target points kept per sample")
    ap.add_argument("--eval-points", type=int, default=1024,
                    help="sphere points and target points per sample when validating")
    ap.add_argument("--mesh", default="", help="mesh (PLY) to sample targets from when the manifest has none")
    ap.add_argument("--head-gain", type=float,
                    help=f"factor on the θ head's output, which then starts at zero around the fitted mean "
                         f"shape (default {HEAD_GAIN}; with --tiny the head of old: small random weights, no "
                         "factor, no mean shape)")
    ap.add_argument("--mean-shape-steps", type=int,
                    help=f"Adam steps fitting the base θ to the training targets before training (default "
                         f"{MEAN_SHAPE_STEPS}; 0 with --tiny)")
    ap.add_argument("--check-baseline", action="store_true",
                    help="exit 1 unless the final test figure beats the baseline (CI)")
    args = ap.parse_args(argv)
    layers = [int(x) for x in args.mlp.split(",")]
    if layers[0] != 3 or layers[-1] != 3 or len(layers) < 2:
        raise SystemExit("error: --mlp must start and end with 3")
    if args.tiny or args.preset == "cpu":
        args.points = min(args.points, 512)
    train, val, test = gn.setup(args, TINY, defaults=NOT_TINY, cpu_preset={**NOT_TINY, **CPU})
    if args.head_gain is None and not args.tiny:
        args.head_gain = HEAD_GAIN
    if args.mean_shape_steps is None:
        args.mean_shape_steps = 0 if args.tiny else MEAN_SHAPE_STEPS
    return args, layers, (train, val, test)


def make_model(args, layers, train_ds):
    """SRNet as `args` say, its base θ fitted to the mean shape unless --tiny or resuming. Returns the model
    and the mean shape's training Chamfer (m², None when not fitted)."""
    model = gn.SRNet(args.arch, layers, head_gain=args.head_gain)
    if args.frame == "cam":
        # camera-frame outputs are far from the origin: start the mean shape at the mean centroid
        c = torch.stack([t.mean(0) for t in train_ds.targets]).mean(0)
        n_last = layers[-1]
        with torch.no_grad():
            model.theta_base[0, -n_last:] += c
    mean_shape_cd = None
    resuming = args.resume and os.path.isfile(os.path.join(args.out, "srnet.ckpt.pt"))
    if args.mean_shape_steps and not resuming:  # a resumed run loads its base θ from the checkpoint
        t2 = time.time()
        mean_shape_cd = gn.fit_mean_shape(model, train_ds.targets, args.mean_shape_steps, args.points,
                                          seed=args.seed)
        if not args.quiet:
            sys.stderr.write(f"srnet: mean shape fitted in {time.time() - t2:.1f} s, Chamfer "
                             f"{mean_shape_cd * 1e6:.0f} mm^2\n")
    return model, mean_shape_cd


def make_step_loss(args, layers):
    """The training loss of a batch: Chamfer of f_θ(fresh sphere points) to a fresh subset of the targets."""
    def step_loss(m, batch, gen):
        theta = m(*batch["inputs"])
        pts = gn.sphere_points(theta.shape[0], args.points, gen).to(theta.device)
        tgt = batch["target"]
        if tgt.shape[1] > args.points:  # a fresh subset of the targets too: the cost is points x targets
            sel = torch.randperm(tgt.shape[1], generator=gen)[:args.points].to(tgt.device)
            tgt = tgt[:, sel]
        return gn.chamfer(gn.hof_apply(theta, pts, layers), tgt).mean()
    return step_loss


def sphere_chamfer(targets, eval_pts, ne):
    """Chamfer of a sphere with each target's centroid and RMS radius (targets N x P x 3, the first ne
    points compared): the object-sized baseline."""
    c = targets.mean(1, keepdim=True)
    r = (targets - c).norm(dim=2).pow(2).mean(1).sqrt()
    out = []
    for a in range(0, len(targets), 16):
        sph = eval_pts * r[a:a + 16, None, None] + c[a:a + 16]
        out.append(gn.chamfer(sph, targets[a:a + 16, :ne]))
    return torch.cat(out).numpy()


def chamfers(model, ds, layers, eval_pts, ne, dev):
    """Each sample's Chamfer distance (m²) of f_θ(eval_pts) to its first ne target points (eval mode)."""
    def one(theta, b):
        y = gn.hof_apply(theta, eval_pts.to(dev).expand(theta.shape[0], -1, -1), layers)
        return gn.chamfer(y, b["target"][:, :ne]).cpu().numpy()
    return np.concatenate(gn.batched(model, ds, one, dev, size=16))


def main():
    args, layers, (train, val, test) = resolve()
    t0 = time.time()
    try:
        tr_t = gn.srnet_targets(train, args.target_points, args.mesh or None, args.seed)
        te_t = gn.srnet_targets(test, args.target_points, args.mesh or None, args.seed + 1)
        va_t = gn.srnet_targets(val, args.target_points, args.mesh or None, args.seed + 2) if val else None
    except gn.ManifestError as e:
        sys.stderr.write(f"error: {e}\n")
        raise SystemExit(3)
    images = gn.load_images(train)
    specs = gn.input_specs_from_data(train, args.size, args.background, images)
    train_ds = gn.LabelsDataset(train, specs, tr_t, args.frame, images=images)
    del images
    test_ds = gn.LabelsDataset(test, specs, te_t, args.frame)
    val_ds = gn.LabelsDataset(val, specs, va_t, args.frame) if val else None
    if not args.quiet:
        sys.stderr.write(f"srnet: {len(train)} train, {len(val)} val, {len(test)} test samples read in "
                         f"{time.time() - t0:.1f} s\n")
    model, mean_shape_cd = make_model(args, layers, train_ds)
    step_loss = make_step_loss(args, layers)

    dev = torch.device(args.device)
    eval_gen = torch.Generator().manual_seed(12345)
    eval_pts = gn.sphere_points(1, args.eval_points, eval_gen)
    ne = min(args.eval_points, args.target_points)  # targets are random picks: the first ne are too

    sphere_cd = {"test": sphere_chamfer(test_ds.targets, eval_pts, ne),
                 "val": sphere_chamfer(val_ds.targets, eval_pts, ne) if val_ds is not None else None}

    def figures(m, ds, split):
        cd = chamfers(m, ds, layers, eval_pts, ne, dev)
        return {f"{split}_chamfer_m2": float(np.mean(cd)), f"{split}_median_chamfer_m2": float(np.median(cd)),
                f"{split}_sphere_median_chamfer_m2": float(np.median(sphere_cd[split]))}

    def validate(m):
        out = figures(m, test_ds, "test")
        out["sphere_median_chamfer_m2"] = out.pop("test_sphere_median_chamfer_m2")
        if val_ds is not None:
            out.update(figures(m, val_ds, "val"))
        return out

    t1 = time.time()
    log = gn.fit(args, "srnet", model, train_ds, step_loss, validate)
    train_s = time.time() - t1

    onnx_path = os.path.join(args.out, "srnet.onnx")
    gn.export_onnx(model, onnx_path, specs, "theta")
    n_theta = gn.mlp_param_count(layers)
    contract = {
        "graspforge_weights": gn.CONTRACT_VERSION, "model": "srnet", "onnx": "srnet.onnx", "arch": args.arch,
        "inputs": specs,
        "output": {"name": "theta", "size": n_theta, "frame": args.frame, "units": "m"},
        "mlp": {"layers": layers, "activation": "relu", "final_activation": "none",
                "layout": "per layer: weights out x in row-major, then biases",
                "input": "points uniform on the unit sphere", "points": 2048},
        "training": {"epochs": len(log), "steps": log[-1]["steps"] if log else 0, "seed": args.seed,
                     "points": args.points, "train_samples": len(train), "val_samples": len(val),
                     "test_samples": len(test), "final": log[-1] if log else {}},
    }
    # The label crop the training images are (infer --raw makes it of a raw frame; docs/weights.md).
    crop, why = gn.label_crop(train)
    if crop:
        contract["crop"] = crop
    elif not args.quiet:
        sys.stderr.write(f"train_srnet: the contract declares no label crop ({why})\n")
    if args.head_gain is not None:  # --tiny's contract stays as it was
        contract["training"].update({"head_gain": args.head_gain, "warmup_steps": args.warmup_steps,
                                     "mean_shape_steps": args.mean_shape_steps,
                                     "mean_shape_chamfer_m2": mean_shape_cd})
    gn.write_contract(os.path.join(args.out, "srnet.json"), contract)
    refs = []
    ref_pts = gn.sphere_points(1, 64, torch.Generator().manual_seed(7))
    with torch.no_grad():
        for s, x in gn.reference_inputs(test_ds, args.reference_count):
            theta = model(*x)
            refs.append({"id": s["id"], "manifest": os.path.relpath(s["_manifest"], os.path.abspath(args.out)),
                         "inputs": {sp["name"]: gn.flat(t) for sp, t in zip(specs, x)},
                         "output": gn.flat(theta), "sphere_points": gn.flat(ref_pts),
                         "mapped_points": gn.flat(gn.hof_apply(theta, ref_pts, layers))})
    gn.atomic_write(os.path.join(args.out, "srnet.reference.json"), json.dumps({"samples": refs}) + "\n")
    gn.atomic_write(os.path.join(args.out, "srnet.log.json"), json.dumps(log, indent=1) + "\n")
    f = log[-1] if log else {}
    nan = float("nan")
    val_note = (f"; val {f['val_median_chamfer_m2'] * 1e6:.1f} mm^2 (sphere "
                f"{f['val_sphere_median_chamfer_m2'] * 1e6:.1f} mm^2)" if "val_median_chamfer_m2" in f else "")
    print(f"train_srnet: {args.arch} {args.size}px, MLP {args.mlp} ({n_theta} parameters), {f.get('steps', 0)} "
          f"steps in {train_s:.0f} s ({time.time() - t0:.0f} s in all), test median Chamfer "
          f"{f.get('test_median_chamfer_m2', nan) * 1e6:.1f} mm^2 (sphere "
          f"{f.get('sphere_median_chamfer_m2', nan) * 1e6:.1f} mm^2){val_note} -> {onnx_path}")

    if args.check_baseline and not (f.get("test_median_chamfer_m2", float("inf")) < f.get("sphere_median_chamfer_m2", 0.0)):
        sys.stderr.write("error: SRNet median Chamfer distance is not below an object-sized sphere's\n")
        raise SystemExit(1)


if __name__ == "__main__":
    main()
