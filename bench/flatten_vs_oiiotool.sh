#!/usr/bin/env bash
# flatten_vs_oiiotool.sh: fpctool --flatten against oiiotool --flatten, side by side.
#
# Usage: bench/flatten_vs_oiiotool.sh [--build DIR] [--scratch DIR] [--runs N]
#   --build DIR    fpc build folder holding samples/fpc-deep-random and fpctool
#                  (default: $FPC_BUILD, else build-bench in the repository)
#   --scratch DIR  where the generated inputs and the outputs go; never inside the repository
#                  (default: ${TMPDIR:-/tmp}/fpc-bench). Inputs already there are reused: the
#                  generator is deterministic per seed.
#   --runs N       timed runs per tool and file (default 3), alternating the tools and which of
#                  the two goes first in each round
#
# Inputs: fpc-deep-random 1920x1080, mean 20 samples per pixel (~41M samples, "1x") and mean 80
# (~166M samples, "4x"), seed 1, sorted point samples with one alpha: oiiotool's flatten is right
# on such files (SPEC.md section 8), so the outputs are compared on R, G, B, A.
# Each run is measured with GNU time (/usr/bin/time -f '%e %M': wall seconds, peak RSS in KiB);
# the table (markdown, for docs/PERFORMANCE.md) holds medians and the median over rounds of the
# per-round wall ratio. Both tools use every core (their default). Targets: fpc/oiiotool wall
# <= 0.2 and peak memory <= 0.25; fpctool peak memory 4x/1x <= 1.5. Nothing here asserts a
# timing: the script fails only when a program fails or the outputs differ.

set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${FPC_BUILD:-$repo/build-bench}
scratch=${TMPDIR:-/tmp}/fpc-bench
runs=3

