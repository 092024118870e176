#!/usr/bin/env bash
# The raster path's error against the reference renderer in the raster path's own light model
# (--unoccluded: the first surface's light, nothing occluded, so that the difference is the
# approximation alone) at 512², per scene and mode, and per roughness column and metallic row of
# the grid: the tables of docs/fidelity.md. scripts/fidelity-bounces.sh measures it against every
# bounce.
#   SPP=64 scripts/fidelity.sh [OUT_DIR]
# Needs a release build (cargo build --release, or GAME=path/to/game) and the shared assets (PBR_ASSETS or ../shared/assets).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/fidelity}; mkdir -p "$out"
spp=${SPP:-64}; size=512
assets=${PBR_ASSETS:-../shared/assets}
game=${GAME:-target/release/game}
band() { # mean FLIP of a vertical (v) or horizontal (h) band i of 7 over the grid's square
  local img=$1 dir=$2 i=$3 lo=104 span=304
  local a=$(( lo + i * span / 7 )) b=$(( lo + (i + 1) * span / 7 ))
  local geom
  if [[ $dir == v ]]; then geom="$(( b - a ))x${span}+${a}+${lo}"; else geom="${span}x$(( b - a ))+${lo}+${a}"; fi
  # The false-colour map is (min(3e,1), clamp(3e-1), clamp(3e-2)): e is the mean of the channels.
  convert "$img" -crop "$geom" -fx "(r+g+b)/3" -format "%[fx:mean]" info:
}
echo "| scene | mode | mean FLIP | p99 FLIP | RMSE |"
echo "|---|---|---|---|---|"
# SCENES="MODEL PANORAMA;..." measures only those (the built-in figures by name).
default_scenes="grid spiaggia_di_mondello_1k.hdr;grid chinese_garden_1k.hdr;$assets/models/DamagedHelmet/glTF/DamagedHelmet.gltf spiaggia_di_mondello_1k.hdr;clearcoat-grid spiaggia_di_mondello_1k.hdr;specular-grid spiaggia_di_mondello_1k.hdr;anisotropy-grid spiaggia_di_mondello_1k.hdr;iridescence-grid spiaggia_di_mondello_1k.hdr;sheen-grid spiaggia_di_mondello_1k.hdr;transmission-grid spiaggia_di_mondello_1k.hdr;diffuse-transmission-grid spiaggia_di_mondello_1k.hdr"
IFS=';' read -ra scenes <<< "${SCENES:-$default_scenes}"
for scene in "${scenes[@]}"; do
  set -- $scene
  model=$1 env=$assets/env/$2
  name="$(basename "$model" .gltf)-${2%%_*}"
  modes="full direct indirect"
  [[ $model == clearcoat-grid ]] && modes+=" clearcoat"
  [[ $model == sheen-grid ]] && modes+=" sheen direct-sheen ibl-sheen"
  [[ $model == transmission-grid ]] && modes+=" transmission direct-transmission ibl-transmission"
  [[ $model == diffuse-transmission-grid ]] && modes+=" diffuse-transmission direct-diffuse-transmission ibl-diffuse-transmission"
  for mode in $modes; do
    for ms in off on; do
      flag=--no-multiscatter; [[ $ms == on ]] && flag=
      args=(--model "$model" --env "$env" --width $size --height $size --mode $mode --background 0.2,0.2,0.2 $flag)
      [[ $ms == on && ( $mode == direct || $mode == clearcoat || $mode == *sheen || $mode == *transmission ) ]] && continue
      # No shadows on the raster side: the unoccluded model has none (fidelity-shadows.sh
      # measures them).
      $game render --out "$out/$name-$mode-$ms.exr" "${args[@]}" --no-shadows >/dev/null
      # The reference with the same multiscatter setting: Kulla-Conty's lobe when it is on.
      [[ -f $out/$name-$mode-$ms-ref.exr ]] || $game reference --quiet --unoccluded --spp "$spp" --out "$out/$name-$mode-$ms-ref.exr" "${args[@]}" >/dev/null
      json=$($game compare "$out/$name-$mode-$ms-ref.exr" "$out/$name-$mode-$ms.exr" --diff "$out/$name-$mode-$ms-flip.png")
      read -r mean p99 rmse < <(python3 -c "import json,sys; d=json.loads(sys.argv[1]); print(f\"{d['mean_flip']:.4f} {d['p99_flip']:.4f} {d['rmse']:.4f}\")" "$json")
      label=$mode; [[ $mode != direct && $mode != clearcoat && $mode != *sheen && $mode != *transmission ]] && label="$mode (multiscatter $ms)"
      echo "| $name | $label | $mean | $p99 | $rmse |"
    done
  done
done
echo
echo "Grids, full, multiscatter off: mean FLIP per column (left to right) and row (top to bottom)"
echo
for grid in "grid-spiaggia roughness metallic" "grid-chinese roughness metallic" \
  "clearcoat-grid-spiaggia coat-roughness coat" "specular-grid-spiaggia ior specular" \
  "anisotropy-grid-spiaggia rotation anisotropy" "iridescence-grid-spiaggia thickness iridescence" \
  "sheen-grid-spiaggia sheen-roughness sheen" "transmission-grid-spiaggia roughness ior" \
  "diffuse-transmission-grid-spiaggia colour diffuse-transmission"; do
  set -- $grid
  name=$1 across=$2 down=$3
  [[ -f $out/$name-full-off-flip.png ]] || continue
  cols=""; rows=""
  for i in 0 1 2 3 4 5 6; do
    cols+=" $(printf %.4f "$(band "$out/$name-full-off-flip.png" v $i)") |"
    rows+=" $(printf %.4f "$(band "$out/$name-full-off-flip.png" h $i)") |"
  done
  echo "| $name $across, by column |$cols"
  echo "| $name $down, by row |$rows"
done
