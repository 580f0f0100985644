#!/usr/bin/env bash
# Engine vs PyTorch on the same model files, in one run; prints the table of docs/benchmarks.md.
#   bash bench/run.sh [BUILD_DIR]
# Run on an idle machine. The PyTorch peer gets OMP_WAIT_POLICY=PASSIVE (the fair setting, see the doc).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
dir=${MDMP_BENCH_DIR:-${TMPDIR:-/tmp}/mdmp-bench}
mkdir -p "$dir"
export MDMP_BENCH_DIR=$dir
py=/usr/bin/python3

echo "== engine (Google Benchmark)"
"$build/bench/mdmp_bench" --benchmark_out="$dir/engine.json" --benchmark_out_format=json

# The CLI runs before the long PyTorch runs, so that both sides start from the same machine state.
echo "== mdmp sample, 10 repetitions, guided (peak memory)"
"$py" - "$dir" <<'PY'
import sys, numpy as np
d = sys.argv[1]
np.save(d + "/motion.npy", np.full((196, 263), 0.1, np.float32))
np.save(d + "/text.npy", np.full((512,), 0.3, np.float32))
PY
/usr/bin/time -f "%e s %M KB" -o "$dir/cli.time" "$build/app/mdmp" sample --model "$dir/full-lv-text.model.safetensors" \
  --motion "$dir/motion.npy" --text-embed "$dir/text.npy" --reps 10 --guidance 2.5 --out "$dir/out.npy" --quiet
cat "$dir/cli.time"
echo "== PyTorch peer"
OMP_WAIT_POLICY=PASSIVE "$py" "$root/bench/torch_peer.py" --dir "$dir" --json "$dir/torch.json"

OMP_WAIT_POLICY=PASSIVE /usr/bin/time -f "%e s %M KB" -o "$dir/torch-cli.time" "$py" - "$root" "$dir" <<'PY'
import sys, os, time, torch
sys.path[:0] = [os.path.join(sys.argv[1], "bench"), os.path.join(sys.argv[1], "tools"), os.path.join(sys.argv[1], "tools", "reference")]
torch.set_num_threads(os.cpu_count())
import torch_peer, mdmp_ref
m, c, _ = mdmp_ref.load_model(os.path.join(sys.argv[2], "full-lv-text.model.safetensors"))
torch_peer.time_sample(m, c, 10, "concat")
PY
cat "$dir/torch-cli.time"

echo "== mdmp predict, full size, 10 repetitions (text-masked model: one pass per step)"
"$py" -c "import numpy as np; np.save('$dir/input.npy', np.full((120, 263), 0.05, np.float32))"
/usr/bin/time -f "%e s %M KB" -o "$dir/predict.time" "$build/app/mdmp" predict --model "$dir/full-lv.model.safetensors" \
  "$dir/input.npy" --reps 10 --out "$dir/results.npz" --quiet
cat "$dir/predict.time"

"$py" "$root/bench/report.py" "$dir"
