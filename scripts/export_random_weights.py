#!/usr/bin/python3
"""Untrained GPNet and SRNet exported in the weights contract, for benchmarking the C++ runtime at
full size without a dataset; optionally times training steps.

  scripts/export_random_weights.py --out DIR [--arch resnet34] [--size 128] [--train-steps 3]

Prints one JSON line: {"gpnet_steps_per_s": ..., "srnet_steps_per_s": ..., "batch": ...}.
"""
import argparse
import json
import os
import sys
import time

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before torch: spinning OpenMP waits stall shared CPUs
import torch  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import graspforge_nets as gn  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--out", required=True)
    ap.add_argument("--arch", default="resnet34", choices=["resnet34", "resnet18", "tiny"])
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--mlp", default="3,56,56,56,3")
    ap.add_argument("--train-steps", type=int, default=0, help="time this many training steps (batch --batch)")
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    os.makedirs(args.out, exist_ok=True)
    common = {"height": args.size, "width": args.size, "resize": "nearest", "mask_threshold": 128, "background": 0.0}
    specs = [dict(name="gray", source="gray", offset=0.5, divisor=0.25, **common),
             dict(name="depth", source="depth", offset=0.5, divisor=0.1, **common)]
    layers = [int(x) for x in args.mlp.split(",")]
    gp = gn.GPNet(args.arch).eval()
    sr = gn.SRNet(args.arch, layers).eval()
    figures = {"batch": args.batch, "arch": args.arch, "size": args.size}
    if args.train_steps:
        for name, model in (("gpnet", gp), ("srnet", sr)):
            model.train()
            opt = torch.optim.Adam(model.parameters(), lr=1e-4)
            x = [torch.randn(args.batch, 1, args.size, args.size) for _ in specs]
            lab = torch.randn(args.batch, 12)
            tgt = torch.randn(args.batch, 1024, 3) * 0.05
            for i in range(args.train_steps + 1):
                if i == 1:
                    t0 = time.time()  # the first step warms up allocations
                opt.zero_grad()
                if name == "gpnet":
                    loss = gn.gpnet_loss(model(*x), lab, 1.0, 0.01).mean()
                else:
                    theta = model(*x)
                    loss = gn.chamfer(gn.hof_apply(theta, gn.sphere_points(args.batch, 1024), layers), tgt).mean()
                loss.backward()
                opt.step()
            figures[name + "_steps_per_s"] = args.train_steps / (time.time() - t0)
            model.eval()
    gn.export_onnx(gp, os.path.join(args.out, "gpnet.onnx"), specs, "label12")
    gn.write_contract(os.path.join(args.out, "gpnet.json"), {
        "graspforge_weights": 1, "model": "gpnet", "onnx": "gpnet.onnx", "arch": args.arch, "inputs": specs,
        "output": {"name": "label12", "size": 12, "frame": "view", "units": "m",
                   "layout": "tx ty tz r00 r01 r02 r10 r11 r12 r20 r21 r22"}})
    gn.export_onnx(sr, os.path.join(args.out, "srnet.onnx"), specs, "theta")
    gn.write_contract(os.path.join(args.out, "srnet.json"), {
        "graspforge_weights": 1, "model": "srnet", "onnx": "srnet.onnx", "arch": args.arch, "inputs": specs,
        "output": {"name": "theta", "size": gn.mlp_param_count(layers), "frame": "obj", "units": "m"},
        "mlp": {"layers": layers, "activation": "relu", "final_activation": "none",
                "layout": "per layer: weights out x in row-major, then biases", "points": 2048}})
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
