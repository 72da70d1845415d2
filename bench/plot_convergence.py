#!/usr/bin/python3
"""Plot and summarise bench/convergence's CSV (error against run time, EFG versus FEM).

usage: /usr/bin/python3 bench/plot_convergence.py [CSV [PNG]]
  defaults: bench/results/convergence.csv and bench/results/convergence.png

The PNG has one row per problem: relative energy error against total time (left) and against
DOFs (right), log-log, one line per method configuration. The summary printed to stdout (also
written beside the PNG as convergence_summary.md) gives, per configuration, the measured rates
(slope of log error over log h on the finest points), the time to reach relative energy errors
1e-3 and 1e-4 (interpolated linearly in log-log between the two ladder points that bracket the
target; '-' when the ladder never reaches it), and each method's time over P2's at equal error.

Uses Debian's python3-matplotlib with the Agg backend (no display needed) and the csv module.
"""

import csv
import math
import os
import sys
from collections import OrderedDict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

TARGETS = (1e-3, 1e-4)


def load(path):
    runs = OrderedDict()
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            if r["basis"] in ("", "-"):
                label = r["method"]
            else:
                label = "%s %s %s d%s" % (r["method"], r["basis"][:4], r["weight"][:4], r["dmax"])
            runs.setdefault(r["problem"], OrderedDict()).setdefault(label, []).append(
                {k: (v if k in ("problem", "method", "basis", "weight", "dmax") else float(v)) for k, v in r.items()})
    for problem in runs.values():
        for rows in problem.values():
            rows.sort(key=lambda x: x["dofs"])
    return runs


def time_to_reach(rows, target, key="err_energy"):
    """Total time at which the error first reaches `target`, log-log interpolated."""
    for a, b in zip(rows, rows[1:]):
        ea, eb = a[key], b[key]
        if ea > target >= eb and ea > 0 and eb > 0:
            s = (math.log(target) - math.log(ea)) / (math.log(eb) - math.log(ea))
            return math.exp(math.log(a["t_total_s"]) + s * (math.log(b["t_total_s"]) - math.log(a["t_total_s"])))
    if rows and rows[0][key] <= target:
        return rows[0]["t_total_s"]  # already there at the coarsest point (an upper bound)
    return None


def rate(rows, key, points=3):
    """Slope of log(error) against log(h) over the finest `points` runs (least squares)."""
    pts = [(math.log(r["h"]), math.log(r[key])) for r in rows[-points:] if r[key] > 0]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    return sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx if sxx > 0 else None


def fmt(v, spec="%.3g"):
    return "-" if v is None else spec % v


def summary(runs):
    lines = []
    for problem, configs in runs.items():
        lines.append("## %s\n" % problem)
        p2 = configs.get("P2")
        head = "| method | finest dofs | err_energy | t_total [s] | rate L2 | rate energy |"
        sep = "|---|---|---|---|---|---|"
        for t in TARGETS:
            head += " t(%.0e) [s] | /P2 |" % t
            sep += "---|---|"
        lines += [head, sep]
        for label, rows in configs.items():
            last = rows[-1]
            line = "| %s | %d | %.3e | %.3f | %s | %s |" % (
                label, last["dofs"], last["err_energy"], last["t_total_s"],
                fmt(rate(rows, "err_l2"), "%.2f"), fmt(rate(rows, "err_energy"), "%.2f"))
            for t in TARGETS:
                tt = time_to_reach(rows, t)
                tp = time_to_reach(p2, t) if p2 else None
                ratio = tt / tp if tt is not None and tp else None
                line += " %s | %s |" % (fmt(tt), fmt(ratio, "%.1f"))
            lines.append(line)
        lines.append("")
    return "\n".join(lines)


def style(label):
    if not label.startswith("EFG"):
        return dict(color={"P1": "tab:gray", "Q4": "tab:brown", "P2": "black"}.get(label, "k"), lw=2.5, ls="-",
                    marker="s", ms=4)
    quad = " quad " in label
    variant = label.split(" ")[0] != "EFG"
    return dict(lw=1.2, ls=":" if variant else ("--" if quad else "-"), marker="^" if quad else "o", ms=3)


def plot(runs, png):
    problems = list(runs)
    fig, axes = plt.subplots(len(problems), 2, figsize=(15, 6.5 * len(problems)), squeeze=False)
    for row, problem in enumerate(problems):
        for col, (xkey, xlabel) in enumerate((("t_total_s", "total time [s]"), ("dofs", "DOFs"))):
            ax = axes[row][col]
            for label, rows in runs[problem].items():
                ax.loglog([r[xkey] for r in rows], [r["err_energy"] for r in rows], label=label, **style(label))
            for t in TARGETS:
                ax.axhline(t, color="0.7", lw=0.8, zorder=0)
            ax.set_xlabel(xlabel)
            ax.set_ylabel("relative energy error")
            ax.set_title("%s: energy error against %s" % (problem, xlabel.split(" [")[0]))
            ax.grid(True, which="both", alpha=0.3)
        axes[row][1].legend(fontsize=7, ncol=2, loc="lower left")
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    csv_path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "results", "convergence.csv")
    png = sys.argv[2] if len(sys.argv) > 2 else os.path.splitext(csv_path)[0] + ".png"
    runs = load(csv_path)
    if not runs:
        sys.exit("plot_convergence: no rows in %s" % csv_path)
    plot(runs, png)
    text = summary(runs)
    with open(os.path.join(os.path.dirname(png) or ".", "convergence_summary.md"), "w") as f:
        f.write(text + "\n")
    print(text)
    print("plot_convergence: wrote %s" % png)


if __name__ == "__main__":
    main()
