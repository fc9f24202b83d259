#!/usr/bin/env bash
# Builds and checks the firmware for every board and model: clippy, the ELF, its size
# against the flash budget, and that no panic path is linked in.
#
#   scripts/firmware.sh     mps2 and f405 x (two-link, planar chains of 1 to 6 links,
#                           spatial chains of 6 and 7 joints on either parameter set),
#                           and the build-only variants and boards
#
# Every build shares tsmc-fw/target (the dependencies are compiled once) and is copied
# to tsmc-fw/target/elf/<name>, as `tsmc-hil --controller qemu` and the PIL tests do
# (tsmc-hil/src/link/qemu.rs: `build`; they then find it built). The planar chains of
# three links and more and the spatial chains use the `small` profile (opt-level "s"), the
# rest `release`.
# Also builds the silicon variant of the F405 (without the `qemu` feature), with defmt
# logging, and the STM32G431, to check that they compile and fit; they are not run here.
set -euo pipefail
cd "$(dirname "$0")/../tsmc-fw"
unset CARGO_TARGET_DIR RUSTFLAGS # as `tsmc-hil`'s build does: the ELFs are where it looks

# The flash budget (text + rodata + vector table + data, bytes): 32 KiB for the
# two-link and planar builds, 64 KiB for the spatial chains (a G431's 128 KB stays in
# reach). Over it fails the script.
FLASH_BUDGET=${FLASH_BUDGET:-32768}
SPATIAL_FLASH_BUDGET=${SPATIAL_FLASH_BUDGET:-65536}

bin="$(dirname "$(find "$(rustc --print sysroot)" -name llvm-size -type f | head -n 1)")"
test -x "$bin/llvm-size" || { echo "llvm-size not found: rustup component add llvm-tools"; exit 1; }

# name:features:profile[:budget]
specs=()
for board in "mps2:mps2" "f405:f405,qemu"; do
  b="${board%%:*}"
  f="${board#*:}"
  specs+=("$b-two-link:$f:release")
  for n in 1 2 3 4 5 6; do
    profile=release
    [ "$n" -ge 3 ] && profile=small
    specs+=("$b-planar$n:$f,planar$n:$profile")
  done
  # the spatial chains (URDF arms) at opt-level "s" (level 2: 81-125 KB), named as
  # tsmc-hil names them (link/qemu.rs: Firmware::name): base set, full set, friction
  for n in 6 7; do
    specs+=("$b-spatial$n:$f,spatial$n:small:$SPATIAL_FLASH_BUDGET")
    specs+=("$b-spatial$n-full:$f,spatial$n,full-set:small:$SPATIAL_FLASH_BUDGET")
  done
done
specs+=("f405-spatial7-friction:f405,qemu,spatial7,friction:small:$SPATIAL_FLASH_BUDGET")
specs+=("f405-spatial7-full-friction:f405,qemu,spatial7,full-set,friction:small:$SPATIAL_FLASH_BUDGET")
specs+=("f405-silicon:f405:release" "f405-defmt:f405,defmt:release" "g431:g431:release")
specs+=("f405-silicon-spatial7:f405,spatial7:small:$SPATIAL_FLASH_BUDGET")
mkdir -p target/elf

status=0
# every build's sizes, for docs/numbers/firmware.json (the book's tables are rendered
# from it: scripts/firmware-tables.py)
rows=()
printf '%-22s %8s %8s %8s %8s  %s\n' build text rodata flash ram panics
for spec in "${specs[@]}"; do
  IFS=: read -r name features profile budget <<<"$spec"
  budget=${budget:-$FLASH_BUDGET}
  cargo clippy --quiet --profile "$profile" --no-default-features --features "$features" -- -D warnings
  cargo build --quiet --profile "$profile" --no-default-features --features "$features"
  elf="target/elf/$name"
  cp "target/thumbv7em-none-eabihf/$profile/tsmc-fw" "$elf.part"
  mv "$elf.part" "$elf"
  read -r text rodata vectors data bss < <("$bin/llvm-size" -A "$elf" | awk '
    $1==".text"{t=$2} $1==".rodata"{r=$2} $1==".vector_table"{v=$2} $1==".data"{d=$2} $1==".bss"{b=$2}
    END{print t+0, r+0, v+0, d+0, b+0}')
  flash=$((text + rodata + vectors + data))
  ram=$((data + bss))
  # a panic path shows as a core::panicking function or the panic handler in the
  # linked ELF: with fat LTO, what no code can reach is not linked at all
  panics="$("$bin/llvm-nm" -C "$elf" | grep -E 'core::panicking::|rust_begin_unwind|panic_bounds_check' | awk '{print $NF}' | sort -u | tr '\n' ' ' || true)"
  printf '%-22s %8d %8d %8d %8d  %s\n' "$name" "$text" "$rodata" "$flash" "$ram" "${panics:-none}"
  rows+=("$(printf '{"build": "%s", "features": "%s", "profile": "%s", "text": %d, "rodata": %d, "flash": %d, "ram": %d, "budget": %d, "panic_paths": "%s"}' \
    "$name" "$features" "$profile" "$text" "$rodata" "$flash" "$ram" "$budget" "${panics:-none}")")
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
  if [ "$flash" -gt "$budget" ]; then
    echo "FAIL: $name uses $flash bytes of flash, over the budget of $budget"
    status=1
  fi
done
# the sizes, with the toolchain that made them (they move with rustc and LLVM), into
# docs/numbers/firmware.json, and the book's tables rendered from it
json="../docs/numbers/firmware.json"
{
  printf '{\n  "written_by": "scripts/firmware.sh",\n  "rustc": "%s",\n  "builds": [\n' "$(rustc --version)"
  for i in "${!rows[@]}"; do
    sep=,; [ "$i" -eq $((${#rows[@]} - 1)) ] && sep=
    printf '    %s%s\n' "${rows[$i]}" "$sep"
  done
  printf '  ]\n}\n'
} > "$json.part"
mv "$json.part" "$json"
python3 ../scripts/firmware-tables.py
exit "$status"
