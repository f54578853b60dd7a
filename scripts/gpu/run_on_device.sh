#!/usr/bin/env bash
# Builds the GPU test and benchmark binaries HERE (the build machine has nvcc but no GPU) and
# bundles them, with the shared libraries the device machine (Ubuntu 24.04, CUDA 13, no Debian
# packages) lacks, into .device/ (ignored by git). Then run on the device, in one call:
#
#     run(command="bash .device/device_run.sh all", carry=[".device"])
#
# Usage: scripts/gpu/run_on_device.sh [BUILD_DIR]   (default build-gpu)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build-gpu}
bundle=$root/.device

cmake -S "$root" -B "$build" -G Ninja -DFPC_BUILD_OIIO=OFF -DCMAKE_CUDA_ARCHITECTURES=90 \
      -DCMAKE_BUILD_TYPE=Release >/dev/null
ninja -C "$build" flatten_cuda_test fpc_gpu_bench fpc-deep-random fpc_table1

rm -rf "$bundle"
mkdir -p "$bundle/bin" "$bundle/lib"
bins=("$build/tests/flatten_cuda_test" "$build/bench/gpu/fpc_gpu_bench" "$build/samples/fpc-deep-random"
      "$build/bench/fpc_table1")
cp "${bins[@]}" "$bundle/bin/"
# Non-system libraries: fpc itself, OpenEXR 3.1 (+ Iex, IlmThread, Imath), oneTBB, the CUDA
# runtime, libdeflate. glibc, libstdc++, libgcc_s, libz are on the device machine already.
for lib in $(ldd "${bins[@]}" | awk '/=>/ {print $3}' | sort -u); do
  case "$(basename "$lib")" in
    libfpc_core*|libOpenEXR*|libIex*|libIlmThread*|libImath*|libtbb*|libcudart*|libgtest*|libdeflate*)
      cp -L "$lib" "$bundle/lib/" ;;
  esac
done
cp "$root/scripts/gpu/device_run.sh" "$bundle/"
du -sh "$bundle"
ls -l "$bundle/bin" "$bundle/lib"
