#!/bin/sh
# graspforge report (issue 15): the demo dataset's page, with a small evaluation, loaded in headless
# Chromium: every image resolves (the page's own check, read from the DOM), the screenshot is a page
# and not a blank; a missing image is reported broken (the check can fail); the same bytes twice; bad
# input is exit 3 naming the file, with nothing written.
#   tests/report_test.sh BUILD_DIR DEMO_DATASET PYTHON
set -eu
build=$(cd "$1" && pwd)
demo=$(cd "$2" && pwd)
python=${3:-python3}
gf=$build/bin/graspforge
work=$build/report_test
rm -rf "$work"
mkdir -p "$work"
chromium=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chromium" ]; then
  echo "report_test: chromium is not installed (scripts/install-deps.sh installs it)"
  exit 77
fi
fail() { echo "report_test: $*"; exit 1; }
dom() {
  # --virtual-time-budget lets the load handler run before the DOM is dumped.
  HOME=$work timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --virtual-time-budget=10000 \
    --dump-dom "file://$1" 2>/dev/null | grep -o 'id="image-check">[^<]*' | sed 's/.*>//'
}

"$gf" evaluate --quiet --labels "$demo/dataset" --split test,val --max-per-object 2 \
  --set 'proposals=[naive]' --set 'refines=[none, visible]' --out "$work/evaluate" --threads 2 > /dev/null
"$gf" report --quiet --dataset "$demo" --evaluate "$work/evaluate" --out "$work/a/report" --threads 2
"$gf" report --quiet --dataset "$demo" --evaluate "$work/evaluate" --out "$work/b/report" --threads 1
# The options file records the thread count; everything else must agree.
diff -r -x report.options.yaml "$work/a/report" "$work/b/report" > /dev/null || fail "two runs differ"

page=$work/a/report/index.html
imgs=$(grep -o '<img ' "$page" | wc -l)
# 5 objects x (6 capture thumbnails + the mesh view + the contact sheet) + the Table III chart
[ "$imgs" -eq 41 ] || fail "$imgs images on the page, expected 41"
for want in "Samples per split" "validate-labels" "Table III" "Naive + Visible" "cracker" "potted_meat"; do
  grep -q "$want" "$page" || fail "the page lacks '$want'"
done
said=$(dom "$page")
[ "$said" = "images ok: $imgs" ] || fail "Chromium says '$said', expected 'images ok: $imgs'"

HOME=$work timeout 120 "$chromium" --headless --no-sandbox --disable-gpu --hide-scrollbars --window-size=1280,2000 \
  --screenshot="$work/shot.png" "file://$page" > /dev/null 2>&1
"$python" - "$work/shot.png" <<'PY'
import sys
from PIL import Image, ImageStat
im = Image.open(sys.argv[1]).convert("L")
assert im.size == (1280, 2000), im.size
spread = ImageStat.Stat(im).stddev[0]
dark = sum(im.histogram()[:128]) / (im.size[0] * im.size[1])
# A white page of text and pictures: some spread, some dark pixels, mostly light.
assert spread > 20 and 0.02 < dark < 0.8, (spread, dark)
print(f"report_test: screenshot {im.size[0]}x{im.size[1]}, grey spread {spread:.1f}, dark {100 * dark:.1f}%")
PY

cp -r "$work/a/report" "$work/broken"
rm "$work/broken/images/sugar/mesh_grasps.png"
said=$(dom "$work/broken/index.html")
[ "$said" = "images broken: images/sugar/mesh_grasps.png" ] || fail "with an image removed Chromium says '$said'"

# Bad input: exit 3 naming the file, nothing written.
expect_refused() {
  file=$1
  shift
  rm -rf "$work/refused"
  set +e
  msg=$("$gf" report --quiet "$@" --out "$work/refused" 2>&1)
  code=$?
  set -e
  [ "$code" -eq 3 ] || fail "exit $code (expected 3) for $*: $msg"
  echo "$msg" | grep -q "$file" || fail "the message does not name $file: $msg"
  [ ! -e "$work/refused" ] || fail "output written for $*"
  [ "$(echo "$msg" | wc -l)" -eq 1 ] || fail "more than one line: $msg"
}
expect_refused "$work/none" --dataset "$work/none"
mkdir -p "$work/empty"
expect_refused "$work/empty" --dataset "$work/empty"
expect_refused "$work/none/report.json" --dataset "$demo" --evaluate "$work/none"
mkdir -p "$work/bad/box"
cp "$demo/cracker/mesh.ply" "$work/bad/box/mesh.ply"
printf '{"summary": {"successes": 1, "trials": ' > "$work/bad/box/sim.json"
expect_refused "$work/bad/box/sim.json" --dataset "$work/bad"
echo "report_test: $imgs images resolved in Chromium, one removed reported broken, identical at 1 and 2 threads, 4 bad inputs refused"
