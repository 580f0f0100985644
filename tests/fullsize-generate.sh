#!/usr/bin/env bash
# Writes the full-size parity data with PyTorch: an upstream-style checkpoint (reference model, upstream
# key names), converted by tools/convert_checkpoint.py, then golden outputs for it. Exit 77 = skip.
set -euo pipefail
root=$1
out=$2
py=${MDMP_PYTHON:-/usr/bin/python3}
if ! "$py" -c "import torch, numpy" 2>/dev/null; then
  echo "full-size parity: $py has no torch/numpy (install python3-torch); skipping"
  exit 77
fi
mkdir -p "$out"
for variant in fixed lv; do
  flag=""
  [ "$variant" = lv ] && flag="--lv"
  up="$out/$variant-upstream"
  rm -rf "$up"
  "$py" "$root/tools/reference/make_upstream_checkpoint.py" --out "$up" $flag --seed 7
  "$py" "$root/tools/convert_checkpoint.py" "$up/model000000100.pt" --mean "$up/Mean.npy" --std "$up/Std.npy" \
        -o "$out/$variant.model.safetensors"
  "$py" "$root/tools/reference/make_fixtures.py" --model "$out/$variant.model.safetensors" \
        --golden "$out/$variant.golden.safetensors" --batch 2 --reps 2 --sample-steps 3
  rm -rf "$up"
done
