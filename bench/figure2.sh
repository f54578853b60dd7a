#!/usr/bin/env bash
# figure2.sh: the data of the paper's Figure 2, samples per pixel of the 3000-particle system
# seen from the side and head-on, and its plot.
#
# Usage: bench/figure2.sh [--build DIR] [--out DIR]
#   --build DIR  fpc build folder holding samples/fpc-particles, bench/fpc_spp_histogram and
#                oiio-plugin/fpctool (default: $FPC_BUILD, else build in the repository)
#   --out DIR    where the deep files, the data and the plots go (default:
#                ${TMPDIR:-/tmp}/fpc-figure2)
#
# Writes particles_side.exr and particles_front.exr (fpc-particles at its defaults: 3000
# particles, 512 x 512, seed 1), figure2_side.tsv and figure2_front.tsv ("samples<TAB>pixels"
# for every sample count present, the histogram the paper plots on a log y axis), and
# figure2_side.png and figure2_front.png from `fpctool IN --histogram OUT.png`.

set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${FPC_BUILD:-$repo/build}
out=${TMPDIR:-/tmp}/fpc-figure2

usage() { sed -n '5,9p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [[ $# -gt 0 ]]; do
  case $1 in
    --build) build=${2:?--build needs a folder}; shift 2 ;;
    --out) out=${2:?--out needs a folder}; shift 2 ;;
    -h|--help) usage ;;
    *) echo "figure2.sh: unknown argument \"$1\"" >&2; exit 2 ;;
  esac
done

particles=$build/samples/fpc-particles
histogram=$build/bench/fpc_spp_histogram
fpctool=$build/oiio-plugin/fpctool
for program in "$particles" "$histogram" "$fpctool"; do
  [[ -x $program ]] || { echo "figure2.sh: \"$program\" is not built" >&2; exit 1; }
done
mkdir -p "$out"

for view in side front; do
  deep=$out/particles_$view.exr
  "$particles" --view "$view" -o "$deep"
  "$histogram" "$deep" > "$out/figure2_$view.tsv"
  echo "$(head -1 "$out/figure2_$view.tsv" | sed 's/^# //') -> $out/figure2_$view.tsv"
  "$fpctool" "$deep" --histogram "$out/figure2_$view.png"
  echo "  plot: $out/figure2_$view.png"
done
