"""PNG version of `thermatt run`'s error plot for the docs.

Usage (from the repository root):
    thermatt run fixtures/passes/case2-orbit.toml --output out/case2
    thermatt run fixtures/passes/tle-tumble.toml --output out/tumble
    python3 docs/estimator/plot_passes.py out/case2 out/tumble docs/estimator/passes.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(d):
    rows = list(csv.DictReader(open(f"{d}/estimates.csv")))
    return [r for r in rows if r["error_deg"] != ""]


def main(dirs, out):
    fig, axes = plt.subplots(len(dirs), 1, figsize=(10, 3.4 * len(dirs)), squeeze=False)
    for ax, d in zip(axes[:, 0], dirs):
        rows = load(d)
        t = [float(r["time_s"]) for r in rows]
        sh = [r["in_shadow"] == "1" for r in rows]
        err = [float(r["error_deg"]) for r in rows]
        pr = [float(r["pitch_roll_error_deg"]) for r in rows]
        for ti, s in zip(t, sh):
            if s:
                ax.axvspan(ti - 5, ti + 5, color="0.88", lw=0)
        ax.semilogy([a for a, s in zip(t, sh) if not s], [e for e, s in zip(err, sh) if not s], ".", ms=3,
                    color="tab:red", label="sunlit: rotation error")
        ax.semilogy([a for a, s in zip(t, sh) if s], [e for e, s in zip(pr, sh) if s], ".", ms=3,
                    color="tab:blue", label="shadow: pitch/roll (nadir) error")
        amb = [a for a, r in zip(t, rows) if r["ambiguous"] == "1"]
        ax.plot(amb, [150] * len(amb), "|", color="0.3", label="ambiguous")
        ax.axhline(3, color="k", ls="--", lw=0.8)
        ax.set_ylim(0.01, 200)
        ax.set_ylabel("error (deg)")
        ax.set_title(d.rstrip("/").split("/")[-1])
        ax.legend(loc="lower right", fontsize=8)
    axes[-1, 0].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(out, dpi=90)


if __name__ == "__main__":
    main(sys.argv[1:-1], sys.argv[-1])
