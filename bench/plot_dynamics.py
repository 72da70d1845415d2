#!/usr/bin/env python3
"""Plots of bench/dynamics: error against run time at the largest cloud, and time against states.

    python3 bench/plot_dynamics.py DYNAMICS_CSV OUT_DIR

Writes OUT_DIR/dynamics.png (relative RMS displacement error against seconds, one line per
path and estimator, reduced-model points labelled with their mode count) and
OUT_DIR/dynamics_scaling.png (seconds of set-up + filter + smoother against the full model's
states, one line per path).
Needs matplotlib (Debian: python3-matplotlib); no display is used (Agg backend).
"""
from collections import defaultdict

from plot_common import pyplot, rows_and_out

plt = pyplot("plot_dynamics.py")


def main():
    rows, out = rows_and_out(__doc__)
    largest = max(int(r["nodes"]) for r in rows)

    fig, ax = plt.subplots(figsize=(7, 5))
    lines = defaultdict(list)
    for r in rows:
        if int(r["nodes"]) == largest:
            lines[(r["path"], r["estimator"])].append(r)
    for (path, estimator), rs in sorted(lines.items()):
        rs.sort(key=lambda r: float(r["time_s"]))
        t = [float(r["time_s"]) for r in rs]
        e = [float(r["error"]) for r in rs]
        # Colour by estimator, line and marker by path: the two paths of one estimator pair up.
        colour = {"hinf": "tab:orange", "kalman": "tab:blue", "smoother": "tab:red", "known-force": "tab:green"}
        ax.loglog(t, e, color=colour.get(estimator, "k"), ls="-" if path == "full" else "--",
                  marker="s" if path == "full" else "o", label=f"{path}, {estimator}")
        if path == "reduced":
            for r in rs:
                ax.annotate(f"m={r['modes']}", (float(r["time_s"]), float(r["error"])), fontsize=7,
                            xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("wall time of one thread [s]\n(modes + discretisation + 16 frames)")
    ax.set_ylabel("RMS displacement error / largest displacement [-]")
    ax.set_title(f"EFG cantilever, {largest} nodes: estimation error against run time")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, title="path, estimator", title_fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1))
    fig.tight_layout()
    fig.savefig(f"{out}/dynamics.png", dpi=120, bbox_inches="tight")

    fig, ax = plt.subplots(figsize=(7, 5))
    scaling = defaultdict(list)
    for r in rows:
        if r["estimator"] == "smoother" and (r["path"] != "reduced" or r["modes"] == "40"):
            scaling[r["path"] if r["path"] != "reduced" else "reduced, m = 40"].append(r)
    for label, rs in sorted(scaling.items()):
        rs.sort(key=lambda r: int(r["model_states"]))
        ax.loglog([int(r["model_states"]) for r in rs], [float(r["time_s"]) for r in rs], "o-", label=label)
    ax.set_xlabel("states of the full model (2 x unknowns)")
    ax.set_ylabel("time of set-up + Kalman + RTS smoother [s]\n(16 frames)")
    ax.set_title("Where each path stops being practical")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(f"{out}/dynamics_scaling.png", dpi=120)
    print(f"wrote {out}/dynamics.png and {out}/dynamics_scaling.png")


if __name__ == "__main__":
    main()
