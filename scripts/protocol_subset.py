#!/usr/bin/env python3
"""The paper's evaluation protocol as a manifest: the camera views (unaugmented samples) of the held-out
object and the held-out views of the training objects.

  scripts/protocol_subset.py --manifest DATASET/manifest.jsonl --out OUT/protocol.jsonl [--splits test,val]

With a `labels` dataset from RIG=bigbird_5x_carmine (600 views an object, val_fraction 0.1) this is the
paper's protocol: all 600 views of the sugar box (split test) and 60 held-out views of each training box
(split val), 840 samples; `graspforge evaluate --labels OUT/protocol.jsonl --split test,val` evaluates
them. The augmented samples are left out: they are training material (re-rendered crops, noise), not
views a camera took. Samples keep their manifest order; a line is copied byte for byte when the output
lies beside the manifest, otherwise its file paths are rewritten relative to the output's folder.
Standard library only (plain python3, as the dataset recipes use).
"""
import argparse
import json
import os
import sys

# The manifest fields that are paths relative to the manifest's folder (docs/formats.md).
PATH_FIELDS = ("gray", "depth", "mask", "mesh", "srnet_target", "contact_sheet")


def protocol_lines(manifest, splits, out_dir):
    base = os.path.dirname(os.path.abspath(manifest))
    same_dir = os.path.realpath(base) == os.path.realpath(out_dir)
    out = []
    with open(manifest) as f:
        for lineno, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                s = json.loads(line)
                augmented = s["augmentation"]["augmented"]
                split = s["split"]
            except (ValueError, KeyError, TypeError) as e:
                raise SystemExit(f"error: {manifest}:{lineno}: malformed sample ({e})")
            if split not in splits or augmented:
                continue
            if not same_dir:
                for key in PATH_FIELDS:
                    if isinstance(s.get(key), str) and not os.path.isabs(s[key]):
                        s[key] = os.path.relpath(os.path.join(base, s[key]), out_dir)
                line = json.dumps(s, sort_keys=True, separators=(",", ":")) + "\n"
            out.append((s, line if line.endswith("\n") else line + "\n"))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manifest", required=True, help="the dataset's manifest.jsonl (labels merge)")
    ap.add_argument("--out", required=True, help="the protocol manifest to write")
    ap.add_argument("--splits", default="test,val", help="splits whose views are kept, comma-separated")
    args = ap.parse_args()
    splits = [x for x in args.splits.split(",") if x]
    out_dir = os.path.dirname(os.path.abspath(args.out))
    picked = protocol_lines(args.manifest, splits, out_dir)
    if not picked:
        raise SystemExit(f"error: {args.manifest}: no unaugmented samples in splits {','.join(splits)}")
    counts = {}
    for s, _ in picked:
        key = (s["split"], s.get("object", ""))
        counts[key] = counts.get(key, 0) + 1
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        f.writelines(line for _, line in picked)
    os.replace(tmp, args.out)
    sys.stderr.write(f"protocol: {len(picked)} views (" + ", ".join(
        f"{o} {n} {sp}" for (sp, o), n in sorted(counts.items(), key=lambda kv: (splits.index(kv[0][0]), kv[0][1])))
        + f") -> {args.out}\n")


if __name__ == "__main__":
    main()
