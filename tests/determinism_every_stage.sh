#!/bin/sh
# Every subcommand gives the same bytes at 1 and at 2 threads (issue 16): the dataset recipe (objects,
# render, segment, fuse, mesh, grasps, sim, exemplar, labels, labels merge, validate-labels) on two
# boxes, then infer, evaluate (every proposal, refinement and network), export acronym, import
# bigbird, export bop -> import bop, and report on its outputs. Each run writes to the same folder (so that paths inside outputs agree), which
# is then moved aside; the two are compared file by file.
#
# What may differ, and is taken out before comparing: the thread count in each <stage>.options.yaml's
# header line, and the measured times (infer's time_ms, evaluate's per-system times and the time
# column of report.md's errors table),
# which are wall-clock measurements, not results.
#   tests/determinism_every_stage.sh SOURCE_DIR BUILD_DIR PYTHON
set -eu
src=$1
build=$2
python=${3:-python3}
gf=$build/bin/graspforge
work=$build/determinism
rm -rf "$work"
mkdir -p "$work"
weights=$src/tests/fixtures/runtime/weights

run_all() {
  threads=$1
  out=$work/run
  rm -rf "$out"
  env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -C "$src/datasets/ycb-boxes" GRASPFORGE="$gf" OUT="$out" \
    THREADS="$threads" OBJECTS="cracker sugar" TEST_OBJECTS=sugar STEPS=8 STEP_DEG=45 GRASP_COUNT=8 AUGMENT=1 \
    > "$work/make_$threads.log" 2>&1 ||
    { cat "$work/make_$threads.log"; exit 1; }
  common="--seed 3 --threads $threads --quiet"
  sample=$(head -n 1 "$out/dataset/manifest.jsonl" | "$python" -c "import json,sys; print(json.load(sys.stdin)['id'])")
  "$gf" infer --labels "$out/dataset" --sample "$sample" --proposal gpnet --refine srnet+orient \
    --gpnet "$weights/gpnet.json" --srnet "$weights/srnet.json" --out "$out/infer/grasp.json" $common
  "$gf" evaluate --labels "$out/dataset" --split test,val --max-per-object 2 \
    --gpnet "$weights/gpnet.json" --srnet "$weights/srnet.json" \
    --set "proposals=[gpnet, naive, library, gpd]" --set "refines=[none, visible, srnet, library, srnet+orient]" \
    --out "$out/evaluate" $common
  "$gf" export acronym --grasps "$out/cracker/grasps.json" --sim "$out/cracker/sim.json" \
    --mesh "$out/cracker/mesh.ply" --base-offset-m 0.1 --out "$out/export/cracker.h5" $common
  # A BigBIRD layout written from two renders of the box (as lib/interop/bigbird_test does), imported.
  "$python" - "$src/configs/rigs/bigbird_5x_carmine.yaml" "$out/bigbird" <<'EOF'
import sys, yaml
rig = yaml.safe_load(open(sys.argv[1]))
rig.update(elevations_deg=[26, 67], azimuths_deg=[0, 0], steps=4, turntable_step_deg=90)
rgb = dict(rig, name="bigbird_rgb", width=1280, height=1024, fx=1050.0, fy=1050.0, cx=639.5, cy=511.5,
           azimuths_deg=[2, 2])
import os
os.makedirs(sys.argv[2], exist_ok=True)
yaml.safe_dump(rig, open(os.path.join(sys.argv[2], "depth_rig.yaml"), "w"))
yaml.safe_dump(rgb, open(os.path.join(sys.argv[2], "rgb_rig.yaml"), "w"))
EOF
  for kind in depth rgb; do
    "$gf" render --mesh "$out/objects/cracker.ply" --rig "$out/bigbird/${kind}_rig.yaml" --set noise=false \
      --out "$out/bigbird/${kind}_render" $common
  done
  "$python" "$src/scripts/write_bigbird_layout.py" --depth-capture "$out/bigbird/depth_render" \
    --rgb-capture "$out/bigbird/rgb_render" --out "$out/bigbird/cracker_berkeley_rgbd" > /dev/null
  "$gf" import bigbird --in "$out/bigbird/cracker_berkeley_rgbd" --out "$out/bigbird/imported" $common
  # The box's labels as a BOP scene and back (the support plane fitted by RANSAC on the way in).
  "$gf" export bop --labels "$out/cracker/labels" --out "$out/bop/dataset" --scene 2 --object 5 $common
  "$gf" import bop --in "$out/bop/dataset" --split test --scene 2 --object 5 --out "$out/bop/imported" $common
  "$gf" report --dataset "$out" --evaluate "$out/evaluate" --out "$out/report" $common
  mv "$out" "$work/t$threads"
}

# Takes out what may differ (see the header); everything else is compared as written.
normalise() {
  "$python" - "$1" <<'EOF'
import json, os, re, sys
root = sys.argv[1]
def drop_times(x):
    if isinstance(x, dict):
        return {k: drop_times(v) for k, v in x.items() if k not in ("time_ms", "stage_ms", "ms", "times_ms", "median_ms", "p95_ms", "seconds")}
    if isinstance(x, list):
        return [drop_times(v) for v in x]
    return x
for dirpath, _, files in os.walk(root):
    for name in files:
        path = os.path.join(dirpath, name)
        if name.endswith(".options.yaml"):
            text = open(path).read()
            open(path, "w").write(re.sub(r"^(# Resolved options of .*), threads \d+\)", r"\1)", text, count=1))
        elif name in ("grasp.json", "report.json"):
            j = json.load(open(path))
            json.dump(drop_times(j), open(path, "w"), indent=1, sort_keys=True)
        elif name == "report.md":
            # The errors-and-times table: its last column is the median time a view.
            out, in_times = [], False
            for l in open(path):
                if l.startswith("## "):
                    in_times = "times" in l
                if in_times and l.startswith("|"):
                    l = "|".join(l.rstrip("\n").split("|")[:-2]) + "|\n"
                out.append(l)
            open(path, "w").writelines(out)
EOF
}

run_all 1
run_all 2
normalise "$work/t1"
normalise "$work/t2"
files=$(cd "$work/t1" && find . -type f | wc -l)
if diff -r "$work/t1" "$work/t2" > "$work/diff.txt"; then
  echo "determinism: $files files identical at 1 and 2 threads"
else
  echo "determinism: outputs differ between 1 and 2 threads:"
  head -n 40 "$work/diff.txt"
  exit 1
fi
