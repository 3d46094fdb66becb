#!/usr/bin/env python3
"""Prints the three tables of docs/firmware.md ("Measured", "Worst-case bound per decision" and
"RV64")
from memory-budget/baseline.toml, the file `cargo budget --bless` writes, so that the figures
in the document are the blessed ones: `python3 memory-budget/tables.py`."""

import pathlib
import tomllib

M4F = "thumbv7em-none-eabihf"
RV = "riscv32imac-unknown-none-elf"
RV64 = "riscv64gc-unknown-none-elf"
BASELINE = pathlib.Path(__file__).resolve().parent / "baseline.toml"

# Row labels of the "Measured" table, in document order; a KiB figure after the RAM of some.
MEASURED = [
    ("ext78", "ext78 (depth 30)", True),
    ("ext1515", "ext1515 (depth 45)", True),
    ("rs78", "rs78 (depth 40)", False),
    ("ext78fx", "ext78fx", False),
    ("ext1515fx", "ext1515fx", False),
    ("cuprite", "cuprite (≤ 600 × 36, ≤ 10,800 transitions)", True),
    ("vent", "vent (300 × 20)", False),
]
# Configurations whose worst/median is also given for RISC-V.
RV_RATIO = {"ext78", "ext1515", "rs78", "cuprite", "vent"}


def mega(x):
    return f"{x / 1e6:.2f} M"


def ratio(cfg, target):
    # The tool's own figure (thousandths, truncated), as `cargo budget` prints it.
    return cfg[target]["worst_over_median_milli"] / 1000


def measured(b):
    print("| config | RAM | flash | stack | plan instr/step worst | median | worst/median "
          "| RISC-V ÷ M4F (median) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, label, kib in MEASURED:
        m, r = b[name][M4F], b[name][RV]
        ram = f"{m['ram']:,} B" + (f" ({m['ram'] / 1024:.1f} KiB)" if kib else "")
        wm = f"{ratio(b[name], M4F):.3f}"
        if name in RV_RATIO:
            wm += f" (RISC-V {ratio(b[name], RV):.3f})"
        speed = r["instr_median"] / m["instr_median"]
        speed = f"{speed:.1f}×" if speed >= 5 else f"{speed:.2f}×"
        print(f"| {label} | {ram} | {m['flash']:,} B | {m['stack']:,} B | "
              f"{mega(m['instr_worst'])} | {mega(m['instr_median'])} | {wm} | {speed} |")


def bounds(b):
    print("| config | target | overhead_max | max_simulations | sim_max | bound | worst measured "
          "| bound ÷ worst |")
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for name, _, _ in MEASURED:
        for target, label in ((M4F, "M4F"), (RV, "RISC-V")):
            t = b[name][target]
            sims = (t["instr_bound"] - t["step_overhead_max"]) // t["sim_instr_max"]
            print(f"| {name} | {label} | {t['step_overhead_max']:,} | {sims} | "
                  f"{t['sim_instr_max']:,} | {mega(t['instr_bound'])} | "
                  f"{mega(t['instr_worst'])} | {t['instr_bound'] / t['instr_worst']:.2f} |")


def rv64(b):
    print("| config | RAM | flash | stack | plan instr/step worst | median | worst/median "
          "| RV64 ÷ M4F (median) |")
    print("|---|---|---|---|---|---|---|---|")
    for name, label, _ in MEASURED:
        m, r = b[name][M4F], b[name][RV64]
        speed = r["instr_median"] / m["instr_median"]
        print(f"| {label} | {r['ram']:,} B ({r['ram'] / 1024:.1f} KiB) | {r['flash']:,} B | "
              f"{r['stack']:,} B | {mega(r['instr_worst'])} | {mega(r['instr_median'])} | "
              f"{ratio(b[name], RV64):.3f} | {speed:.2f}× |")


def main():
    b = tomllib.loads(BASELINE.read_text())
    measured(b)
    print()
    bounds(b)
    print()
    rv64(b)


if __name__ == "__main__":
    main()
