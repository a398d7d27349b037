#!/usr/bin/env bash
# lyra's whole test suite, set-up included. CI (.ci/run) calls exactly this.
#
# Needs the Rust toolchain and python3 of the machine image. It packages the FMUs
# (cargo xtask fmu), makes a Python venv in .venv with the pinned fmpy and friends
# (python/requirements-test.txt), installs the lyra package into it (pip install
# ./python/lyra-py) and installs the pinned Khronos glTF validator into .node
# (npm), both while the build runs, then runs the Rust tests beside the Python cross-checks.
# Font files for the PNG plots come with the image (fonts-dejavu-core); when they are missing
# they are installed here from Debian's packages.
set -euo pipefail
cd "$(dirname "$0")/.."
# A fresh build gains nothing from incremental caches, and they take gigabytes of disk.
export CARGO_INCREMENTAL=0

if ! ls /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf >/dev/null 2>&1; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
    apt-get update -qq && apt-get install -y -qq fonts-dejavu-core >/dev/null
  fi
fi

# The Python venv and the Node validator download and unpack while cargo compiles (one is
# network-bound, the other CPU-bound), each into its own log; the Python tests wait for both.
setup_python() {
  if [ ! -x .venv/bin/python ] || ! .venv/bin/python -c "import fmpy" 2>/dev/null; then
    python3 -m venv .venv
  fi
  .venv/bin/pip install --quiet --no-compile --disable-pip-version-check -r python/requirements-test.txt
}
# The Khronos glTF validator (from npm) checks the Rapier scene export.
setup_node() {
  if [ ! -f .node/node_modules/gltf-validator/package.json ]; then
    if ! command -v npm >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = 0 ]; then
      apt-get update -qq && apt-get install -y -qq nodejs npm >/dev/null
    fi
    npm install --silent --no-audit --no-fund --prefix .node gltf-validator@2.0.0-dev.3.10
  fi
}
# Each phase's heading says when it began, in seconds from the start: where a slow run spent
# its time.
phase() { echo "== $1 (at ${SECONDS} s)"; }
setup_log=$(mktemp -d)
log=$(mktemp)
pylog=$(mktemp)
# A step that fails stops the script: the jobs still running in the background stop with it.
# (`|| true`: with no job left, kill fails, and under `set -e` a failing trap sets the exit status.)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$log" "$pylog" "$setup_log"' EXIT
phase "python venv and glTF validator (in the background)"
setup_python >"$setup_log/python" 2>&1 &
python_setup=$!
setup_node >"$setup_log/node" 2>&1 &
node_setup=$!
# Wait for one set-up job; on failure show its log and stop.
await_setup() {
  local pid=$1 name=$2
  if ! wait "$pid"; then
    echo "lyra: the $name set-up failed:"
    cat "$setup_log/$name"
    exit 1
  fi
}

phase "format"
cargo fmt --all --check

# One release build serves everything below: the libraries, the CLI, the FMU library, every
# test target (the benchmarks follow the Rust tests). The Python extension (lyra-python) is left to maturin, which
# `pip install ./python/lyra-py` runs below in the same target folder: it reuses this build
# and compiles only PyO3 and the extension (PyO3 is configured by maturin's own settings, so a
# cargo build of it here would be thrown away). The reuse rests on workspace-hack/, which
# makes both builds resolve the same dependency features
# (scripts/check-feature-unification.sh checks it). Clippy lints the workspace's crates during that build (as
# `cargo clippy` does, through RUSTC_WORKSPACE_WRAPPER and CLIPPY_ARGS), instead of in a
# second, check-only pass over every dependency. The wrapper stays set for the whole script,
# so the later cargo commands find the same build.
export RUSTC_WORKSPACE_WRAPPER
RUSTC_WORKSPACE_WRAPPER=$(command -v clippy-driver)
export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
phase "build (release, every target but the benchmarks) with clippy -D warnings"
cargo build --release --workspace --exclude lyra-python --exclude lyra-flight --lib --bins --tests --examples --quiet
phase "FMUs from that build"
target/release/xtask fmu --no-build
# The Python side needs only the FMUs and the CLI built above, so it starts here and runs
# beside the flight build and the Rust tests: each suite leaves a core idle for much of its
# time (long single tests), and together they fill both. It first installs the Python
# package exactly as the README does (maturin builds the extension in the same target
# folder, and clippy lints it through the wrapper set above; cargo holds a profile's folder
# only while it compiles, not while tests run). Its output is shown after the Rust tests'.
await_setup "$python_setup" python
phase "the Python package and the Python tests (in the background)"
(
  .venv/bin/pip install --quiet --disable-pip-version-check ./python/lyra-py
  cd python && ../.venv/bin/python -m pytest -q --durations=8 tests
) >"$pylog" 2>&1 &
python_tests=$!

# The flight library on its own (lyra-controller without std, with libm; flight/Cargo.toml
# says why not inside the workspace build), linted by the same clippy wrapper. Its C tests
# (tests/integration/flight_c.rs) link against this build.
phase "the flight library (no_std, panic = abort) and the embedded targets installed"
cargo build --profile flight -p lyra-flight --quiet
bash scripts/flight-targets.sh
phase "the CLI's own build and the Python wheel's share their dependencies' features"
bash scripts/check-cli-python-features.sh

phase "the Rust tests"
await_setup "$node_setup" node
rust_status=0
cargo test --release --workspace --exclude lyra-python --exclude lyra-flight 2>&1 | tee "$log" || rust_status=$?
# The benchmarks are built (and linted) last, when the Rust tests have left a core to the
# Python tests and the other free: nothing above needs them.
phase "the benchmarks built, with clippy -D warnings"
cargo build --release --workspace --exclude lyra-python --exclude lyra-flight --benches --quiet 2>&1 | tee -a "$log" || rust_status=$?
phase "the Rust tests are done; waiting for the Python tests"
python_status=0
wait "$python_tests" || python_status=$?
phase "the Python package and tests"
tee -a "$log" <"$pylog"

# One closing line for the whole suite (cargo prints one per test binary, pytest one).
awk '
  /^test result:/ { p += $4; f += $6 }
  /^[0-9]+ (passed|failed)/ || / passed in / {
    for (i = 1; i < NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i }
  }
  END { printf "lyra: %d passed, %d failed\n", p, f; exit (f > 0) }' "$log"
# A suite that stopped before its tests ran (a build error, a crash) counts no failures above,
# so its exit status decides too.
if [ "$rust_status" != 0 ] || [ "$python_status" != 0 ]; then
  echo "lyra: the Rust tests exited with $rust_status, the Python tests with $python_status"
  exit 1
fi
