#!/usr/bin/env bash
# FMUs that load on glibc 2.17 and newer (the manylinux2014 floor), instead of the build
# machine's 2.34: cargo-zigbuild links lyra-ffi against glibc 2.17's symbol versions with zig
# as the linker (both from PyPI, pinned, in .zig-venv). It then packages the FMUs and the SSP
# into target/fmu-glibc2.17 (`cargo xtask fmu --library … --out …`), and runs the FMU tests on
# them: the symbol-version check at 2.17, fmpy validate and fmutool, the coupled loops against
# `lyra run`, Model Exchange under CVode, the SSP. Not in the test command: the second build
# of lyra-ffi and its dependencies for the zig-linked target takes about 3.5 minutes.
# Needs the test command's .venv (bash scripts/test-all.sh once) and target/release/lyra.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .zig-venv/bin/cargo-zigbuild ]; then
  python3 -m venv .zig-venv
  .zig-venv/bin/pip install --quiet --disable-pip-version-check ziglang==0.17.1 cargo-zigbuild==0.24.1
fi
export PATH="$PWD/.zig-venv/bin:$PATH"
target=x86_64-unknown-linux-gnu
cargo zigbuild --release --quiet -p lyra-ffi --lib --target "$target.2.17" --target-dir target/zig
out=target/fmu-glibc2.17
cargo run --release --quiet -p xtask -- fmu --library "target/zig/$target/release/liblyra_ffi.so" --out "$out"
cd python
LYRA_FMU_DIR="../$out" LYRA_GLIBC_FLOOR=2.17 ../.venv/bin/python -m pytest -q \
  tests/test_fmu.py tests/test_fmu3.py tests/test_ssp.py
