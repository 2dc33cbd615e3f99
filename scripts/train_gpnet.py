#!/usr/bin/python3
"""Train GPNet (Yang et al.) on graspforge labels and export the ONNX weights contract.

  scripts/train_gpnet.py --labels DATASET/*/labels/manifest.jsonl --out weights/ [--arch resnet18]
      [--device cuda] [--epochs N] [--resume] [--tiny]

Writes OUT/gpnet.onnx, OUT/gpnet.json (the contract, docs/weights.md), OUT/gpnet.reference.json (saved
inputs and PyTorch outputs for the C++ check), OUT/gpnet.log.json and OUT/gpnet.ckpt.pt.
"""
import json
import os
import sys

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import graspforge_nets as gn  # noqa: E402


def main():
    ap = gn.common_args(__doc__.splitlines()[1], default_epochs=30)
    ap.add_argument("--lambda-t", type=float, default=1.0, help="weight of the translation loss (per m^2)")
    ap.add_argument("--lambda-r", type=float, default=0.01, help="weight of the rotation loss")
    ap.add_argument("--hidden", type=int, default=256, help="width of the first FC layer")
    ap.add_argument("--check-baseline", action="store_true",
                    help="exit 1 unless the final test figure beats the baseline (CI)")
    args = ap.parse_args()
    if args.tiny and args.epochs == 30:
        args.epochs = 25
    train, test = gn.setup(args)
    specs = gn.input_specs_from_data(train, args.size)
    train_ds, test_ds = gn.LabelsDataset(train, specs), gn.LabelsDataset(test, specs)
    labels = torch.stack(train_ds.labels)
    std = labels.std(0).clamp_min(1e-2) if len(labels) > 1 else torch.ones(12)
    model = gn.GPNet(args.arch, args.hidden, labels.mean(0), std)
    naive_rng = np.random.default_rng(args.seed)
    naive_err = [float(np.linalg.norm(gn.naive_translation(s, naive_rng) - np.asarray(s["label12"][:3])))
                 for s in test]

    def step_loss(m, batch, gen):
        return gn.gpnet_loss(m(*batch["inputs"]), batch["label12"], args.lambda_t, args.lambda_r).mean()

    dev = torch.device(args.device)

    def validate(m):
        te, re, loss = [], [], []
        for i in range(len(test_ds)):
            x = [t.unsqueeze(0).to(dev) for t in test_ds.inputs[i]]
            y = test_ds.labels[i].unsqueeze(0).to(dev)
            p = m(*x)
            loss.append(float(gn.gpnet_loss(p, y, args.lambda_t, args.lambda_r)))
            p, y = p[0].cpu().numpy().astype(np.float64), y[0].cpu().numpy().astype(np.float64)
            te.append(np.linalg.norm(p[:3] - y[:3]))
            R = gn.nearest_rotation(p[3:].reshape(3, 3))
            c = (np.trace(R @ y[3:].reshape(3, 3).T) - 1) / 2
            re.append(np.degrees(np.arccos(np.clip(c, -1, 1))))
        return {"test_loss": float(np.mean(loss)), "test_median_t_err_m": float(np.median(te)),
                "test_median_r_err_deg": float(np.median(re)), "naive_median_t_err_m": float(np.median(naive_err))}

    log = gn.fit(args, "gpnet", model, train_ds, test_ds, step_loss, validate)

    onnx_path = os.path.join(args.out, "gpnet.onnx")
    gn.export_onnx(model, onnx_path, specs, "label12")
    contract = {
        "graspforge_weights": gn.CONTRACT_VERSION, "model": "gpnet", "onnx": "gpnet.onnx", "arch": args.arch,
        "inputs": specs,
        "output": {"name": "label12", "size": 12, "frame": "cam", "units": "m",
                   "layout": "tx ty tz r00 r01 r02 r10 r11 r12 r20 r21 r22"},
        "training": {"epochs": len(log), "seed": args.seed, "lambda_t": args.lambda_t,
                     "lambda_r": args.lambda_r, "train_samples": len(train), "test_samples": len(test),
                     "final": log[-1] if log else {}},
    }
    gn.write_contract(os.path.join(args.out, "gpnet.json"), contract)
    refs = []
    with torch.no_grad():
        for s, x in gn.reference_inputs(test_ds, args.reference_count):
            y = model(*x)
            refs.append({"id": s["id"], "manifest": os.path.relpath(s["_manifest"], os.path.abspath(args.out)),
                         "inputs": {sp["name"]: gn.flat(t) for sp, t in zip(specs, x)},
                         "output": gn.flat(y)})
    gn.atomic_write(os.path.join(args.out, "gpnet.reference.json"), json.dumps({"samples": refs}) + "\n")
    gn.atomic_write(os.path.join(args.out, "gpnet.log.json"), json.dumps(log, indent=1) + "\n")
    f = log[-1] if log else {}
    print(f"train_gpnet: {args.arch} {args.size}px, {len(log)} epochs, test median translation error "
          f"{f.get('test_median_t_err_m', float('nan')) * 1000:.1f} mm (naive "
          f"{f.get('naive_median_t_err_m', float('nan')) * 1000:.1f} mm), rotation "
          f"{f.get('test_median_r_err_deg', float('nan')):.1f} deg, {f.get('steps_per_s', 0):.2f} steps/s "
          f"-> {onnx_path}")

    if args.check_baseline and not (f.get("test_median_t_err_m", float("inf")) < f.get("naive_median_t_err_m", 0.0)):
        sys.stderr.write("error: GPNet median translation error is not below the Naive proposal's\n")
        raise SystemExit(1)


if __name__ == "__main__":
    main()
