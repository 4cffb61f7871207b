#!/usr/bin/env bash
# Measure the peer anchors (Pinocchio ABA / RK4 step, MuJoCo RK4 mj_step) on this machine.
# Optional, not part of the test suite; downloads the packages in requirements.txt from PyPI.
#
# Usage: benches/anchors/run.sh [WORK_DIR]
#   WORK_DIR  where the virtual environment and the binaries go (default: a new temporary
#             directory); must lie outside the repository.
# Environment (defaults in brackets):
#   PYTHON [python3]  N_ABA [1000000]  N_RK4 [1000000]  N_MJ [200000]  REPS [7]
#   VARIANTS ["o3 native lib"]  Pinocchio builds: o3 = -O3 -DNDEBUG; native = the same plus
#            -march=native; lib = -O3 -DNDEBUG calling the aba precompiled in the wheel
#   PIN_MODELS ["uav_arm3"]  MJ_MODELS ["uav uav_arm1 uav_arm3"]
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$HERE/../.." && pwd)"
WORK="${1:-$(mktemp -d -t aeromanip-anchors.XXXXXX)}"
mkdir -p "$WORK"
WORK="$(cd "$WORK" && pwd)"
case "$WORK/" in
  "$REPO"/*) echo "run.sh: WORK_DIR must be outside the repository ($REPO)" >&2; exit 2 ;;
esac

PYTHON="${PYTHON:-python3}"
N_ABA="${N_ABA:-1000000}"
N_RK4="${N_RK4:-1000000}"
N_MJ="${N_MJ:-200000}"
REPS="${REPS:-7}"
VARIANTS="${VARIANTS:-o3 native lib}"
PIN_MODELS="${PIN_MODELS:-uav_arm3}"
MJ_MODELS="${MJ_MODELS:-uav uav_arm1 uav_arm3}"
MODELS="$HERE/models"
BUILD="$WORK/build"
mkdir -p "$BUILD"

echo "== work directory: $WORK"
if [ ! -x "$WORK/venv/bin/python" ]; then
  "$PYTHON" -m venv "$WORK/venv"
fi
"$WORK/venv/bin/pip" install --disable-pip-version-check -q -r "$HERE/requirements.txt"
SITE="$("$WORK/venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
P="$SITE/cmeel.prefix"   # Pinocchio, Eigen, Boost, urdfdom headers and libraries
MJ="$SITE/mujoco"        # libmujoco.so.X and include/mujoco/*.h
MJLIB="$(ls "$MJ"/libmujoco.so.* | head -n 1)"

echo "== machine"
grep -m 1 'model name' /proc/cpuinfo || true
if command -v lscpu >/dev/null; then
  lscpu | grep -E '^(Architecture|CPU\(s\)|Thread\(s\) per core|L1d cache|L2 cache|L3 cache|Hypervisor vendor)' || true
fi
echo "g++: $(g++ --version | head -n 1)"
echo "gcc: $(gcc --version | head -n 1)"
"$WORK/venv/bin/pip" list --disable-pip-version-check 2>/dev/null | grep -E '^(pin|libpinocchio|cmeel-eigen|mujoco-core) ' || true

echo "== model cross-check (MJCF vs URDF)"
"$WORK/venv/bin/python" "$HERE/check_models.py" "$MODELS"

echo "== build"
PIN_DEFS="-DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12
  -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
  -DPINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0 -DPINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0"
PIN_INC="-I$P/include -I$P/include/eigen3 -I$P/include/urdfdom_headers"
PIN_LIBS="-L$P/lib -Wl,-rpath,$P/lib -lpinocchio_parsers -lpinocchio_default -lurdfdom_model"
declare -A PIN_FLAGS=(
  [o3]="-O3 -DNDEBUG"
  # The wheel's libraries are built for baseline x86-64 (16-byte Eigen alignment). With
  # -march=native, Eigen would align heap blocks to 32/64 bytes with its own allocator and
  # free the library's plain malloc blocks wrongly (a crash); these two macros keep the
  # 16-byte, plain-malloc ABI while letting the compiler use the CPU's vector instructions.
  [native]="-O3 -DNDEBUG -march=native -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=1"
  [lib]="-O3 -DNDEBUG -DANCHOR_LIB_ABA -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION"
)
for v in $VARIANTS; do
  echo "g++ -std=c++17 ${PIN_FLAGS[$v]} pinocchio_bench.cpp -> pin_$v (about a minute)"
  # shellcheck disable=SC2086
  if ! g++ -std=c++17 ${PIN_FLAGS[$v]} $PIN_DEFS $PIN_INC "$HERE/pinocchio_bench.cpp" \
      -o "$BUILD/pin_$v" $PIN_LIBS >"$BUILD/pin_$v.log" 2>&1; then
    tail -n 40 "$BUILD/pin_$v.log" >&2
    exit 1
  fi
done
MJ_FLAGS="-O3 -DNDEBUG"
echo "gcc -std=c11 $MJ_FLAGS mujoco_bench.c -> mj_bench"
# shellcheck disable=SC2086
gcc -std=c11 $MJ_FLAGS -Wall -I"$MJ/include" "$HERE/mujoco_bench.c" -o "$BUILD/mj_bench" \
  "$MJLIB" -Wl,-rpath,"$MJ"

echo "== Pinocchio (aba: $N_ABA calls, RK4: $N_RK4 steps, median of $REPS)"
: >"$BUILD/summary.txt"
for m in $PIN_MODELS; do
  for v in $VARIANTS; do
    echo "-- pin_$v: ${PIN_FLAGS[$v]}"
    "$BUILD/pin_$v" "$MODELS/$m.urdf" "$N_ABA" "$N_RK4" "$REPS" | tee "$BUILD/pin_${v}_$m.out"
    sed -n 's/^  \(aba call\|RK4 step\) *: median \([0-9.]* us\).*/\2/p' "$BUILD/pin_${v}_$m.out" |
      paste -sd' ' | awk -v n="Pinocchio $m ($v)" '{printf "%-32s aba %s %s   RK4 step %s %s\n", n, $1, $2, $3, $4}' \
      >>"$BUILD/summary.txt"
  done
done

echo "== MuJoCo (mj_step RK4: $N_MJ steps, median of $REPS)"
for m in $MJ_MODELS; do
  "$BUILD/mj_bench" "$MODELS/$m.xml" "$N_MJ" "$REPS" | tee "$BUILD/mj_$m.out"
  sed -n 's/^  mj_step (RK4): median \([0-9.]* us\).*/\1/p' "$BUILD/mj_$m.out" |
    awk -v n="MuJoCo $m" '{printf "%-32s RK4 step %s %s\n", n, $1, $2}' >>"$BUILD/summary.txt"
done

echo "== medians"
cat "$BUILD/summary.txt"
