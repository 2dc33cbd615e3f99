#!/bin/sh
# How a GPNet's proposal error depends on the camera's distance (issue 13, "views the networks were not
# trained on"): the demo rig (turntable_3x_d435, 0.5 m) moved to each distance, the held-out sugar box
# rendered with it (12 turntable steps x 3 cameras), its labels (true masks, no augmentation), and
# `evaluate` with gpnet and naive proposals, no refinement, no physics. Prints one line per distance:
# median translation error of GPNet and of Naive, and GPNet's median error along the view axis and
# across it (from `infer` on every 6th view); and, for weights with the absolute contract, GPNet's error
# with the input recentred at inference (infer.gpnet_recentre_depth). WEIGHTS_DIRS is one weights
# folder or several separated by commas, with different folder names (for example the same training
# with --contract absolute and relative): each is scored on the same renders.
#
#   sh scripts/measure_camera_distance.sh GRASPFORGE DEMO_OUT WEIGHTS_DIRS WORK_DIR [distances...]
#   e.g. sh scripts/measure_camera_distance.sh build/bin/graspforge build/demo_dataset \
#          /tmp/tiny_absolute,/tmp/tiny_relative /tmp/distance 0.4 0.5 0.7
set -e
GF=$1 DEMO=$2 WEIGHTS=$3 WORK=$4
shift 4
[ $# -gt 0 ] || set -- 0.4 0.5 0.7
RIG=$(dirname "$0")/../configs/rigs/turntable_3x_d435.yaml
mkdir -p "$WORK"
for d in "$@"; do
  D=$WORK/d$d
  mkdir -p "$D/sugar"
  sed -e "s/^distance_m: .*/distance_m: $d/" -e "s/^turntable_step_deg: .*/turntable_step_deg: 30/" \
      -e "s/^steps: .*/steps: 12/" -e "s/^name: .*/name: demo_at_$d/" "$RIG" > "$D/rig.yaml"
  [ -f "$D/sugar/capture/capture.json" ] ||
    "$GF" render --quiet --mesh "$DEMO/objects/sugar.ply" --rig "$D/rig.yaml" --out "$D/sugar/capture" --threads 2
  [ -f "$D/sugar/labels/manifest.jsonl" ] ||
    "$GF" labels --quiet --capture "$D/sugar/capture" --exemplar "$DEMO/sugar/exemplar.json" \
      --mesh "$DEMO/sugar/mesh.ply" --mask truth --split test --out "$D/sugar/labels" --threads 2
  for W in $(echo "$WEIGHTS" | tr ',' ' '); do
  E=$D/$(basename "$W")
  rm -rf "$E"
  mkdir -p "$E"
  echo "weights $W:"
  "$GF" evaluate --quiet --labels "$D/sugar/labels" --gpnet "$W/gpnet.json" --out "$E/eval" \
    --set 'proposals=[gpnet,naive]' --set 'refines=[none]' --set physics=false --split test > /dev/null
  ids=$(python3 -c "
import json
ids=[json.loads(l)['id'] for l in open('$D/sugar/labels/manifest.jsonl')]
print(' '.join(ids[::6]))")
  for id in $ids; do
    "$GF" infer --quiet --labels "$D/sugar/labels" --sample "$id" --gpnet "$W/gpnet.json" --refine none \
      --out "$E/infer_$id.json" > /dev/null
  done
  # A network with the absolute contract, its input recentred at inference: the object moved to the
  # training mean depth and the proposal moved back (infer.gpnet_recentre_depth).
  if ! grep -q translation_reference "$W/gpnet.json"; then
    "$GF" evaluate --quiet --labels "$D/sugar/labels" --gpnet "$W/gpnet.json" --out "$E/eval_recentred" \
      --set 'proposals=[gpnet]' --set 'refines=[none]' --set physics=false --split test \
      --set infer.gpnet_recentre_depth=true > /dev/null
  fi
  python3 - "$E" "$d" "$D" <<'EOF'
import glob, json, os, statistics, sys
d, dist, renders = sys.argv[1:4]
s = json.load(open(d + "/eval/report.json"))["summary"]
labels = {json.loads(l)["id"]: json.loads(l) for l in open(renders + "/sugar/labels/manifest.jsonl")}
along, across, zs = [], [], []
for f in glob.glob(d + "/infer_*.json"):
    sid = f.split("/infer_")[1][:-5]
    g = json.load(open(f))["proposal"]["T_cam_grasp"]
    L = labels[sid]["T_cam_grasp"]
    t = [g[i][3] for i in range(3)]
    l = [L[i][3] for i in range(3)]
    n = sum(x * x for x in l) ** 0.5
    ray = [x / n for x in l]  # the label's viewing ray: "along" is depth error
    e = [a - b for a, b in zip(t, l)]
    a = sum(x * y for x, y in zip(e, ray))
    along.append(a)
    across.append((sum(x * x for x in e) - a * a) ** 0.5)
    zs.append(n)
m = statistics.median
print("distance %s m: views %d, label depth %.3f m; GPNet median t error %.1f mm (Naive %.1f mm), rotation %.1f deg; "
      "GPNet along the ray %+.1f mm (median signed), across %.1f mm (%d views)" % (
      dist, len(labels), m(zs), 1e3 * s["gpnet + none"]["median_t_err_m"], 1e3 * s["naive + none"]["median_t_err_m"],
      s["gpnet + none"]["median_r_err_deg"], 1e3 * m(along), 1e3 * m(across), len(along)))
if os.path.exists(d + "/eval_recentred/report.json"):
    r = json.load(open(d + "/eval_recentred/report.json"))["summary"]["gpnet + none"]
    print("  recentred (infer.gpnet_recentre_depth: object at the training mean depth, shift added back): "
          "GPNet median t error %.1f mm, rotation %.1f deg" % (1e3 * r["median_t_err_m"], r["median_r_err_deg"]))
EOF
  done
done
