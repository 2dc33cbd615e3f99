"""The training loop shared by train_gpnet.py and train_srnet.py: arguments and presets, seeding,
checkpoints with --resume, progress, atomic writes."""
import argparse
import ctypes
import math
import os
import random
import sys
import time

import numpy as np
import torch

from .data import ManifestError, read_manifests
from .files import atomic_torch_save, atomic_write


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
    ap.add_argument("--warmup-steps", type=int,
                    help="learning rate rising linearly from 0 over the first N steps (default 0; the SRNet "
                         "CPU preset 100)")
    ap.add_argument("--validate-every", type=int,
                    help="validate every N epochs (0 = only after the last; default 1)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=0,
                    help="torch CPU threads (0 = all cores; 1 with --tiny or --preset cpu, robust on shared "
                         "machines)")
    ap.add_argument("--device", default="cpu", help="cpu or cuda")
    ap.add_argument("--resume", action="store_true", help="continue from OUT/<net>.ckpt.pt")
    ap.add_argument("--max-steps", type=int, help="stop after this many steps (0 = no limit)")
    ap.add_argument("--tiny", action="store_true",
                    help="CI preset: tiny trunk, small inputs, a fixed step budget (docs/weights.md)")
    ap.add_argument("--preset", choices=["cpu"],
                    help="cpu: ResNet-18 trunks at 64x64, a fixed step budget that trains both networks on the "
                         "protocol dataset in under an hour on 2 cores, one thread each (docs/weights.md)")
    ap.add_argument("--quiet", action="store_true", help="no progress bar")
    ap.add_argument("--reference-count", type=int, default=2,
                    help="test samples whose inputs and outputs are saved for the C++ check")
    return ap


DEFAULTS = {"arch": "resnet34", "size": 128, "epochs": 30, "batch": 16, "lr": 1e-3, "lr_schedule": "const",
            "background": 0.0, "validate_every": 1, "max_steps": 0, "warmup_steps": 0}


def resolve_manifests(paths):
    out = []
    for p in paths:
        if os.path.isdir(p):
            cand = os.path.join(p, "labels", "manifest.jsonl")
            out.append(cand if os.path.isfile(cand) else os.path.join(p, "manifest.jsonl"))
        else:
            out.append(p)
    return out


def setup(args, tiny_preset, defaults=None, cpu_preset=None):
    """Fills unset arguments (the script's `defaults` over DEFAULTS, or first `tiny_preset` with --tiny,
    `cpu_preset` with --preset cpu), seeds, threads; reads every split. Returns the train, val (maybe
    empty) and test samples."""
    if args.tiny and args.preset:
        raise SystemExit("error: --tiny and --preset exclude each other")
    preset = {"arch": "tiny", **tiny_preset} if args.tiny else \
        {"arch": "resnet18", **(cpu_preset or {})} if args.preset == "cpu" else {}
    for k, v in DEFAULTS.items():
        if getattr(args, k) is None:
            v = preset.get(k, (defaults or {}).get(k, v))
            setattr(args, k, v)
    # Two OpenMP threads on a 2-core machine others share were ~10x slower than one (docs/weights.md):
    # the presets run one thread each, and `make reproduce` trains the two networks side by side.
    threads = args.threads or (1 if args.tiny or args.preset else os.cpu_count() or 1)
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
    warmup = args.warmup_steps or 0
    if args.lr_schedule == "cosine" and not warmup:
        sched = torch.optim.lr_scheduler.LambdaLR(
            opt, lambda k: 0.5 * (1 + math.cos(math.pi * min(k, total_steps) / max(total_steps, 1))))
    elif warmup:
        cosine = args.lr_schedule == "cosine"
        sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda k: min(1.0, (k + 1) / warmup) * (
            0.5 * (1 + math.cos(math.pi * min(k, total_steps) / max(total_steps, 1))) if cosine else 1.0))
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
