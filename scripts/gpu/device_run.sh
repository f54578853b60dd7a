#!/usr/bin/env bash
# Runs on the device machine from the repository root, after scripts/gpu/run_on_device.sh has
# filled .device/ here and the call carried it: GPU tests, compute-sanitizer memcheck and
# racecheck, and the benchmarks, each with its own time limit, logs under $OUT.
#
# Usage: bash .device/device_run.sh MODE...   MODE: tests sanitize sorts fig4 file table1 (default:
# all of them; a full run is longer than one 10-minute call, so split it over two or three),
# sweep: figure 4's three GPU schedules at 64M and 1M without the CPU ones, profile: ncu's
# summary of one kernel (PROFILE_KERNEL, PROFILE_ARGS) per library, kernels: ncu's duration of
# every kernel of figure 4's Auto runs (two warm-ups and one timed) per KERNEL_CASES
# (ORDER:DEPTH ..., at KERNEL_FRAGMENTS, default 1M), to set the kernels against the run's time, or
# compare: figure 4's Auto at 64M and 1M over each library in .device/variants/NAME/lib
# (FPC_DEVICE_BASE makes variants/base; any other libfpc_core put there is timed too) and this
# build's, in turn, under the same binaries (COMPARE_POLICY adds a run of this build per --policy
# in it, separated by spaces; COMPARE_ARGS are more fig4 arguments for every run, --tail N say;
# COMPARE_SIZES trims the sizes).
set -uo pipefail
modes=" ${*:-tests sanitize sorts fig4 file table1} "
want() { [[ $modes == *" $1 "* ]]; }
here=$(cd "$(dirname "$0")" && pwd)
out=${OUT:-/tmp/fpc-out}
# Libraries under variants/ may come gzipped (the call carries at most 64 MiB).
find "$here/variants" -name '*.gz' -exec gunzip -f {} + 2>/dev/null
mkdir -p "$out"
export LD_LIBRARY_PATH="$here/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export PATH="$PATH:/usr/local/cuda/bin"
bin=$here/bin
summary=$out/summary.txt
: >"$summary"
# At most 8 files come back from $OUT: the summary, and every log and CSV in one archive, packed
# on any exit (also when the call's time limit stops the script).
pack() {
  tar -C "$out" -czf /tmp/fpc-logs.tgz --exclude=summary.txt .
  find "$out" -mindepth 1 ! -name summary.txt -delete
  mv /tmp/fpc-logs.tgz "$out/logs.tgz"
}
trap pack EXIT

step() { # step NAME LIMIT_SECONDS COMMAND...
  local name=$1 limit=$2; shift 2
  local t0=$SECONDS
  echo "=== $name (limit ${limit}s): $*" | tee -a "$summary"
  timeout "$limit" "$@" >"$out/$name.log" 2>&1
  local rc=$?
  echo "=== $name: rc=$rc in $((SECONDS - t0))s" | tee -a "$summary"
  tail -n 25 "$out/$name.log" | tee -a "$summary"
}

{
  nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm,clocks.max.mem --format=csv
  nproc
} 2>&1 | tee -a "$summary"

fig4_depths=1,2,3,4,6,8,12,16,24,32,48,64,96,128,256,1024,4096 # the sweep's and compare's
work=/tmp/fpc-e2e
mkdir -p "$work"
if want file; then # the 100M-sample input is generated in the background while the tests run
  echo "=== generate (background): 3840x2160, mean 12.5 spp" | tee -a "$summary"
  ( t0=$SECONDS; "$bin/fpc-deep-random" --width 3840 --height 2160 --mean-spp 12.5 --max-spp 2000 \
      --seed 7 -o "$work/deep.exr" >"$out/generate.log" 2>&1; echo "rc=$? in $((SECONDS - t0))s" >>"$out/generate.log" ) &
  gen_pid=$!
fi
if want tests; then
  step tests ${T_TESTS:-100} "$bin/flatten_cuda_test" --gtest_brief=1
fi
if want sanitize; then
  step memcheck ${T_MEMCHECK:-100} compute-sanitizer --tool memcheck --error-exitcode 3 \
    "$bin/flatten_cuda_test" --gtest_brief=1 \
    --gtest_filter="${MEMCHECK_FILTER:-Random/CudaFlattenSuite.EverySchedulesEqualsReference/*:CudaFlatten.*}"
  step racecheck ${T_RACECHECK:-70} compute-sanitizer --tool racecheck --error-exitcode 3 \
    "$bin/flatten_cuda_test" --gtest_brief=1 \
    --gtest_filter='Random/CudaFlattenSuite.EverySchedulesEqualsReference/UnsortedPoints:Random/CudaFlattenSuite.EverySchedulesEqualsReference/OverlappingAndCoincidentVolumes:Random/CudaFlattenSuite.EverySchedulesEqualsReference/PixelWith10000Samples:CudaFlatten.DeviceResident*'
