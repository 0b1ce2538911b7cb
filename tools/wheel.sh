#!/usr/bin/env bash
# Builds the binary wheel with pip only, as on a machine without Debian's Eigen:
# the system Eigen's CMake package is hidden from find_package, so the build
# must take Eigen from PyPI (cmeel-eigen, a build requirement). Checks that it
# did (CMake's message and every compile command), repairs the wheel with
# auditwheel (patchelf from PyPI), installs it into a fresh venv and runs a
# short pytest selection against the installed package (parameters, errors,
# paths, the 3D batch, the package's shape: about 130 cases).
#
#   bash tools/wheel.sh [OUT]    # the repaired wheel goes to OUT (default build/wheelhouse)
#
# Scratch files (two venvs, the raw wheel, the CMake build) go to
# build/wheel-work, which this script empties at its start; nothing else is
# written or removed. Exit code 2: a check failed before tests ran.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
out=${1:-build/wheelhouse}
work=build/wheel-work
rm -rf "$work"
mkdir -p "$work" "$out"
fail() { echo "wheel: $*" >&2; exit 2; }

python3 -m venv "$work/tools"
"$work/tools/bin/pip" install -q auditwheel patchelf
export PATH="$root/$work/tools/bin:$PATH"   # auditwheel runs patchelf from PATH

# 1. the wheel, with the system Eigen hidden (Debian: /usr/share/eigen3/cmake; others: lib/cmake/eigen3)
hide="/usr/share/eigen3/cmake;/usr/lib/cmake/eigen3;/usr/local/share/eigen3/cmake;/usr/local/lib/cmake/eigen3"
"$work/tools/bin/pip" wheel . --no-deps -w "$work/raw" -v \
  -C build-dir="$work/cmake" \
  -C cmake.define.CMAKE_IGNORE_PATH="$hide" \
  -C cmake.define.CMAKE_EXPORT_COMPILE_COMMANDS=ON > "$work/build.log" 2>&1 \
  || { tail -n 30 "$work/build.log" >&2; fail "pip wheel failed (log: $work/build.log)"; }
eigen=$(grep -o 'infilljoint: Eigen [^ ]* from [^ ]*' "$work/build.log" | head -n1)
echo "wheel: $eigen"
case "$eigen" in *cmeel.prefix*) ;; *) fail "the build did not take cmeel-eigen's Eigen: '$eigen'";; esac
cc="$work/cmake/compile_commands.json"
[ -s "$cc" ] || fail "no $cc"
grep -q '/usr/include/eigen3' "$cc" && fail "a compile command includes /usr/include/eigen3 ($cc)"
grep -q 'cmeel.prefix/include/eigen3' "$cc" || fail "no compile command includes cmeel's Eigen ($cc)"

# 2. repaired: a manylinux tag, any library outside the wheel grafted in
"$work/tools/bin/auditwheel" repair -w "$out" "$work"/raw/infilljoint-*.whl > "$work/repair.log" 2>&1 \
  || { cat "$work/repair.log" >&2; fail "auditwheel repair failed"; }
whl=$(ls -t "$out"/infilljoint-*manylinux*.whl | head -n1)
echo "wheel: $whl"

# 3. installed into a clean venv and tested from outside the source tree
python3 -m venv "$work/test"
"$work/test/bin/pip" install -q "$whl" pytest hypothesis scipy
where=$(cd "$work" && "$root/$work/test/bin/python" -c 'import infilljoint; print(infilljoint.__file__)')
case "$where" in "$root/$work/test/"*) ;; *) fail "the tests would import infilljoint from $where, not the wheel";; esac
cd "$work"
"$root/$work/test/bin/python" -m pytest -q -p no:cacheprovider --rootdir "$root" -c "$root/pyproject.toml" \
  "$root/tests/python/test_parameters.py" "$root/tests/python/test_errors.py" "$root/tests/python/test_paths.py" \
  "$root/tests/python/test_batch3d.py" "$root/tests/python/test_package.py" "$root/tests/python/test_stub.py" \
  "$root/tests/python/test_doctests.py"
