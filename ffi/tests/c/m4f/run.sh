#!/usr/bin/env bash
# The Cortex-M4F C firmware: ffi/tests/c/host.c built with -DSHM_FIRMWARE=<agent> by Debian's
# arm-none-eabi-gcc (newlib, semihosting through librdimon), linked with the Rust static
# library for thumbv7em-none-eabihf, run under QEMU mps2-an386 with the firmware's command
# line (.cargo/config.toml), and compared line by line with the Rust host trace of the same
# configuration (memory-budget host-trace), for ext78, vent and cuprite (its model blob linked
# into the image). Run from anywhere: bash ffi/tests/c/m4f/run.sh
#   needs: gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm
set -euo pipefail
cd "$(dirname "$0")/../../../.."
tdir="${CARGO_TARGET_DIR:-target}"
out="$tdir/ffi-m4f"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
cargo build -q --release -p shm-ffi --target thumbv7em-none-eabihf
# The vent example from its own crate (one export_agent! line), with its simulated world.
cargo build -q --release -p shm-ffi-vent --features sim-world --target thumbv7em-none-eabihf
cargo build -q --release -p memory-budget
lib_of() { if [ "$1" = vent ]; then echo "$tdir/thumbv7em-none-eabihf/release/libshm_ffi_vent.a"; else echo "$tdir/thumbv7em-none-eabihf/release/libshm_ffi.a"; fi; }
# vent: the vent crate's header and library alone (-DSHM_VENT_ONLY); the others: shm-ffi's.
flags_of() { if [ "$1" = vent ]; then echo "-DSHM_VENT_ONLY -Iffi/vent/include"; else echo "-Iffi/include"; fi; }
c=ffi/tests/c
# Cuprite's model blob as an object file (symbols _binary_model_bin_start/_end), in .rodata.
(cd data/cuprite && arm-none-eabi-objcopy -I binary -O elf32-littlearm -B arm \
  --rename-section .data=.rodata,alloc,load,readonly,data,contents model.bin "$out/model.o")
for agent in vent ext78 cuprite; do
  arm-none-eabi-gcc -std=c11 -O2 -ffp-contract=off -Wall -Wextra -Werror \
    -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -ffunction-sections -fdata-sections \
    -DSHM_FIRMWARE="\"$agent\"" $(flags_of "$agent") "$c/host.c" "$c/m4f/start.c" "$out/model.o" "$(lib_of "$agent")" \
    --specs=rdimon.specs -nostartfiles -T "$c/m4f/link.ld" -Wl,--gc-sections,--no-warn-execstack \
    -o "$out/c-fw-$agent.elf"
  arm-none-eabi-size "$out/c-fw-$agent.elf"
  timeout 600 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic -monitor none \
    -serial none -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off \
    -kernel "$out/c-fw-$agent.elf" > "$out/c-fw-$agent.txt"
  "$tdir/release/memory-budget" host-trace "$agent" > "$out/rust-host-$agent.txt"
  if ! diff "$out/rust-host-$agent.txt" "$out/c-fw-$agent.txt"; then
    echo "C firmware ($agent) differs from the Rust host trace"; exit 1
  fi
  if [ "$agent" = vent ] && ! diff fw-example/golden/vent.txt "$out/c-fw-$agent.txt"; then
    echo "C firmware (vent crate) differs from fw-example/golden/vent.txt"; exit 1
  fi
  echo "$agent: C on Cortex-M4F == Rust host, $(grep -c '^EPISODE ' "$out/c-fw-$agent.txt") episodes, $(wc -l < "$out/c-fw-$agent.txt") lines, $(tail -1 "$out/c-fw-$agent.txt" | grep -o 'identical=.')"
done
# The vent crate's mission program (ffi/tests/c/mission.c): the flight runtime from C, with the
# platform and the storage as C callbacks; 20 episodes with memory-mapped slots, then episode 0
# cut at step 10 and resumed from driver storage. Expected: the golden episodes, then golden
# episode 0 again.
expected="$out/mission-expected.txt"
{ grep -v '^RESTART ' fw-example/golden/vent.txt; grep ' ep=0 ' fw-example/golden/vent.txt | grep -v '^RESTART '; } > "$expected"
arm-none-eabi-gcc -std=c11 -O2 -ffp-contract=off -Wall -Wextra -Werror \
  -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -ffunction-sections -fdata-sections \
  -DSHM_FIRMWARE -Iffi/vent/include "$c/mission.c" "$c/m4f/start.c" "$(lib_of vent)" \
  --specs=rdimon.specs -nostartfiles -T "$c/m4f/link.ld" -Wl,--gc-sections,--no-warn-execstack \
  -o "$out/c-fw-mission.elf"
arm-none-eabi-size "$out/c-fw-mission.elf"
timeout 600 qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic -monitor none \
  -serial none -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off \
  -kernel "$out/c-fw-mission.elf" > "$out/c-fw-mission.txt"
if ! diff "$expected" "$out/c-fw-mission.txt"; then
  echo "the C mission program on Cortex-M4F differs from the golden trace"; exit 1
fi
echo "mission: C flight runtime on Cortex-M4F == golden trace, $(grep -c '^EPISODE ' "$out/c-fw-mission.txt") episodes (the last resumed after a cut at step 10)"