fi
if want file; then
  wait "$gen_pid"
  cat "$out/generate.log" | tail -3 | tee -a "$summary"
  ls -l "$work" | tee -a "$summary"
fi
if want fig4; then # the whole sweep; FIG4_64M_DEPTHS trims the 64M one when device time is short
  step fig4_1M ${T_FIG4:-200} "$bin/fpc_gpu_bench" fig4 --cpu --reps 7 --fragments 1M --csv "$out/fig4_1M.csv"
  step fig4_64M ${T_FIG4:-200} "$bin/fpc_gpu_bench" fig4 --cpu --reps 5 --fragments 64M \
    --depths "${FIG4_64M_DEPTHS:-1,2,4,8,16,32,64,128,256,512,1024,2048,4096}" --csv "$out/fig4_64M.csv"
fi
if want sweep; then # figure 4's GPU schedules side by side (PPC, FPC, Auto), no CPU ones
  step sweep_64M ${T_SWEEP:-240} "$bin/fpc_gpu_bench" fig4 --reps 3 --fragments 64M \
    --depths "${SWEEP_DEPTHS:-$fig4_depths}" --csv "$out/sweep_64M.csv"
  step sweep_1M ${T_SWEEP:-240} "$bin/fpc_gpu_bench" fig4 --reps 21 --fragments 1M \
    --depths "${SWEEP_DEPTHS:-$fig4_depths}" --csv "$out/sweep_1M.csv"
fi
if want file; then
  step file ${T_FILE:-70} "$bin/fpc_gpu_bench" file "$work/deep.exr" "$work"
fi
if want sorts; then
  step sorts ${T_SORTS:-45} "$bin/fpc_gpu_bench" sorts --depths "${SORT_DEPTHS:-4,32,256,1024,2048,4096}"
fi
# Libraries to time beside this build's: .device/variants/NAME/lib, each first in the search path.
variants=()
for dir in "$here"/variants/*/lib; do [[ -d $dir ]] && variants+=("$(basename "$(dirname "$dir")")"); done
library_path() { # library_path VARIANT: the search path that loads VARIANT's libfpc_core
  if [[ $1 == new ]]; then echo "$here/lib"; else echo "$here/variants/$1/lib:$here/lib"; fi
}
if want profile; then # ncu on one launch of PROFILE_KERNEL in a figure 4 run, per library
  for variant in "${variants[@]}" new; do
    step "profile_$variant" ${T_PROFILE:-90} env LD_LIBRARY_PATH="$(library_path "$variant")" \
      ncu --kernel-name "regex:${PROFILE_KERNEL:-shallow_kernel}" --launch-skip 2 --launch-count 1 \
      --section SpeedOfLight --section Occupancy --section WarpStateStats \
      --section MemoryWorkloadAnalysis "$bin/fpc_gpu_bench" fig4 --auto-only --reps 1 \
      ${PROFILE_ARGS:---fragments 64M --depths 1 --order sorted}
  done
fi
if want kernels; then # every kernel's duration in one Auto run (the third), per KERNEL_CASES
  for case in ${KERNEL_CASES:-sorted:2 sorted:32 sorted:96 sorted:4096 unsorted:1 unsorted:4096}; do
    order=${case%%:*} depth=${case##*:}
    step "kernels_${order}_$depth" ${T_KERNELS:-60} ncu --clock-control none --csv \
      --metrics gpu__time_duration.sum "$bin/fpc_gpu_bench" fig4 --auto-only --reps 1 \
      --fragments "${KERNEL_FRAGMENTS:-1M}" --depths "$depth" --order "$order"
  done
fi
if want compare; then
  depths=${COMPARE_DEPTHS:-$fig4_depths}
  cat "$here"/variants/*/REV 2>/dev/null | tee -a "$summary"
  for size in ${COMPARE_SIZES:-64M 1M}; do
    reps=3; [[ $size == 1M ]] && reps=7
    n=0
    for variant in "${variants[@]}" new ${COMPARE_POLICY:-}; do
      lib=$here/lib extra=() name=$variant
      if [[ $variant == new || -d $here/variants/$variant/lib ]]; then
        lib=$(library_path "$variant")
      else
        extra=(--policy "$variant"); name=policy$((++n))
      fi
      step "compare_${size}_$name" ${T_COMPARE:-90} env LD_LIBRARY_PATH="$lib" \
        "$bin/fpc_gpu_bench" fig4 --auto-only --fragments "$size" --depths "$depths" \
        --reps "$reps" "${extra[@]}" ${COMPARE_ARGS:-} --csv "$out/compare_${size}_$name.csv"
    done
  done
fi
if want table1; then # the paper's Table 1 on the four sample scenes, CPU and GPU columns
  step table1 ${T_TABLE1:-200} "$bin/fpc_table1" --reps 5
  step table1_sorted ${T_TABLE1:-200} "$bin/fpc_table1" --reps 5 --sorted
fi
echo "done" | tee -a "$summary"
