#!/usr/bin/python3
"""Plot and summarise bench/convergence's CSV (error against run time, EFG versus FEM).

usage: /usr/bin/python3 bench/plot_convergence.py [CSV ...] [PNG]
  defaults: bench/results/convergence.csv and, for the plot, the first CSV's name with .png
  (rows of several CSVs, e.g. a later --config run, are merged)

The PNG has one row per problem: relative energy error against total time (left) and against
DOFs (middle), log-log, one line per method configuration of the standard set (including the
variationally consistent EFG-vci* configurations, drawn dash-dotted); the right panel
shows the lever study (EFG variants such as EFG-g6 = 6 x 6 Gauss, EFG-c2 = cells of two
spacings, EFG-amd = AMD ordering only) against the same EFG baselines and P2. The summary printed to stdout (also
written beside the PNG as <png name>_summary.md) gives, per configuration, the measured rates
(slope of log error over log h for 2k to 40k DOFs), the time to reach relative energy errors
1e-2, 1e-3 and 1e-4 (interpolated linearly in log-log between the two ladder points that bracket the
target; '-' when the ladder never reaches it), and each method's time over P2's at equal error,
in wall time (t_total_s) and in CPU time (cpu_s of the side file <csv>_detail.csv, when present:
on shared cores it is the steadier measure of the work).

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

TARGETS = (1e-2, 1e-3, 1e-4)


def load(paths):
    runs = OrderedDict()
    for path in paths:
        load_one(path, runs)
    for problem in runs.values():
        for label, rows in problem.items():
            # The same point measured in several files (a later --repeat run): keep the fastest.
            best = {}
            for r in rows:
                if r["dofs"] not in best or r["t_total_s"] < best[r["dofs"]]["t_total_s"]:
                    best[r["dofs"]] = r
            problem[label] = sorted(best.values(), key=lambda x: x["dofs"])
    return runs


def load_detail(path):
    """cpu_s etc. from the side file <name>_detail.csv, keyed like the main rows (if present)."""
    detail = {}
    side = os.path.splitext(path)[0] + "_detail.csv"
    if os.path.exists(side):
        with open(side, newline="") as f:
            for r in csv.DictReader(f):
                detail[(r["problem"], r["method"], r["basis"], r["weight"], r["dmax"], int(r["dofs"]))] = r
    return detail


def load_one(path, runs):
    detail = load_detail(path)
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            if r["basis"] in ("", "-"):
                label = r["method"]
            else:
                label = "%s %s %s d%s" % (r["method"], r["basis"][:4], r["weight"][:4], r["dmax"])
            row = {k: (v if k in ("problem", "method", "basis", "weight", "dmax") else float(v)) for k, v in r.items()}
            d = detail.get((r["problem"], r["method"], r["basis"], r["weight"], r["dmax"], int(r["dofs"])))
            row["cpu_s"] = float(d["cpu_s"]) if d else None
            runs.setdefault(r["problem"], OrderedDict()).setdefault(label, []).append(row)


def time_to_reach(rows, target, key="err_energy", time="t_total_s"):
    """Time (wall t_total_s, or cpu_s) at which the error first reaches `target`, log-log
    interpolated between the bracketing ladder points."""
    if not rows or any(r.get(time) is None or r[time] <= 0 for r in rows):
        return None
    for a, b in zip(rows, rows[1:]):
        ea, eb = a[key], b[key]
        if ea > target >= eb and ea > 0 and eb > 0:
            s = (math.log(target) - math.log(ea)) / (math.log(eb) - math.log(ea))
            return math.exp(math.log(a[time]) + s * (math.log(b[time]) - math.log(a[time])))
    if rows[0][key] <= target:
        return rows[0][time]  # already there at the coarsest point (an upper bound)
    return None


RATE_DOFS = (2000, 40000)


def rate(rows, key):
    """Slope of log(error) against log(h) (least squares) over the runs with RATE_DOFS[0] <= dofs
    <= RATE_DOFS[1]: past the coarsest clouds, and before the L2 error of the finest EFG runs
    meets round-off (the penalty system's condition number)."""
    pts = [(math.log(r["h"]), math.log(r[key])) for r in rows
           if r[key] > 0 and RATE_DOFS[0] <= r["dofs"] <= RATE_DOFS[1]]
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
        head = "| method | finest dofs | err_energy | t_total [s] | L2 rate | energy rate |"
        sep = "|---|---|---|---|---|---|"
        for t in TARGETS:
            head += " t(%.0e) [s] | /P2 | cpu(%.0e) [s] | /P2 |" % (t, t)
            sep += "---|---|---|---|"
        lines += [head, sep]
        for label, rows in configs.items():
            last = rows[-1]
            line = "| %s | %d | %.3e | %.3f | %s | %s |" % (
                label, last["dofs"], last["err_energy"], last["t_total_s"],
                fmt(rate(rows, "err_l2"), "%.2f"), fmt(rate(rows, "err_energy"), "%.2f"))
            for t in TARGETS:
                for time in ("t_total_s", "cpu_s"):
                    tt = time_to_reach(rows, t, time=time)
                    tp = time_to_reach(p2, t, time=time) if p2 else None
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
    if label.startswith("EFG-vci"):
        return dict(lw=1.8, ls="-.", marker="D" if quad else "v", ms=4)
    variant = label.split(" ")[0] != "EFG"
    return dict(lw=1.2, ls=":" if variant else ("--" if quad else "-"), marker="^" if quad else "o", ms=3)


def is_lever(label):
    """Variants of the lever study; the consistent-integration runs belong to the standard set."""
    return label.startswith("EFG-") and not label.startswith("EFG-vci")


def plot(runs, png):
    problems = list(runs)
    fig, axes = plt.subplots(len(problems), 3, figsize=(22, 6.5 * len(problems)), squeeze=False)
    panels = (("t_total_s", "total time [s]", False), ("dofs", "DOFs", False), ("t_total_s", "total time [s]", True))
    for row, problem in enumerate(problems):
        for col, (xkey, xlabel, levers) in enumerate(panels):
            ax = axes[row][col]
            for label, rows in runs[problem].items():
                baseline = label in ("P2", "EFG line cubi d2", "EFG quad cubi d2")
                if is_lever(label) != levers and not (levers and baseline):
                    continue
                ax.loglog([r[xkey] for r in rows], [r["err_energy"] for r in rows], label=label, **style(label))
            for t in TARGETS:
                ax.axhline(t, color="0.7", lw=0.8, zorder=0)
            ax.set_xlabel(xlabel)
            ax.set_ylabel("relative energy error")
            ax.set_title("%s: energy error against %s%s" % (problem, xlabel.split(" [")[0], " (levers)" if levers else ""))
            ax.grid(True, which="both", alpha=0.3)
            if col > 0 and ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7, ncol=2, loc="lower left")
    fig.tight_layout()
    fig.savefig(png, dpi=110)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    # Side files (<name>_detail.csv) are read with their main CSV, not as runs of their own.
    csvs = [a for a in sys.argv[1:] if not a.endswith(".png") and not a.endswith("_detail.csv")]
    csvs = csvs or [os.path.join(here, "results", "convergence.csv")]
    pngs = [a for a in sys.argv[1:] if a.endswith(".png")]
    png = pngs[0] if pngs else os.path.splitext(csvs[0])[0] + ".png"
    runs = load(csvs)
    if not runs:
        sys.exit("plot_convergence: no rows in %s" % ", ".join(csvs))
    plot(runs, png)
    text = summary(runs)
    with open(os.path.splitext(png)[0] + "_summary.md", "w") as f:
        f.write(text + "\n")
    print(text)
    print("plot_convergence: wrote %s" % png)


if __name__ == "__main__":
    main()
