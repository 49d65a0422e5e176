#!/usr/bin/env python3
"""Checks the QEMU firmware's measured size, stack and instruction counts against budget.toml.

Usage: check-budget.py --elf ELF --log QEMU_LOG [--budget budget.toml]
Sizes come from `arm-none-eabi-size -A` (or `llvm-size -A` / `rust-size -A`); stack and instruction counts from the
lines the firmware prints (`stack used_bytes=…`, `solve … mode=warm … instructions=…`). Exit 1 if any item is over.
"""

import argparse
import pathlib
import re
import shutil
import subprocess
import sys
import tomllib

FLASH = (".vector_table", ".text", ".rodata", ".data", ".gnu.sgstubs")
RAM = (".data", ".bss", ".uninit")


def sections(elf):
    for tool in ("arm-none-eabi-size", "llvm-size", "rust-size"):
        if shutil.which(tool):
            out = subprocess.run([tool, "-A", str(elf)], check=True, capture_output=True, text=True).stdout
            break
    else:
        sys.exit("no size tool: install binutils-arm-none-eabi (or cargo-binutils)")
    sizes = {}
    for line in out.splitlines():
        f = line.split()
        if len(f) >= 2 and f[0].startswith(".") and f[1].isdigit():
            sizes[f[0]] = int(f[1])
    return sizes


def field(line, key):
    m = re.search(rf"\b{key}=(\S+)", line)
    if not m:
        sys.exit(f"{key} missing in: {line}")
    return m.group(1)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elf", required=True)
    ap.add_argument("--log", required=True)
    ap.add_argument("--budget", default=pathlib.Path(__file__).with_name("budget.toml"))
    a = ap.parse_args()
    budget = tomllib.loads(pathlib.Path(a.budget).read_text())["budget"]
    s = sections(a.elf)
    log = pathlib.Path(a.log).read_text().splitlines()
    if "result ok" not in log:
        sys.exit("the QEMU run did not report `result ok`")
    stack = [int(field(l, "used_bytes")) for l in log if l.startswith("stack ")]
    warm = [int(field(l, "instructions")) for l in log if l.startswith("solve ") and "mode=warm" in l]
    cold = [int(field(l, "instructions")) for l in log if l.startswith("solve ") and "mode=cold" in l]
    if not stack or not warm:
        sys.exit("stack or solve lines missing from the log")
    measured = {
        "flash_bytes": sum(s.get(k, 0) for k in FLASH),
        "static_ram_bytes": sum(s.get(k, 0) for k in RAM),
        "stack_bytes": max(stack),
        "warm_solve_instructions": max(warm),
    }
    bad = 0
    print(f"{'item':<26}{'measured':>14}{'budget':>14}  verdict")
    for key, limit in budget.items():
        value = measured[key]
        ok = value <= limit
        bad += not ok
        print(f"{key:<26}{value:>14}{limit:>14}  {'ok' if ok else 'OVER'}")
    if cold:
        print(f"{'cold_solve_instructions':<26}{max(cold):>14}{'(report)':>14}")
    for l in log:
        if l.startswith("stack_phase "):
            print("  " + l)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
