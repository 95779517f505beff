#!/usr/bin/env bash
# Installs the build into a temporary prefix, then configures, builds and runs a program outside
# the tree that finds dustdome with find_package and links its libraries. Arguments: the build
# directory and the source directory.
set -euo pipefail
build=$1 src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
test -x "$work/prefix/bin/dustdome" || { echo "dustdome was not installed in bin/"; exit 1; }
"$work/prefix/bin/dustdome" --version
cmake -S "$src/tests/install_consumer" -B "$work/consumer" -G Ninja \
      -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" || { cat "$work/configure.log"; exit 1; }
cmake --build "$work/consumer" > "$work/build.log" || { cat "$work/build.log"; exit 1; }
out=$("$work/consumer/consumer")
echo "$out"
[[ $out == "A_B/A_V 1.325, face size for 4K 2608" ]]
