#!/usr/bin/env bash
# The RISC-V C firmware: ffi/tests/c/host.c built with -DSHM_FIRMWARE=<agent> by Debian's
# riscv64-unknown-elf-gcc for RV32IMAC soft-float (ilp32) with picolibc: its crt0-semihost does
# the start-up (stack and global pointer, a trap handler that prints the registers and exits with
# status 1, .data copy, .bss clear, main, exit through semihosting), its libsemihost the system
# calls, semihost.c the standard streams; linked with the Rust static library for
# riscv32imac-unknown-none-elf, run under QEMU virt with the firmware's command line
# (.cargo/config.toml), and compared line by line with the Rust host trace of the same
# configuration (memory-budget host-trace), for vent, ext78 and cuprite (its model blob linked
# into the image). Run from anywhere: bash ffi/tests/c/rv32/run.sh
#   needs: gcc-riscv64-unknown-elf picolibc-riscv64-unknown-elf qemu-system-misc
set -euo pipefail
cd "$(dirname "$0")/../../../.."
tdir="${CARGO_TARGET_DIR:-target}"
out="$tdir/ffi-rv32"
mkdir -p "$out"
out="$(cd "$out" && pwd)"
cargo build -q --release -p shm-ffi --target riscv32imac-unknown-none-elf
# The vent example from its own crate (one export_agent! line), with its simulated world.
cargo build -q --release -p shm-ffi-vent --features sim-world --target riscv32imac-unknown-none-elf
cargo build -q --release -p memory-budget
lib_of() { if [ "$1" = vent ]; then echo "$tdir/riscv32imac-unknown-none-elf/release/libshm_ffi_vent.a"; else echo "$tdir/riscv32imac-unknown-none-elf/release/libshm_ffi.a"; fi; }
# vent: the vent crate's header and library alone (-DSHM_VENT_ONLY); the others: shm-ffi's.
flags_of() { if [ "$1" = vent ]; then echo "-DSHM_VENT_ONLY -Iffi/vent/include"; else echo "-Iffi/include"; fi; }
c=ffi/tests/c
# Cuprite's model blob as an object file (symbols _binary_model_bin_start/_end), in .rodata.
(cd data/cuprite && riscv64-unknown-elf-objcopy -I binary -O elf32-littleriscv -B riscv \
  --rename-section .data=.rodata,alloc,load,readonly,data,contents model.bin "$out/model.o")
for agent in vent ext78 cuprite; do
  riscv64-unknown-elf-gcc -std=c11 -O2 -ffp-contract=off -Wall -Wextra -Werror \
    -march=rv32imac -mabi=ilp32 -ffunction-sections -fdata-sections \
    --specs=picolibc.specs --oslib=semihost --crt0=semihost \
    -DSHM_FIRMWARE="\"$agent\"" $(flags_of "$agent") "$c/host.c" "$c/rv32/semihost.c" "$out/model.o" \
    "$(lib_of "$agent")" -T "$c/rv32/link.ld" -Wl,--gc-sections -o "$out/c-fw-$agent.elf"
  riscv64-unknown-elf-size "$out/c-fw-$agent.elf"
  timeout 600 qemu-system-riscv32 -machine virt -nographic -monitor none -serial none -bios none \
    -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off \
    -kernel "$out/c-fw-$agent.elf" > "$out/c-fw-$agent.txt" || {
    st=$?; tail -n 40 "$out/c-fw-$agent.txt"; echo "C firmware ($agent) exited with status $st"; exit 1; }
  "$tdir/release/memory-budget" host-trace "$agent" > "$out/rust-host-$agent.txt"
  if ! diff "$out/rust-host-$agent.txt" "$out/c-fw-$agent.txt"; then
    echo "C firmware ($agent) differs from the Rust host trace"; exit 1
  fi
  if [ "$agent" = vent ] && ! diff fw-example/golden/vent.txt "$out/c-fw-$agent.txt"; then
    echo "C firmware (vent crate) differs from fw-example/golden/vent.txt"; exit 1
  fi
  echo "$agent: C on RV32IMAC == Rust host, $(grep -c '^EPISODE ' "$out/c-fw-$agent.txt") episodes, $(wc -l < "$out/c-fw-$agent.txt") lines, $(tail -1 "$out/c-fw-$agent.txt" | grep -o 'identical=.')"
done
# The vent crate's mission program (ffi/tests/c/mission.c), as on the Cortex-M4F (m4f/run.sh).
expected="$out/mission-expected.txt"
{ grep -v '^RESTART ' fw-example/golden/vent.txt; grep ' ep=0 ' fw-example/golden/vent.txt | grep -v '^RESTART '; } > "$expected"
riscv64-unknown-elf-gcc -std=c11 -O2 -ffp-contract=off -Wall -Wextra -Werror \
  -march=rv32imac -mabi=ilp32 -ffunction-sections -fdata-sections \
  --specs=picolibc.specs --oslib=semihost --crt0=semihost \
  -DSHM_FIRMWARE -Iffi/vent/include "$c/mission.c" "$c/rv32/semihost.c" \
  "$(lib_of vent)" -T "$c/rv32/link.ld" -Wl,--gc-sections -o "$out/c-fw-mission.elf"
riscv64-unknown-elf-size "$out/c-fw-mission.elf"
timeout 600 qemu-system-riscv32 -machine virt -nographic -monitor none -serial none -bios none \
  -semihosting-config enable=on,target=native -icount shift=0,align=off,sleep=off \
  -kernel "$out/c-fw-mission.elf" > "$out/c-fw-mission.txt" || {
  st=$?; tail -n 40 "$out/c-fw-mission.txt"; echo "C mission firmware exited with status $st"; exit 1; }
if ! diff "$expected" "$out/c-fw-mission.txt"; then
  echo "the C mission program on RV32 differs from the golden trace"; exit 1
fi
echo "mission: C flight runtime on RV32IMAC == golden trace, $(grep -c '^EPISODE ' "$out/c-fw-mission.txt") episodes (the last resumed after a cut at step 10)"
