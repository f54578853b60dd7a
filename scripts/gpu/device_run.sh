#!/usr/bin/env bash
# Runs on the device machine from the repository root, after scripts/gpu/run_on_device.sh has
# filled .device/ here and the call carried it: GPU tests, compute-sanitizer memcheck and
# racecheck, and the benchmarks, each with its own time limit, logs under $OUT.
#
# Usage: bash .device/device_run.sh MODE...   MODE: tests sanitize sorts fig4 file (default:
# all of them; a full run is longer than one 10-minute call, so split it over two or three).
set -uo pipefail
modes=" ${*:-tests sanitize sorts fig4 file} "
want() { [[ $modes == *" $1 "* ]]; }
here=$(cd "$(dirname "$0")" && pwd)
out=${OUT:-/tmp/fpc-out}
mkdir -p "$out"
export LD_LIBRARY_PATH="$here/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export PATH="$PATH:/usr/local/cuda/bin"
bin=$here/bin
summary=$out/summary.txt
: >"$summary"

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

large='CudaFlattenLarge.*'
if want tests; then
  step tests 150 "$bin/flatten_cuda_test" --gtest_brief=1
fi
if want sanitize; then
  step memcheck 200 compute-sanitizer --tool memcheck --error-exitcode 3 \
    "$bin/flatten_cuda_test" --gtest_brief=1 --gtest_filter="-$large"
  step racecheck 150 compute-sanitizer --tool racecheck --error-exitcode 3 \
    "$bin/flatten_cuda_test" --gtest_brief=1 \
    --gtest_filter='Random/CudaFlattenSuite.EverySchedulesEqualsReference/*:CudaFlatten.*'
fi
if want sorts; then
  step sorts 90 "$bin/fpc_gpu_bench" sorts
fi
if want fig4; then
  step fig4 420 "$bin/fpc_gpu_bench" fig4 --cpu --csv "$out/fig4.csv"
fi
if want file; then
  work=/tmp/fpc-e2e
  mkdir -p "$work"
  step generate 200 "$bin/fpc-deep-random" --width 3840 --height 2160 --mean-spp 12.5 \
    --max-spp 2000 --seed 7 -o "$work/deep.exr"
  ls -l "$work" >>"$summary" 2>&1
  step file 300 "$bin/fpc_gpu_bench" file "$work/deep.exr" "$work"
fi
echo "done" | tee -a "$summary"
