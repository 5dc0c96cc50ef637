#!/usr/bin/env bash
# facecap: one entry point for setup, build, demo, tests and fuzzing on Debian 12.
#   ./run.sh demo          install what is missing, build, run `facecap demo`
#   ./run.sh test          install what is missing, build, run the whole test suite
#   ./run.sh setup         only install the Debian packages that are missing
#   ./run.sh build         only configure and build (Release, build/, binaries in build/bin/)
#   ./run.sh fuzz [SECS]   clang + libFuzzer build into build-fuzz/, run every target SECS seconds (default 60),
#                          one per core at a time
# Environment: FACECAP_BUILD_VIEWER=OFF skips the Qt app; FACECAP_JOBS overrides the build parallelism.
set -euo pipefail
cd "$(dirname "$0")"
ROOT=$(pwd)

# Every Debian package the build, the tests and the demo need (ARCHITECTURE.md "Dependencies").
PACKAGES=(
  build-essential cmake pkg-config ccache git
  libeigen3-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libsndfile1-dev libespeak-ng-dev espeak-ng-data espeak-ng
  libsqlite3-dev libhdf5-dev libtinyxml2-dev libusb-1.0-0-dev libltc-dev libpulse-dev pulseaudio
  libceres-dev libopencv-dev
  qt6-base-dev libqt6opengl6-dev qt6-multimedia-dev libvtk9-dev
  libavformat-dev libavcodec-dev libavutil-dev libswscale-dev libswresample-dev libx11-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  xvfb xauth praat python3-h5py
  clang libclang-rt-14-dev
)

log() { printf '\033[1m[run.sh]\033[0m %s\n' "$*"; }

setup() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
  done
  if [ ${#missing[@]} -eq 0 ]; then
    log "all ${#PACKAGES[@]} packages are installed"
    return
  fi
  log "installing ${#missing[@]} missing packages: ${missing[*]}"
  local sudo=()
  [ "$(id -u)" -ne 0 ] && sudo=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -q
  "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
}

build_jobs() { echo "${FACECAP_JOBS:-$(nproc)}"; }

build() {
  local launcher=()
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
  # Paths relative to the checkout in ccache's keys, so a second clone elsewhere reuses the objects.
  export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR="${CCACHE_NOHASHDIR:-1}"
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release \
    -DFACECAP_BUILD_VIEWER="${FACECAP_BUILD_VIEWER:-ON}" "${launcher[@]}" >/dev/null
  cmake --build build -j "$(build_jobs)"
}

run_tests() {
  # GL-using tests need a display; xvfb-run provides one on a headless machine.
  local wrap=()
  if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then
    wrap=(xvfb-run -a -s "-screen 0 1280x800x24")
  fi
  (cd build && "${wrap[@]}" ctest --output-on-failure -j "$(build_jobs)" --timeout 900)
}

# The demo ends by rendering the talking head, which needs an X display: without one, xvfb-run
# provides it (the demo says so and skips the videos when neither is there).
run_demo() {
  local wrap=()
  if [ -z "${DISPLAY:-}" ] && command -v xvfb-run >/dev/null; then
    wrap=(xvfb-run -a -s "-screen 0 1280x800x24")
  fi
  "${wrap[@]}" ./build/bin/facecap demo "$@"
}

# One fuzz target for SECS seconds under libFuzzer's memory limit; prints "<name> <execs> <ok|CRASH>".
fuzz_one() {
  local bin=$1 secs=$2 name corpus work
  name=$(basename "$bin")
  corpus="$ROOT/tests/fuzz/corpus/${name#fuzz_}"
  work="build-fuzz/corpus/${name#fuzz_}"
  mkdir -p "$work"
  local result=ok
  if ! "$bin" -max_total_time="$secs" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
      -artifact_prefix="build-fuzz/findings/${name}-" "$work" "$corpus" 2>"build-fuzz/$name.log"; then
    result=CRASH
  fi
  local execs
  execs=$(grep -Eo 'stat::number_of_executed_units: *[0-9]+' "build-fuzz/$name.log" | grep -Eo '[0-9]+$' || echo 0)
  echo "$name $execs $result"
}

fuzz() {
  local secs=${1:-60}
  command -v clang++ >/dev/null || { echo "clang++ is missing: run ./run.sh setup" >&2; exit 1; }
  cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFACECAP_FUZZ=ON -DFACECAP_BUILD_VIEWER=OFF \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ >/dev/null
  cmake --build build-fuzz -j "$(build_jobs)" --target facecap_fuzz_all
  mkdir -p build-fuzz/findings
  # Targets run side by side, one per core, each for the whole SECS.
  log "fuzzing every target for ${secs}s, $(build_jobs) at a time"
  export -f fuzz_one
  export ROOT
  local results
  results=$(ls build-fuzz/bin/fuzz_* | xargs -P "$(build_jobs)" -I{} bash -c 'fuzz_one "$1" "$2"' _ {} "$secs")
  local total=0 failed=0 name execs result
  while read -r name execs result; do
    log "$name: $execs executions ($result)"
    [ "$result" = CRASH ] && { failed=$((failed + 1)); log "$name FOUND A CRASH: see build-fuzz/$name.log and build-fuzz/findings/"; }
    total=$((total + execs))
  done < <(sort <<<"$results")
  log "fuzzing done: $total executions in all, $failed targets with crashes or out-of-memory"
  [ "$failed" -eq 0 ]
}

cmd=${1:-help}
shift || true
case "$cmd" in
  setup) setup ;;
  build) setup; build ;;
  demo) setup; build; run_demo "$@" ;;
  test) setup; build; run_tests ;;
  fuzz) setup; fuzz "$@" ;;
  *) sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'; exit 1 ;;
esac
