#!/usr/bin/env bash
# Regenerates the frame figures of docs/benchmarks.md: every `game bench --scene` case, RUNS fresh
# processes each (default 5), one JSON line per run appended to OUT (default frames.jsonl), then the
# medians per case as a Markdown table on stdout. Offscreen; WINDOW=1 presents to a window instead
# (needs a display: under Xvfb, `xvfb-run -s "-screen 0 1920x1080x24" scripts/bench-frames.sh`).
# FRAMES_SMALL / FRAMES_LARGE set the timed frames of the small and the 50k+ scenes. With WINDOW=1
# only the scenes the window targets name run (helmet, spheres, many 10k and 50k).
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${RUNS:-5} out=${OUT:-frames.jsonl}
small=${FRAMES_SMALL:-30} large=${FRAMES_LARGE:-5}
window=()
[[ ${WINDOW:-0} == 1 ]] && window=(--window)
cargo build --release -q -p game
game=target/release/game
cases=(
  "helmet 1 $small" "spheres 1 $small" "many 1 $small" "many 1000 $small" "many 10000 $small"
  "many 50000 $large" "many 100000 $large" "many-dynamic 10000 $small" "many-dynamic 100000 $large"
)
[[ ${WINDOW:-0} == 1 ]] && cases=("helmet 1 $small" "spheres 1 $small" "many 10000 $small" "many 50000 $large")
for ((r = 0; r < runs; r++)); do
  for c in "${cases[@]}"; do
    read -r scene n frames <<<"$c"
    "$game" bench --scene "$scene" --n "$n" --frames "$frames" "${window[@]}" --json-out "$out" >/dev/null
  done
done
python3 - "$out" <<'PY'
import json, statistics, sys, collections
rows = [json.loads(l) for l in open(sys.argv[1])]
groups = collections.OrderedDict()
for r in rows:
    groups.setdefault((r["scene"], r["n"], r["window"]), []).append(r)
print("| scene | n | runs | frame ms (median) | p90 ms | CPU ms | startup ms |")
print("|---|---|---|---|---|---|---|")
for (scene, n, window), v in groups.items():
    m = lambda f: statistics.median(x[f] for x in v)
    print(f"| {scene}{' (window)' if window else ''} | {n if n is not None else ''} | {len(v)} | {m('median_frame_ms'):.1f} | {m('p90_frame_ms'):.1f} | {m('cpu_frame_ms'):.2f} | {m('startup_ms'):.0f} |")
PY
