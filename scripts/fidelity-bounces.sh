#!/usr/bin/env bash
# Raster against the reference's three light models (the raster path's own unoccluded one, one
# bounce with occlusion, every bounce) for the helmet and the sphere grid, the full image and
# its terms, with both images' mean luminance by band of the reference's (docs/fidelity.md,
# "Every bounce"). Usage: scripts/fidelity-bounces.sh GAME OUT_DIR [SPP]
set -euo pipefail
game=$1; out=$2; spp=${3:-256}
assets=${PBR_ASSETS:-$(dirname "$0")/../../shared/assets}
env=$assets/env/spiaggia_di_mondello_1k.hdr
mkdir -p "$out"
for scene in helmet grid; do
  model=grid
  [ "$scene" = helmet ] && model=$assets/models/DamagedHelmet/glTF/DamagedHelmet.gltf
  common=(--model "$model" --env "$env" --width 256 --height 256 --background transparent)
  for mode in full direct ibl-diffuse ibl-specular; do
    "$game" render --out "$out/$scene-$mode-raster.exr" "${common[@]}" --mode "$mode" > /dev/null
    for light in unoccluded one all; do
      case $light in
        unoccluded) options=(--unoccluded) ;;
        one) options=(--bounces 1) ;;
        all) options=() ;;
      esac
      base=$out/$scene-$mode-$light
      "$game" reference --quiet --out "$base.exr" "${common[@]}" --mode "$mode" --spp "$spp" "${options[@]}" > "$base.json"
      "$game" compare "$base.exr" "$out/$scene-$mode-raster.exr" > "$base-compare.json"
    done
  done
done
echo "$out"
