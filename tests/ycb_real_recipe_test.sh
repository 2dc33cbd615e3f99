#!/bin/bash
# datasets/ycb-real, as a user runs it on YCB's downloads (README), through the real binary:
#   ycb_real_recipe_test.sh SOURCE_DIR GRASPFORGE PYTHON3 WORK_DIR
# No downloads exist here, so the test writes one object folder itself: the procedural sugar box rendered
# on two cameras of the BigBIRD-like rig (depth 640x480; RGB 1280x1024, 2 deg round the arc, so another
# camera), in BigBIRD's layout (scripts/write_bigbird_layout.py), as YCB/004_sugar_box/. Then
# `make -C datasets/ycb-real YCB=...` runs import bigbird -> ... -> validate-labels. Checked: the mesh has
# the published mass from configs/objects/ycb_masses.yaml, the box's volume and height, labels lift in
# validate-labels, and an object without a mass stops the recipe with a message naming the masses file.
set -u
src=$1 gf=$2 py=$3 work=$4
rm -rf "$work"
mkdir -p "$work"
start=$(date +%s)
fail() { echo "FAIL: $*"; exit 1; }

"$gf" objects --only sugar --out "$work/objects" --quiet >/dev/null || fail "objects"
rig=$src/configs/rigs/bigbird_5x_carmine.yaml
sed -e 's/^elevations_deg: .*/elevations_deg: [26, 67]/' -e 's/^azimuths_deg: .*/azimuths_deg: [0, 0]/' \
  -e 's/^steps: .*/steps: 12/' -e 's/^turntable_step_deg: .*/turntable_step_deg: 30/' "$rig" >"$work/depth_rig.yaml"
sed -e 's/^width: .*/width: 1280/' -e 's/^height: .*/height: 1024/' -e 's/^fx: .*/fx: 1050.0/' \
  -e 's/^fy: .*/fy: 1050.0/' -e 's/^cx: .*/cx: 639.5/' -e 's/^cy: .*/cy: 511.5/' \
  -e 's/^azimuths_deg: .*/azimuths_deg: [2, 2]/' "$work/depth_rig.yaml" >"$work/rgb_rig.yaml"
for r in depth rgb; do
  "$gf" render --mesh "$work/objects/sugar.ply" --rig "$work/${r}_rig.yaml" --out "$work/$r" --quiet \
    --threads 2 >/dev/null || fail "render $r"
done
"$py" "$src/scripts/write_bigbird_layout.py" --depth-capture "$work/depth" --rgb-capture "$work/rgb" \
  --out "$work/ycb/004_sugar_box" >/dev/null || fail "write_bigbird_layout.py"
echo "BigBIRD folder of 24 views written in $(( $(date +%s) - start )) s"

grasp_flags="--set antipodal_samples=300 --set approach_samples=30 --set rotations=6 --set anneal.starts=4"
grasp_flags+=" --set anneal.steps=40 --set anneal.polish_evaluations=20 --set robust_samples=4"
recipe() {  # recipe OUT OBJECTS: the recipe, quietly; our make's job server is not the recipe's
  env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -C "$src/datasets/ycb-real" GRASPFORGE="$gf" \
    YCB="$work/ycb" OUT="$1" OBJECTS="$2" TEST_OBJECTS= GRASP_COUNT=10 GRASP_FLAGS="$grasp_flags" AUGMENT=1 \
    THREADS=2 >"$1.log" 2>&1
}
out=$work/out
recipe "$out" 004_sugar_box || { tail -20 "$out.log"; fail "the recipe"; }
echo "recipe: import bigbird -> validate-labels in $(( $(date +%s) - start )) s"

"$py" - "$out" <<'EOF' || fail "outputs"
import json, sys
out = sys.argv[1]
mesh = json.load(open(f"{out}/004_sugar_box/mesh.json"))
ok = True
def check(cond, what):
    global ok
    print(("  ok: " if cond else "FAIL: ") + what)
    ok &= bool(cond)
check(abs(mesh["mass_kg"] - 0.514) < 1e-9, f"mass {mesh['mass_kg']} kg (published 0.514)")
check(mesh.get("object") == "004_sugar_box", f"object name {mesh.get('object')!r} from the folder")
box_volume = 0.038 * 0.089 * 0.175
vol = mesh["volume_m3"]
check(abs(vol / box_volume - 1) < 0.06, f"volume {vol * 1e6:.1f} cm^3 vs the box's {box_volume * 1e6:.1f}")
lo, hi = mesh["bounding_box"]["min"], mesh["bounding_box"]["max"]
height = hi[2] - lo[2]
check(abs(height - 0.175) < 0.004, f"height {height * 1e3:.1f} mm vs 175 (the board frame's z is the table normal)")
v = json.load(open(f"{out}/dataset/validate_labels.json"))
o = v["objects"][0]
check(v["consistent"] and o["samples"] > 0 and o["success_rate"] >= 0.9,
      f"validate-labels: {o['successes']}/{o['samples']} labels lift, consistent {v['consistent']}")
sys.exit(0 if ok else 1)
EOF

# An object without a published mass: the recipe stops, naming the masses file and the object.
cp -r "$work/ycb/004_sugar_box" "$work/ycb/999_unknown_box"
if recipe "$work/out_unknown" 999_unknown_box; then fail "an object without a mass went through"; fi
grep -q "ycb_masses.yaml: no mass for 999_unknown_box" "$work/out_unknown.log" ||
  { tail -5 "$work/out_unknown.log"; fail "no message naming the masses file"; }
echo "  ok: an object without a mass stops the recipe naming ycb_masses.yaml"
echo "ycb-real recipe test passed in $(( $(date +%s) - start )) s"
