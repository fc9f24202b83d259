#!/usr/bin/env bash
# Builds and checks the firmware for every board and model: clippy, the release ELF,
# its size against the flash budget, and that no panic path is linked in.
#
#   scripts/firmware.sh            mps2 and f405 x (two-link, planar), and the build-only boards
#
# Each build goes to tsmc-fw/target/<board>[-planar], where `tsmc-hil --controller qemu`
# and the PIL tests look for it. Also builds the silicon variant of the F405 (without
# the `qemu` feature) and the STM32G431 to check that they compile and fit; they are
# not run here.
set -euo pipefail
cd "$(dirname "$0")/../tsmc-fw"

# The flash budget (text + rodata + vector table + data, bytes) of every build: 32 KiB.
# Over it fails the script.
FLASH_BUDGET=${FLASH_BUDGET:-32768}

bin="$(dirname "$(find "$(rustc --print sysroot)" -name llvm-size -type f | head -n 1)")"
test -x "$bin/llvm-size" || { echo "llvm-size not found: rustup component add llvm-tools"; exit 1; }

status=0
printf '%-22s %8s %8s %8s %8s  %s\n' build text rodata flash ram panics
for spec in "mps2:mps2" "mps2-planar:mps2,planar" "f405:f405,qemu" "f405-planar:f405,qemu,planar" "f405-silicon:f405" "f405-defmt:f405,defmt" "g431:g431"; do
  name="${spec%%:*}"
  features="${spec#*:}"
  cargo clippy --quiet --release --no-default-features --features "$features" --target-dir "target/$name" -- -D warnings
  cargo build --quiet --release --no-default-features --features "$features" --target-dir "target/$name"
  elf="target/$name/thumbv7em-none-eabihf/release/tsmc-fw"
  read -r text rodata vectors data bss < <("$bin/llvm-size" -A "$elf" | awk '
    $1==".text"{t=$2} $1==".rodata"{r=$2} $1==".vector_table"{v=$2} $1==".data"{d=$2} $1==".bss"{b=$2}
    END{print t+0, r+0, v+0, d+0, b+0}')
  flash=$((text + rodata + vectors + data))
  ram=$((data + bss))
  # a panic path shows as a core::panicking function or the panic handler in the
  # linked ELF: with fat LTO, what no code can reach is not linked at all
  panics="$("$bin/llvm-nm" -C "$elf" | grep -E 'core::panicking::|rust_begin_unwind|panic_bounds_check' | awk '{print $NF}' | sort -u | tr '\n' ' ' || true)"
  printf '%-22s %8d %8d %8d %8d  %s\n' "$name" "$text" "$rodata" "$flash" "$ram" "${panics:-none}"
  if [ -n "$panics" ]; then
    echo "FAIL: $name links a panic path: $panics"
    "$bin/llvm-objdump" -d -C --no-show-raw-insn "$elf" | grep -E 'bl?(\.w)?\s.*<core::panicking' | head -n 10 || true
    status=1
  fi
  # flip-link: the initial stack pointer (the vector table's first word) is the start
  # of the statics, so the stack grows away from them into the bottom of RAM
  sp="$("$bin/llvm-nm" "$elf" | awk '$3=="_stack_start"{print $1}')"
  statics="$("$bin/llvm-nm" "$elf" | awk '$3=="__sdata"{print $1}')"
  if [ -z "$sp" ] || [ "$sp" != "$statics" ]; then
    echo "FAIL: $name: the stack top ($sp) is not the start of the statics ($statics): is flip-link the linker?"
    status=1
  fi
  if [ "$flash" -gt "$FLASH_BUDGET" ]; then
    echo "FAIL: $name uses $flash bytes of flash, over the budget of $FLASH_BUDGET"
    status=1
  fi
done
exit "$status"
