#!/usr/bin/env bash
# Engine vs PyTorch on the same model files, in one run; prints the tables of docs/benchmarks.md.
#   bash bench/run.sh [BUILD_DIR] [--backends-only]
# First the machine record and the GEMM backends against the machine's ceilings (bench/report-backends.py),
# then (unless --backends-only) the engine-vs-PyTorch table (bench/report.py).
# Run on an idle machine. The PyTorch peer gets OMP_WAIT_POLICY=PASSIVE (the fair setting, see the doc).
# The OPENBLAS_* variables are used as set; runs "unset" are child processes under env -u.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build
backends_only=0
for a in "$@"; do
  case $a in --backends-only) backends_only=1 ;; *) build=$a ;; esac
done
dir=${MDMP_BENCH_DIR:-${TMPDIR:-/tmp}/mdmp-bench}
mkdir -p "$dir"
export MDMP_BENCH_DIR=$dir
py=/usr/bin/python3
bench=$build/bench/mdmp_bench
unset_blas=(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE)

echo "== machine"
{
  grep -m1 '^vendor_id' /proc/cpuinfo
  grep -m1 '^cpu family' /proc/cpuinfo
  grep -m1 '^model\s' /proc/cpuinfo
  grep -m1 '^model name' /proc/cpuinfo
  echo "cores: $(nproc)"
  echo "flags: $(grep -m1 '^flags' /proc/cpuinfo | tr ' ' '\n' | grep -E '^(avx2|fma|avx512f|avx512bw|avx512vl|avx512_bf16|avx512_vnni|amx_bf16|amx_tile|amx_int8)$' | tr '\n' ' ')"
  echo "OPENBLAS_*: $(env | grep '^OPENBLAS_' | sort | tr '\n' ' ')"
  echo "-- kernels, variables as set"
  "$bench" --kernels
  echo "-- kernels, OPENBLAS_* unset"
  "${unset_blas[@]}" "$bench" --kernels | grep openblas
} | tee "$dir/machine.txt"

# Ceilings, forwards and the built-in model's prediction on each backend, in one process, 3 rounds
# in random interleaved order (the report takes medians); the OpenBLAS-unset rows in a child under env -u.
reps=(--benchmark_repetitions=3 --benchmark_enable_random_interleaving=true)
echo "== GEMM ceilings, forward, built-in model (variables as set)"
"$bench" --benchmark_filter='BM_gemm_ceiling|BM_forward/(1|20)/|BM_builtin_predict' "${reps[@]}" \
  --benchmark_out="$dir/backends-set.json" --benchmark_out_format=json
echo "== the same on OpenBLAS with OPENBLAS_* unset"
"${unset_blas[@]}" "$bench" --benchmark_filter='BM_gemm_ceiling/2048/0/|BM_forward/20/0/|BM_builtin_predict/1/0/' "${reps[@]}" \
  --benchmark_out="$dir/backends-unset.json" --benchmark_out_format=json

# Full size, 10 repetitions, 50 steps, one forward per step: engine and PyTorch rounds interleaved so
# that load from other tenants falls on both.
echo "== full size, 10 repetitions: engine and PyTorch interleaved"
peer() { OMP_WAIT_POLICY=PASSIVE "$py" "$root/bench/torch_peer.py" --dir "$dir" --jobs forward_20,sample_10_single "$@"; }
"$bench" --benchmark_filter='BM_sample/10/0/0/' --benchmark_out="$dir/sample-openblas-set.json" --benchmark_out_format=json
peer --json "$dir/torch-fp32-set.json"
"${unset_blas[@]}" "$bench" --benchmark_filter='BM_sample/10/0/0/' --benchmark_out="$dir/sample-openblas-unset.json" --benchmark_out_format=json
OMP_WAIT_POLICY=PASSIVE "${unset_blas[@]}" "$py" "$root/bench/torch_peer.py" --dir "$dir" --jobs forward_20,sample_10_single --json "$dir/torch-fp32-unset.json"
"$bench" --benchmark_filter='BM_sample/10/0/1/' --benchmark_out="$dir/sample-onednn-fp32.json" --benchmark_out_format=json
peer --bf16 --json "$dir/torch-bf16.json"
"$bench" --benchmark_filter='BM_sample/10/0/2/' --benchmark_out="$dir/sample-onednn-bf16.json" --benchmark_out_format=json
"$py" "$root/bench/report-backends.py" "$dir" | tee "$dir/backends.md"
[ "$backends_only" = 1 ] && exit 0

echo "== engine (Google Benchmark)"
"$bench" --benchmark_filter='BM_sgemm_peak|BM_forward/[0-9]+/0/|BM_sample/[0-9]+/[01]/0/' --benchmark_out="$dir/engine.json" --benchmark_out_format=json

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
