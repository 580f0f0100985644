#!/usr/bin/env bash
# A results file written by the C++ `mdmp predict` must read in numpy (no pickles) and be consistent:
# tools/tests/test_import_results.py::ResultsFromCppTest checks it. Exit 77 = skip (no numpy).
set -euo pipefail
mdmp=$1
root=$2
py=${MDMP_PYTHON:-/usr/bin/python3}
"$py" -c "import numpy" 2>/dev/null || { echo "no numpy for $py: skipping"; exit 77; }
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$py" - "$root" "$dir" <<'PY'
import sys, numpy as np
sys.path.insert(0, sys.argv[1] + "/tools")
import mdmp_format
t, _ = mdmp_format.read_safetensors(sys.argv[1] + "/tests/fixtures/tiny_hml.golden.safetensors")
np.save(sys.argv[2] + "/in.npy", t["input_features"])
PY
"$mdmp" predict --model "$root/tests/fixtures/tiny_hml.model.safetensors" "$dir/in.npy" --reps 3 --keep-steps --out "$dir/r.npz" --quiet
cd "$root"
MDMP_RESULTS_FILE="$dir/r.npz" "$py" -m unittest -v test_import_results.ResultsFromCppTest 2>&1 | tee "$dir/log"
grep -q "OK" "$dir/log" && ! grep -q "skipped" "$dir/log"