usage() { sed -n '4,11p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2; }
while [[ $# -gt 0 ]]; do
  [[ $# -ge 2 ]] || usage
  case $1 in
    --build) build=$2; shift 2 ;;
    --scratch) scratch=$2; shift 2 ;;
    --runs) runs=$2; shift 2 ;;
    *) usage ;;
  esac
done
[[ $runs =~ ^[1-9][0-9]*$ ]] || usage

timer=/usr/bin/time   # GNU time (Debian package "time")
generator=$build/samples/fpc-deep-random
fpctool=$build/oiio-plugin/fpctool
for program in "$timer" "$generator" "$fpctool" "$(command -v oiiotool || echo oiiotool)"; do
  [[ -x $program ]] || { echo "flatten_vs_oiiotool: missing program $program" >&2; exit 1; }
done
case $(realpath -m "$scratch")/ in
  "$repo"/*) echo "flatten_vs_oiiotool: scratch folder $scratch is inside the repository" >&2
             exit 1 ;;
esac
mkdir -p "$scratch"

# name -> generator options
declare -A spp=([1x]=20 [4x]=80)
names=(1x 4x)

# Generates input $1 unless it exists; its generator report goes next to it (.txt).
generate() {
  local name=$1 input=$scratch/deep_random_$1.exr
  if [[ ! -s $input || ! -s $input.txt ]]; then
    echo "generating $input"
    "$generator" --width 1920 --height 1080 --mean-spp "${spp[$name]}" --max-spp 400 --seed 1 \
      -o "$input" | tee "$input.txt"
  fi
}

# Runs one timed command; appends "wall_s peak_kib" to $1.
measure() {
  local log=$1; shift
  "$timer" -f '%e %M' -o "$scratch/time.out" "$@" > /dev/null
  cat "$scratch/time.out" >> "$log"
}

median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
column_median() { awk -v c="$2" '{ print $c }' "$1" | median; }
# Median over rounds of fpc wall / oiiotool wall within the round: steadier than the ratio of
# the medians when the machine's load changes between rounds.
round_ratio_median() { paste "$1" "$2" | awk '{ print $1 / $3 }' | median; }
ratio() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", a / b }'; }
mib() { awk -v k="$1" 'BEGIN { printf "%.0f", k / 1024 }'; }
verdict() { awk -v r="$1" -v t="$2" 'BEGIN { print (r <= t) ? "meets" : "misses" }'; }

for name in "${names[@]}"; do generate "$name"; done

for name in "${names[@]}"; do
  input=$scratch/deep_random_$name.exr
  cat "$input" > /dev/null   # both tools read from the page cache
  : > "$scratch/fpc_$name.log"
  : > "$scratch/oiio_$name.log"
  for ((run = 1; run <= runs; ++run)); do
    echo "run $run/$runs on $name"
    fpc_cmd=("$fpctool" "$input" --flatten -o "$scratch/flat_fpc_$name.exr")
    oiio_cmd=(oiiotool "$input" --flatten -o "$scratch/flat_oiio_$name.exr")
    if ((run % 2)); then
      measure "$scratch/fpc_$name.log" "${fpc_cmd[@]}"
      measure "$scratch/oiio_$name.log" "${oiio_cmd[@]}"
    else
      measure "$scratch/oiio_$name.log" "${oiio_cmd[@]}"
      measure "$scratch/fpc_$name.log" "${fpc_cmd[@]}"
    fi
  done
done

# Outputs must agree on RGBA. fpctool keeps half channels half, so allow half rounding (values
# lie in [0, 1]: at most 2^-12 apart, plus float rounding). --warn 0 makes --diff print the
# mean and max errors; only --fail changes the exit status.
diff_failed=0
for name in "${names[@]}"; do
  echo "== RGBA of fpctool vs oiiotool, $name"
  if oiiotool "$scratch/flat_fpc_$name.exr" --ch R,G,B,A "$scratch/flat_oiio_$name.exr" \
       --ch R,G,B,A --fail 0.0005 --warn 0 --diff; then
    echo "RGBA of $name: fpctool and oiiotool agree within 0.0005"
  else
    diff_failed=1
  fi
done

echo
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ //'),"\
     "$(awk '/MemTotal/ { printf "%.0f GiB", $2 / 1048576 }' /proc/meminfo)"
echo "fpctool: $fpctool; oiiotool $(oiiotool --version); medians of $runs runs"
echo
echo "| input | samples | fpctool wall s | oiiotool wall s | wall fpc/oiio (<= 0.2) |" \
     "wall ratio, median of rounds | fpctool peak MiB | oiiotool peak MiB | memory fpc/oiio (<= 0.25) |"
echo "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
declare -A fpc_peak
for name in "${names[@]}"; do
  input=$scratch/deep_random_$name.exr
  samples=$(grep -o '[0-9]* samples' "$input.txt" | cut -d' ' -f1)
  fw=$(column_median "$scratch/fpc_$name.log" 1)
  ow=$(column_median "$scratch/oiio_$name.log" 1)
  fm=$(column_median "$scratch/fpc_$name.log" 2)
  om=$(column_median "$scratch/oiio_$name.log" 2)
  fpc_peak[$name]=$fm
  wr=$(ratio "$fw" "$ow")
  rr=$(round_ratio_median "$scratch/fpc_$name.log" "$scratch/oiio_$name.log" | xargs printf '%.3f')
  mr=$(ratio "$fm" "$om")
  echo "| $name | $samples | $fw | $ow | $wr ($(verdict "$wr" 0.2)) | $rr |" \
       "$(mib "$fm") | $(mib "$om") | $mr ($(verdict "$mr" 0.25)) |"
done
growth=$(ratio "${fpc_peak[4x]}" "${fpc_peak[1x]}")
echo
echo "fpctool peak memory 4x/1x: $growth ($(verdict "$growth" 1.5) the target <= 1.5)"
echo "raw runs (wall s, peak KiB): $scratch/{fpc,oiio}_{1x,4x}.log"

if ((diff_failed)); then
  echo "flatten_vs_oiiotool: fpctool and oiiotool outputs differ on RGBA" >&2
  exit 1
fi
