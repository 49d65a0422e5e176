#!/usr/bin/env python3
"""Checks the QEMU firmware's measured size, stack and instruction counts against budget.toml.

Usage: check-budget.py --estimator-elf ELF --estimator-log LOG [--elf ELF --log LOG] [--policy-log LOG]
                       [--budget budget.toml]

* The pipeline binary (`thermatt-qemu-estimator`: emulated MAX31856 x6 -> driver -> acquisition -> Estimator<f32>)
  is the firmware: its flash, static RAM, painted stack and median warm-estimate instructions are checked against
  `[budget]`. An item listed under `[over_budget]` is a known overrun: it is reported as OVER but fails only above
  its `ceiling` (so that it cannot grow unnoticed); everything else fails when over its budget.
* The flux demo (`thermatt-qemu`: IHCP on six channels and the bare solver on dissertation cases) is checked
  against the same `[budget]` (warm item: the largest warm determination).
* The policy measurement (`thermatt-qemu-policy`) is reported only: Faithful / Smart instruction ratios.

Sizes come from `arm-none-eabi-size -A` (or `llvm-size -A` / `rust-size -A`); stack and instruction counts from the
lines the binaries print (`stack used_bytes=…`, `estimate … start=warm … instructions=…`, `solve … mode=warm …`).
Exit 1 if any item fails.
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


def read_log(path, what):
    log = pathlib.Path(path).read_text().splitlines()
    if "result ok" not in log:
        sys.exit(f"the {what} QEMU run did not report `result ok`")
    return log


def sizes_of(elf):
    s = sections(elf)
    return sum(s.get(k, 0) for k in FLASH), sum(s.get(k, 0) for k in RAM)


def verdicts(title, measured, budget, over, names):
    """Prints a table; returns the number of failures."""
    bad = 0
    print(f"\n{title}")
    print(f"{'item':<28}{'measured':>12}{'budget':>12}  verdict")
    for key, limit in budget.items():
        value = measured[key]
        if value <= limit:
            verdict = "ok"
        elif key in over and value <= over[key]["ceiling"]:
            verdict = f"OVER (known, ceiling {over[key]['ceiling']}: {over[key]['reason']})"
        else:
            verdict = "OVER" + (f" the known ceiling {over[key]['ceiling']}" if key in over else "")
            bad += 1
        print(f"{names.get(key, key):<28}{value:>12}{limit:>12}  {verdict}")
    return bad


def pipeline(elf, log_path, budget, over):
    log = read_log(log_path, "pipeline")
    stack = [int(field(l, "used_bytes")) for l in log if l.startswith("stack ")]
    warm = sorted(int(field(l, "instructions")) for l in log if l.startswith("estimate ") and "start=warm" in l)
    cold = [int(field(l, "instructions")) for l in log if l.startswith("estimate ") and "start=cold" in l]
    if not stack or not warm:
        sys.exit("stack or warm estimate lines missing from the pipeline log")
    flash, ram = sizes_of(elf)
    measured = {
        "flash_bytes": flash,
        "static_ram_bytes": ram,
        "stack_bytes": max(stack),
        "warm_solve_instructions": warm[len(warm) // 2],
    }
    bad = verdicts(
        "thermatt-qemu-estimator: the firmware (Estimator<f32> pipeline)",
        measured,
        budget,
        over,
        {"warm_solve_instructions": "warm_estimate_insn_median"},
    )
    p95 = warm[min(len(warm) - 1, round(0.95 * (len(warm) - 1)))]
    within = sum(w <= budget["warm_solve_instructions"] for w in warm)
    print(f"{'warm_estimate_insn_p95':<28}{p95:>12}{'(report)':>12}  max {warm[-1]}; {within} of {len(warm)} within")
    if cold:
        print(f"{'cold_estimate_insn':<28}{max(cold):>12}{'(report)':>12}  200 restarts, {len(cold)} cold estimate(s)")
    for l in log:
        if l.startswith("stack_phase "):
            print("  " + l)
    return bad


def flux_demo(elf, log_path, budget, over):
    log = read_log(log_path, "flux demo")
    stack = [int(field(l, "used_bytes")) for l in log if l.startswith("stack ")]
    warm = [int(field(l, "instructions")) for l in log if l.startswith("solve ") and "mode=warm" in l]
    cold = [int(field(l, "instructions")) for l in log if l.startswith("solve ") and "mode=cold" in l]
    if not stack or not warm:
        sys.exit("stack or solve lines missing from the flux demo log")
    flash, ram = sizes_of(elf)
    measured = {
        "flash_bytes": flash,
        "static_ram_bytes": ram,
        "stack_bytes": max(stack),
        "warm_solve_instructions": max(warm),
    }
    bad = verdicts("thermatt-qemu: flux demo (IHCP x6, solver on dissertation cases)", measured, budget, over, {})
    if cold:
        print(f"{'cold_solve_instructions':<28}{max(cold):>12}{'(report)':>12}  1000 restarts, largest of {len(cold)}")
    return bad


def policy(log_path):
    log = read_log(log_path, "policy")
    runs = {}
    for l in log:
        if l.startswith("policy "):
            key = (field(l, "case"), field(l, "mode"), field(l, "policy"))
            runs[key] = int(field(l, "instructions"))
    print("\nthermatt-qemu-policy: instructions, Faithful / Smart (report)")
    for case, mode, name in sorted(runs):
        if name == "faithful":
            continue
        f = runs.get((case, mode, "faithful"))
        if f:
            print(f"  case {case} {mode:<4} faithful {f:>12} {name:<9} {runs[(case, mode, name)]:>11}  "
                  f"ratio {f / runs[(case, mode, name)]:.3g}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--estimator-elf", required=True)
    ap.add_argument("--estimator-log", required=True)
    ap.add_argument("--elf")
    ap.add_argument("--log")
    ap.add_argument("--policy-log")
    ap.add_argument("--budget", default=pathlib.Path(__file__).with_name("budget.toml"))
    a = ap.parse_args()
    toml = tomllib.loads(pathlib.Path(a.budget).read_text())
    budget, over = toml["budget"], toml.get("over_budget", {})
    bad = pipeline(a.estimator_elf, a.estimator_log, budget, over)
    if a.elf and a.log:
        bad += flux_demo(a.elf, a.log, budget, toml.get("over_budget_demo", {}))
    if a.policy_log:
        policy(a.policy_log)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
