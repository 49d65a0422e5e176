#!/usr/bin/env python3
"""Checks the QEMU firmware's measured size, stack and instruction counts against budget.toml.

Usage: check-budget.py --elf ELF --log QEMU_LOG [--budget budget.toml] [--estimator-elf ELF --estimator-log LOG]
Sizes come from `arm-none-eabi-size -A` (or `llvm-size -A` / `rust-size -A`); stack and instruction counts from the
lines the firmware prints (`stack used_bytes=…`, `solve … mode=warm … instructions=…`). Exit 1 if any item is over.

The end-to-end estimator binary (`thermatt-qemu-estimator`) is measured against the same budget and reported, but
not yet enforced: it is over on flash, stack and warm-estimate instructions (docs/PERFORMANCE.md).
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
    ap.add_argument("--estimator-elf")
    ap.add_argument("--estimator-log")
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
    if a.estimator_elf and a.estimator_log:
        report_estimator(a.estimator_elf, a.estimator_log, budget)
    sys.exit(1 if bad else 0)


def report_estimator(elf, log_path, budget):
    s = sections(elf)
    log = pathlib.Path(log_path).read_text().splitlines()
    if "result ok" not in log:
        sys.exit("the estimator QEMU run did not report `result ok`")
    stack = [int(field(l, "used_bytes")) for l in log if l.startswith("stack ")]
    warm = sorted(int(field(l, "instructions")) for l in log if l.startswith("estimate ") and "start=warm" in l)
    cold = [int(field(l, "instructions")) for l in log if l.startswith("estimate ") and "start=cold" in l]
    if not stack or not warm:
        sys.exit("stack or warm estimate lines missing from the estimator log")
    measured = {
        "flash_bytes": sum(s.get(k, 0) for k in FLASH),
        "static_ram_bytes": sum(s.get(k, 0) for k in RAM),
        "stack_bytes": max(stack),
        "warm_solve_instructions": warm[len(warm) // 2],
    }
    print("\nthermatt-qemu-estimator (Estimator<f32> pipeline; reported, not enforced yet)")
    print(f"{'item':<26}{'measured':>14}{'budget':>14}  verdict")
    for key, limit in budget.items():
        name = "warm_estimate_insn_median" if key == "warm_solve_instructions" else key
        value = measured[key]
        print(f"{name:<26}{value:>14}{limit:>14}  {'ok' if value <= limit else 'over'}")
    p95 = warm[min(len(warm) - 1, round(0.95 * (len(warm) - 1)))]
    print(f"{'warm_estimate_insn_p95':<26}{p95:>14}   max {warm[-1]}, {len(warm)} warm estimates")
    if cold:
        print(f"{'cold_estimate_insn':<26}{max(cold):>14}   (200 restarts, {len(cold)} cold estimates)")
    for l in log:
        if l.startswith("stack_phase "):
            print("  " + l)


if __name__ == "__main__":
    main()
