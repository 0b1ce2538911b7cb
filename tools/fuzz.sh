#!/usr/bin/env bash
# Fuzzes the C ABI with libFuzzer under ASan and UBSan for N seconds
# (default 60; further arguments go to libFuzzer), installing Debian's clang
# and its runtime if absent.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v clang++ >/dev/null || ! ls /usr/lib/llvm-*/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends clang libclang-rt-14-dev libeigen3-dev >/dev/null
fi
secs=${1:-60}; [ $# -gt 0 ] && shift
exec sh tests/fuzz/run.sh "$secs" "$@"
