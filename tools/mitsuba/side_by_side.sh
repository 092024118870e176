#!/usr/bin/env bash
# The helmet at 512x512, 64 spp, every bounce: `game reference` and Mitsuba 3 (tools/mitsuba/
# helmet.py, llvm_ad_rgb, path, max_depth -1) interleaved, RUNS times each, in one session
# (docs/benchmarks.md, "Reference renderer"). Prints one line per run and the medians.
# Usage: tools/mitsuba/side_by_side.sh GAME [RUNS] [EXTRA game reference OPTIONS...]
set -euo pipefail
game=$1; runs=${2:-5}; shift $(( $# >= 2 ? 2 : 1 ))
here=$(dirname "$0")
assets=${PBR_ASSETS:-$here/../../../shared/assets}
model=$assets/models/DamagedHelmet/glTF/DamagedHelmet.gltf
env=$assets/env/spiaggia_di_mondello_1k.hdr
ours=(); theirs=()
for i in $(seq "$runs"); do
  line=$("$game" reference --quiet --out /tmp/side-by-side.exr --model "$model" --env "$env" \
    --width 512 --height 512 --spp 64 "$@")
  t=$(python3 -c 'import json,sys; d=json.loads(sys.argv[1]); print(d["trace_s"])' "$line")
  echo "ours    run $i: $t s  $(python3 -c 'import json,sys; d=json.loads(sys.argv[1]); print("samples/s %.2fM rays/s %.2fM mean path %.3f" % (d["samples_per_second"]/1e6, d["rays_per_second"]/1e6, d["mean_path_length"]))' "$line")"
  ours+=("$t")
  m=$(python3 "$here/helmet.py" --model "$model" --env "$env" --runs 2 2>/dev/null | tail -1)
  t=$(python3 -c 'import json,sys; d=json.loads(sys.argv[1]); print(d["warm_median_seconds"], d["cold_seconds"])' "$m")
  echo "mitsuba run $i: warm ${t% *} s, first of its process ${t#* } s"
  theirs+=("${t% *}")
done
python3 - "${ours[*]}" "${theirs[*]}" <<'PY'
import statistics, sys
ours = [float(x) for x in sys.argv[1].split()]
theirs = [float(x) for x in sys.argv[2].split()]
o, t = statistics.median(ours), statistics.median(theirs)
print(f"median: ours {o:.2f} s, mitsuba {t:.2f} s, ratio {o / t:.2f}")
PY
