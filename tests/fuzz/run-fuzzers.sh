#!/usr/bin/env bash
# Runs the libFuzzer targets of a fuzz build (cmake -DMDMP_FUZZ=ON, docs/testing.md), each from its
# seeds in tests/fuzz/corpus/ (made from the test fixtures by make-seeds.py), for a bounded time or a number of
# executions. Any crash, sanitizer report, uncaught exception, hang (> 10 s per input) or allocation
# beyond 1 GiB fails the run; the input that did it is left in the work folder (crash-*, oom-*, timeout-*).
#   bash tests/fuzz/run-fuzzers.sh BUILD_DIR [-time SECONDS | -runs N] [TARGET...]   (default: -time 30, all)
set -euo pipefail
build=$(cd "$1" && pwd); shift
src=$(cd "$(dirname "$0")/../.." && pwd)
limit=(-max_total_time=30)
if [ "${1:-}" = -time ]; then limit=(-max_total_time="$2"); shift 2; fi
if [ "${1:-}" = -runs ]; then limit=(-runs="$2"); shift 2; fi
targets=("$@")
if [ ${#targets[@]} = 0 ]; then targets=(npy npz safetensors model-config bvh joint-map results text-encoder script); fi
work=$build/fuzz-work
mkdir -p "$work"
export ASAN_OPTIONS="${ASAN_OPTIONS:-}:detect_leaks=1:abort_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
failed=0
summary=""
for t in "${targets[@]}"; do
  exe=$build/tests/fuzz/fuzz_${t//-/_}
  if [ ! -x "$exe" ]; then echo "run-fuzzers: $exe is not built"; failed=1; continue; fi
  corpus=$work/$t
  mkdir -p "$corpus"
  extra=()
  [ -d "$src/tests/fuzz/corpus/$t" ] && extra+=("$src/tests/fuzz/corpus/$t")
  dict=$src/tests/fuzz/$t.dict
  dict_arg=()
  [ -f "$dict" ] && dict_arg=(-dict="$dict")
  log=$work/$t.log
  set +e
  (cd "$work" && "$exe" "${limit[@]}" -timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len=65536 -print_final_stats=1 \
     -artifact_prefix="$work/$t-" "${dict_arg[@]}" "$corpus" "${extra[@]}" > "$log" 2>&1)
  rc=$?
  set -e
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  if [ $rc != 0 ]; then
    failed=1
    echo "FAIL: fuzz_$t (exit $rc) after $runs executions; the log: $log"
    grep -m 20 -E 'ERROR|SUMMARY|==[0-9]+==|terminate|Test unit written|runtime error' "$log" || tail -20 "$log"
  else
    summary+="$(printf '  %-14s %10s executions, %5s inputs in its corpus' "$t" "$runs" "$(ls "$corpus" | wc -l)")"$'\n'
  fi
done
printf 'fuzzing (%s):\n%s' "${limit[*]}" "$summary"
exit $failed
