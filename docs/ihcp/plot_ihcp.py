#!/usr/bin/env python3
"""Plots for docs/IHCP.md from the CSVs written by
`cargo run --release -p thermatt-cli --example ihcp_study`. Needs numpy and matplotlib.
Run from the repository root: python3 docs/ihcp/plot_ihcp.py"""
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = ["exact data", "noise δ = 5 %", "noise δ = 10 %", "C(T) +10 %", "λ(T) +10 %", "leak 10 % through back"]

d = np.genfromtxt(os.path.join(HERE, "s321_series.csv"), delimiter=",", names=True)
fig, axes = plt.subplots(3, 2, figsize=(11, 10), sharex=True)
for i, ax in enumerate(axes.flat):
    s = d[d["case"] == i]
    ax.plot(s["time_s"], s["true_w_m2"], "k-", lw=2, label="1 — true q (stand-in for Fig. 3.19)")
    ax.plot(s["time_s"], s["online_w_m2"], "-", color="tab:blue", lw=1, label="online Beck SFSM")
    ax.plot(s["time_s"], s["batch_w_m2"], "-", color="tab:red", lw=1, label="batch Tikhonov + discrepancy")
    ax.set_title(CASES[i])
    ax.set_ylabel("absorbed flux (W/m²)")
    ax.grid(alpha=0.3)
axes[0, 0].legend(fontsize=8)
for ax in axes[-1]:
    ax.set_xlabel("time (s)")
fig.suptitle("§3.2.1 reproduction: ДРТП-2 (3 mm OTM-931), back thermocouple, Δt = 5 s")
fig.tight_layout()
fig.savefig(os.path.join(HERE, "s321.png"), dpi=90)

fig, axes = plt.subplots(2, 3, figsize=(13, 6.5))
for r, sensor in enumerate(["drtp1", "drtp2"]):
    for c, flux in enumerate(["step", "triangle", "orbit"]):
        ax = axes[r, c]
        s = np.genfromtxt(os.path.join(HERE, f"sweep_{sensor}_{flux}.csv"), delimiter=",", names=True)
        ax.plot(s["time_s"], s["true_w_m2"], "k-", lw=2, label="true (interval mean)")
        ax.plot(s["time_s"], s["online_w_m2"], "-", color="tab:blue", lw=1, label="online estimate")
        ax.fill_between(s["time_s"], s["online_w_m2"] - 2 * s["sigma_w_m2"], s["online_w_m2"] + 2 * s["sigma_w_m2"],
                        color="tab:blue", alpha=0.2, label="±2σ_q")
        ax.set_title(f"{sensor} {flux}, σ_T = 0.05 K")
        ax.grid(alpha=0.3)
axes[0, 0].legend(fontsize=8)
fig.tight_layout()
fig.savefig(os.path.join(HERE, "sweep.png"), dpi=90)
print("wrote s321.png, sweep.png")
