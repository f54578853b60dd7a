#!/usr/bin/env bash
# Builds the GPU test and benchmark binaries HERE (the build machine has nvcc but no GPU) and
# bundles them, with the shared libraries the device machine (Ubuntu 24.04, CUDA 13, no Debian
# packages) lacks, into .device/ (ignored by git). Then run on the device, in one call:
#
#     run(command="bash .device/device_run.sh all", carry=[".device"])
#
# Usage: scripts/gpu/run_on_device.sh [BUILD_DIR]   (default build-gpu)
# With FPC_DEVICE_FPCTOOL=1 the bundle also holds fpctool (EXR outputs only: its OpenImageIO
# module stays behind) and the OpenColorIO libraries it links, for --backend cuda runs.
# With FPC_DEVICE_BASE=REV it also holds REV's libfpc_core in .device/variants/base/lib (built in
# a git worktree under build-base/), for device_run.sh's compare mode: the same binaries timed
# over every library under .device/variants/ and this build's in one call. REV must keep this
# tree's public headers and core/src/cuda/flatten_cuda_pvt.h (the binaries' ABI: the benchmark
# and the tests pass GpuSchedulePolicy, and a library without its newer fields misreads them).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build-gpu}
bundle=$root/.device
with_fpctool=${FPC_DEVICE_FPCTOOL:-0}
base_rev=${FPC_DEVICE_BASE:-}

oiio=OFF
[[ $with_fpctool == 1 ]] && oiio=ON
cmake -S "$root" -B "$build" -G Ninja -DFPC_BUILD_OIIO=$oiio -DCMAKE_CUDA_ARCHITECTURES=90 \
      -DCMAKE_BUILD_TYPE=Release >/dev/null
targets=(flatten_cuda_test fpc_gpu_bench fpc-deep-random fpc_table1 fpc_bench_filtered)
[[ $with_fpctool == 1 ]] && targets+=(fpctool)
ninja -C "$build" -j2 "${targets[@]}"

rm -rf "$bundle"
mkdir -p "$bundle/bin" "$bundle/lib"
bins=("$build/tests/flatten_cuda_test" "$build/bench/gpu/fpc_gpu_bench" "$build/samples/fpc-deep-random"
      "$build/bench/fpc_table1" "$build/bench/fpc_bench_filtered")
[[ $with_fpctool == 1 ]] && bins+=("$build/oiio-plugin/fpctool")
cp "${bins[@]}" "$bundle/bin/"
# Non-system libraries: fpc itself, OpenEXR 3.1 (+ Iex, IlmThread, Imath), oneTBB, the CUDA
# runtime, libdeflate, and for fpctool OpenColorIO 2.1 with yaml-cpp, pystring and expat.
# glibc, libstdc++, libgcc_s, libz are on the device machine already.
for lib in $(ldd "${bins[@]}" | awk '/=>/ {print $3}' | sort -u); do
  case "$(basename "$lib")" in
    libfpc_core*|libOpenEXR*|libIex*|libIlmThread*|libImath*|libtbb*|libcudart*|libgtest*|libdeflate*|\
    libOpenColorIO*|libyaml-cpp*|libpystring*|libexpat*)
      cp -L "$lib" "$bundle/lib/" ;;
  esac
done
# The call carries at most 64 MiB with the working tree: no debug sections in the bundle.
strip --strip-debug "$bundle"/lib/libfpc_core* "$bundle"/bin/*
if [[ -n $base_rev ]]; then
  base_src=$root/build-base/src
  git -C "$root" worktree remove --force "$base_src" 2>/dev/null || rm -rf "$base_src"
  git -C "$root" worktree add --detach "$base_src" "$base_rev" >/dev/null
  cmake -S "$base_src" -B "$root/build-base/build" -G Ninja -DFPC_BUILD_OIIO=OFF \
        -DFPC_BUILD_TESTS=OFF -DCMAKE_CUDA_ARCHITECTURES=90 -DCMAKE_BUILD_TYPE=Release >/dev/null
  ninja -C "$root/build-base/build" -j2 fpc_core
  variant=$bundle/variants/base
  mkdir -p "$variant/lib"
  soname=$(basename "$bundle"/lib/libfpc_core.so.*) # the one name the binaries load
  cp -L "$root/build-base/build/core/$soname" "$variant/lib/"
  strip --strip-debug "$variant"/lib/*
  gzip "$variant"/lib/* # a quarter of the size: device_run.sh unpacks every variant
  git -C "$root" worktree remove --force "$base_src"
  echo "base: $(git -C "$root" rev-parse --short "$base_rev")" >"$variant/REV"
fi
cp "$root/scripts/gpu/device_run.sh" "$bundle/"
du -sh "$bundle"
ls -l "$bundle/bin" "$bundle/lib"
