#!/usr/bin/env bash
# Cross-build the flight library for the embedded targets that are installed, and print the
# size of the code its two entry points reach (.text of an image linked with --gc-sections). Where none is installed it
# says so; add one with `rustup target add thumbv7em-none-eabihf` (Cortex-M4F/M7) or
# `rustup target add riscv32imac-unknown-none-elf`.
set -euo pipefail
cd "$(dirname "$0")/.."
installed=$(rustup target list --installed 2>/dev/null || true)
built=0
for target in thumbv7em-none-eabihf riscv32imac-unknown-none-elf; do
  if ! grep -qx "$target" <<<"$installed"; then
    continue
  fi
  # A bare-metal target has no dynamic libraries: cargo says it drops the cdylib.
  cargo build --profile flight -p lyra-flight --target "$target" --quiet 2>&1 \
    | grep -v -e "dropping unsupported crate type .cdylib." -e "^$" || true
  lib="target/$target/flight/liblyra_flight.a"
  # What a flight image keeps: the staticlib linked by rustup's own lld with --gc-sections,
  # rooted at the two entry points; its .text is the code they reach.
  lld=$(ls "$(rustc --print sysroot)"/lib/rustlib/*/bin/rust-lld | head -1)
  image=$(mktemp)
  "$lld" -flavor gnu --gc-sections --entry=lyra_flight_step --undefined=lyra_flight_init \
    "$lib" -o "$image"
  text=$(readelf -S -W "$image" | sed 's/^ *\[ *[0-9]*\] *//' | awk '$1 == ".text" { print $5 }')
  rm -f "$image"
  echo "flight library for $target: $((16#$text)) bytes of .text reachable from lyra_flight_init and lyra_flight_step ($lib)"
  built=1
done
if [ "$built" = 0 ]; then
  echo "flight library: no embedded target installed (thumbv7em-none-eabihf or riscv32imac-unknown-none-elf); add one with \`rustup target add thumbv7em-none-eabihf\` and this cross-builds it"
fi
