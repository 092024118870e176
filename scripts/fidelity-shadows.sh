#!/usr/bin/env bash
# The shadow maps against the reference renderer's shadow rays: the direct light (--mode direct,
# single scattering on both sides) of four scenes on the floor at 512², raster with shadows and
# without (--no-shadows) against the reference's one-bounce direct light (--bounces 1: every light
# behind a shadow ray): the "Shadows" table of docs/fidelity.md.
#   SPP=64 scripts/fidelity-shadows.sh [OUT_DIR]
# Needs a release build (cargo build --release, or GAME=path/to/game) and the shared assets
# (PBR_ASSETS or ../shared/assets).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/fidelity-shadows}; mkdir -p "$out"
spp=${SPP:-64}; size=512
assets=${PBR_ASSETS:-../shared/assets}
game=${GAME:-target/release/game}
helmet=$assets/models/DamagedHelmet/glTF/DamagedHelmet.gltf
common=(--width $size --height $size --mode direct --background 0.2,0.2,0.2 --no-multiscatter --floor --camera-orbit 25,65 --target 0,-0.2,0)
declare -A scenes=(
  [helmet-low-sun]="--model $helmet --light-dir -0.9,-0.28,-0.33"
  [grid-sun]="--model grid --light-dir -0.3,-0.6,0.7"
  [grid-spot]="--model grid --light-intensity 0 --light spot:position=1.2,2.2,2.0:direction=-1.2,-2.6,-2.0:intensity=25:inner=25:outer=35"
  [helmet-point]="--model $helmet --light-intensity 0 --light point:position=0.9,1.3,1.1:intensity=12"
)
echo "| scene | raster | mean FLIP | p99 FLIP | RMSE |"
echo "|---|---|---|---|---|"
for name in helmet-low-sun grid-sun grid-spot helmet-point; do
  read -r -a args <<< "${scenes[$name]}"
  [[ -f $out/$name-ref.exr ]] || $game reference --quiet --bounces 1 --spp "$spp" --out "$out/$name-ref.exr" "${common[@]}" "${args[@]}" >/dev/null
  for shadows in on off; do
    flag=(); [[ $shadows == off ]] && flag=(--no-shadows)
    $game render --out "$out/$name-$shadows.exr" "${common[@]}" "${args[@]}" "${flag[@]}" >/dev/null
    json=$($game compare "$out/$name-ref.exr" "$out/$name-$shadows.exr" --diff "$out/$name-$shadows-flip.png")
    read -r mean p99 rmse < <(python3 -c "import json,sys; d=json.loads(sys.argv[1]); print(f\"{d['mean_flip']:.4f} {d['p99_flip']:.4f} {d['rmse']:.4f}\")" "$json")
    echo "| $name | shadows $shadows | $mean | $p99 | $rmse |"
  done
done
