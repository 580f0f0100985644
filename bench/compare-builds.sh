#!/usr/bin/env bash
# Two builds of the project on the same machine in one run, interleaved (A B A B ...), so a slow or busy
# moment hits both alike: the engine (sgemm peak, forwards, 1-repetition samples), the renderer in process
# and `mdmp render` end to end. Prints each figure per build and the ratio NEW / OLD (> 1: NEW faster).
#   bash bench/compare-builds.sh OLD_BUILD NEW_BUILD [ROUNDS]
# Use it to show that a refactor costs no speed (docs/benchmarks.md).
set -euo pipefail
old=$1 new=$2 rounds=${3:-2}
dir=${MDMP_BENCH_DIR:-${TMPDIR:-/tmp}/mdmp-compare}
mkdir -p "$dir"
export MDMP_BENCH_DIR=$dir
unset DISPLAY WAYLAND_DISPLAY
py=/usr/bin/python3

echo "cpu: $(grep -m1 "model name" /proc/cpuinfo | cut -d: -f2 | sed "s/^ //"), family $(grep -m1 "cpu family" /proc/cpuinfo | cut -d: -f2 | tr -d " ") ($(nproc) cores)"
echo "blas: OPENBLAS_CORETYPE=${OPENBLAS_CORETYPE:-unset} OPENBLAS_L2_SIZE=${OPENBLAS_L2_SIZE:-unset} OPENBLAS_NUM_THREADS=${OPENBLAS_NUM_THREADS:-unset}"
"$new/render/mdmp_bench_render" --write-results "$dir/clip.npz" > /dev/null

for r in $(seq 1 "$rounds"); do
  for which in old new; do
    b=${!which}
    "$b/bench/mdmp_bench" --benchmark_filter='sgemm_peak|forward|sample/1/' --benchmark_format=json > "$dir/engine-$which-$r.json" 2> /dev/null
    "$b/render/mdmp_bench_render" --msaa 4 --dir "$dir/inproc-$which" > "$dir/render4-$which-$r.txt"
    "$b/render/mdmp_bench_render" --msaa 1 --dir "$dir/inproc-$which" > "$dir/render1-$which-$r.txt"
    for msaa in 1 4; do
      /usr/bin/time -f "%e" -o "$dir/cli-$which-$r-$msaa.time" "$b/app/mdmp" render "$dir/clip.npz" --out "$dir/png-$which" --msaa $msaa --quiet
    done
    echo "round $r: $which done"
  done
done

"$py" - "$dir" "$rounds" <<'PY'
import json, re, statistics, sys
d, rounds = sys.argv[1], int(sys.argv[2])
def engine(which):
    rows = {}
    for r in range(1, rounds + 1):
        for b in json.load(open(f"{d}/engine-{which}-{r}.json"))["benchmarks"]:
            rows.setdefault(b["name"], []).append(b["real_time"] * {"ns": 1e-6, "us": 1e-3, "ms": 1, "s": 1e3}[b["time_unit"]])
    return {k: statistics.median(v) for k, v in rows.items()}
def render(which, msaa):
    rows = {}
    for r in range(1, rounds + 1):
        for line in open(f"{d}/render{msaa}-{which}-{r}.txt"):
            m = re.match(r"(.+?)\s+([\d.]+) frames/s", line)
            if m: rows.setdefault(f"in process MSAA {msaa}: {m.group(1).strip()}", []).append(float(m.group(2)))
    return {k: statistics.median(v) for k, v in rows.items()}
def cli(which):
    return {f"mdmp render --msaa {m} to PNG, 196 frames (s)": statistics.median(
        float(open(f"{d}/cli-{which}-{r}-{m}.time").read().split()[0]) for r in range(1, rounds + 1)) for m in (1, 4)}
eo, en = engine("old"), engine("new")
print(f"\n{'engine (ms, median of %d)' % rounds:58s} {'old':>9s} {'new':>9s} {'new/old speed':>14s}")
for k in eo:
    if k in en: print(f"{k:58s} {eo[k]:9.1f} {en[k]:9.1f} {eo[k] / en[k]:13.2f}x")
print(f"\n{'renderer (frames/s)':58s} {'old':>9s} {'new':>9s}")
for msaa in (4, 1):
    ro, rn = render("old", msaa), render("new", msaa)
    for k in ro:
        if k in rn: print(f"{k:58s} {ro[k]:9.1f} {rn[k]:9.1f} {rn[k] / ro[k]:13.2f}x")
co, cn = cli("old"), cli("new")
print()
for k in co: print(f"{k:58s} {co[k]:9.2f} {cn[k]:9.2f} {co[k] / cn[k]:13.2f}x")
PY
