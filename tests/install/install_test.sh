#!/usr/bin/env bash
# Installs the built fpc into a scratch prefix, builds tests/install/consumer against it with
# find_package(fpc), and runs it. Arguments: <build dir> <source dir> <scratch dir>.
set -euo pipefail
build="$1" source="$2" scratch="$3"
rm -rf "$scratch"
cmake --install "$build" --prefix "$scratch/prefix" > "$scratch.install.log" 2>&1 ||
  { cat "$scratch.install.log"; exit 1; }
cmake -S "$source/tests/install/consumer" -B "$scratch/consumer" \
  -DCMAKE_PREFIX_PATH="$scratch/prefix" -DCMAKE_BUILD_TYPE=Release
cmake --build "$scratch/consumer"
"$scratch/consumer/fpc_consumer"
