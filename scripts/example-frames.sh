#!/usr/bin/env bash
# Renders the first frame of each example script (docs/examples/*.json) at three quarters of their size into
# docs/images/example-NAME.png, as docs/script-format.md shows them. The batch example shows its first
# item's strip.
#   bash scripts/example-frames.sh [MDMP]
set -euo pipefail
cd "$(dirname "$0")/.."
mdmp=${1:-build/app/mdmp}
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
for ex in docs/examples/*.json; do
  name=$(basename "$ex" .json)
  if grep -q '"batch"' "$ex"; then
    "$mdmp" render "$ex" --scale 0.75 --out-dir "$t/$name" --shard 0/100 --quiet
    cp "$(find "$t/$name" -name '*.png' | sort | head -1)" "docs/images/example-$name.png"
    continue
  fi
  # The same script with its first directive cut to one frame and a PNG as its only output.
  # Beside the example, so that its relative paths hold.
  tmp=docs/examples/.first-$name.json
  /usr/bin/python3 - "$ex" "$tmp" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
first = j.get("timeline", [{"play": {}}])[0]
if "play" in first:
    f = first["play"].get("from", 0)
    first["play"] = {"from": f, "to": f}
j["timeline"], j["outputs"] = [first], [{"png": "first"}]
json.dump(j, open(sys.argv[2], "w"))
PY
  "$mdmp" render "$tmp" --scale 0.75 --out-dir "$t/$name" --quiet || { rm -f "$tmp"; exit 1; }
  rm -f "$tmp"
  cp "$t/$name/first/frame_00000.png" "docs/images/example-$name.png"
  echo "docs/images/example-$name.png"
done
