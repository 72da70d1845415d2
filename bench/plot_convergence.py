#!/usr/bin/python3
"""Plot and summarise bench/convergence's CSV (error against run time, EFG versus FEM).

usage: /usr/bin/python3 bench/plot_convergence.py [CSV ...] [PNG]
  defaults: bench/results/convergence.csv and, for the plot, the first CSV's name with .png
  (rows of several CSVs, e.g. a later --config run, are merged)

The PNG has a few lines per panel, log-log, relative energy error against total wall time: per
problem, FEM with EFG linear (cubic weight, dmax 1.5, 2, 3), EFG quadratic against P2, cubic
against quartic weight at dmax 2, and consistent integration (EFG-vci*, dash-dotted) against
the plain runs; then the lever study per basis (variants such as EFG-g6 = 6 x 6 Gauss, EFG-c2 =
cells of two spacings, EFG-amd = AMD ordering only) against the dmax 2 baseline and P2; then
error against DOFs per problem. One colour per method family throughout (FEM grey, brown,
black; EFG linear blues, quadratic reds, darker for a larger dmax; consistent integration cyan
and purple), markers by dmax, quartic dashed; legends sit below their panels. Quartic runs at
dmax 1.5 and 3 are in the summary table only. The summary printed to stdout (also
written beside the PNG as <png name>_summary.md) gives, per configuration, the measured rates
(slope of log error over log h for 2k to 40k DOFs), the time to reach relative energy errors
1e-2, 1e-3 and 1e-4 (interpolated linearly in log-log between the two ladder points that bracket the
target; '-' when the ladder never reaches it), and each method's time over P2's at equal error
(the faster of the P2 ladders, P2 and P2-amd, at each target: the FEM ladders come once per
CHOLMOD ordering, as EFG's configurations choose theirs),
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
        p2s = [rows for label, rows in configs.items() if fem_family(label) == "P2"]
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
                    p2_times = [x for x in (time_to_reach(rows, t, time=time) for rows in p2s) if x is not None]
                    tp = min(p2_times) if p2_times else None
                    ratio = tt / tp if tt is not None and tp else None
                    line += " %s | %s |" % (fmt(tt), fmt(ratio, "%.1f"))
            lines.append(line)
        lines.append("")
    return "\n".join(lines)


BASIS = {"line": "linear", "quad": "quadratic"}
WEIGHT = {"cubi": "cubic", "quar": "quartic"}
FEM_COLOURS = {"P1": "tab:gray", "Q4": "tab:brown", "P2": "black"}
# One hue per EFG family, darker for a larger support: the family reads at a glance, dmax within it.
EFG_SHADES = {"linear": {"1.5": "#6baed6", "2": "#2171b5", "3": "#08306b"},
              "quadratic": {"1.5": "#fb6a4a", "2": "#cb181d", "3": "#67000d"}}
VCI_COLOURS = {"linear": "tab:cyan", "quadratic": "tab:purple"}
LEVER_COLOURS = ("tab:orange", "tab:green", "tab:pink", "tab:olive", "gold", "teal", "tab:purple", "tab:cyan")
MARKERS = {"1.5": "v", "1.7": "D", "2": "o", "3": "^"}
LEVER_WORDS = (("-vci", "consistent integration, order {}"), ("-amd", "AMD ordering"), ("-metis", "METIS ordering"),
               ("-g", "{0} x {0} Gauss"), ("-c", "cells of {} spacings"))


def parts(label):
    """(method, basis, weight, dmax) of an EFG label such as 'EFG-amd line cubi d2'."""
    method, basis, weight, dmax = label.split(" ")
    return method, BASIS.get(basis, basis), WEIGHT.get(weight, weight), dmax[1:]


def is_efg(label):
    return label.startswith("EFG")


def fem_family(label):
    """P2 of 'P2' and 'P2-amd' (the FEM ladders, one per CHOLMOD ordering)."""
    return label.split("-")[0]


def is_lever(label):
    """Variants of the lever study; the consistent-integration runs belong to the standard set."""
    return label.startswith("EFG-") and not label.startswith("EFG-vci")


def legend_name(label):
    if not is_efg(label):
        name = {"P1": "FEM P1", "Q4": "FEM Q4", "P2": "FEM P2"}.get(fem_family(label), label)
        return name + (", AMD" if label.endswith("-amd") else ", METIS" if label.endswith("-metis") else "")
    method, basis, weight, dmax = parts(label)
    name = "EFG %s, %s weight, dmax %s" % (basis, weight, dmax)
    extras = []
    rest = method[3:]
    for key, words in LEVER_WORDS:
        while key in rest:
            at = rest.index(key) + len(key)
            digits = ""
            while at < len(rest) and rest[at].isdigit():
                digits += rest[at]
                at += 1
            extras.append(words.format(digits))
            rest = rest.replace(key + digits, "", 1)
    return name + ("; " + ", ".join(extras) if extras else "")


def style(label, lever_index=None):
    if not is_efg(label):
        return dict(color=FEM_COLOURS.get(fem_family(label), "k"), lw=2.2, ls="--" if "-" in label else "-", marker="s", ms=4)
    method, basis, weight, dmax = parts(label)
    ls = "--" if weight == "quartic" else "-"
    if lever_index is not None:
        return dict(color=LEVER_COLOURS[lever_index % len(LEVER_COLOURS)], lw=1.3, ls=":" if lever_index >= 8 else "-",
                    marker="^" if basis == "quadratic" else "o", ms=4)
    if method.startswith("EFG-vci"):
        return dict(color=VCI_COLOURS[basis], lw=1.8, ls="-.", marker=MARKERS.get(dmax, "o"), ms=5)
    return dict(color=EFG_SHADES.get(basis, {}).get(dmax, "tab:blue"), lw=1.5, ls=ls, marker=MARKERS.get(dmax, "o"), ms=4)


def panels_of(runs):
    """The plot's panels: (title, x column, [(problem, label)]), a few lines each."""
    panels = []
    for problem, configs in runs.items():
        have = [label for label in configs]

        def pick(test, problem=problem, have=have):
            return [(problem, label) for label in have if test(label)]

        plain = lambda basis, weight=None: lambda l: (l.split(" ")[0] == "EFG" and parts(l)[1] == basis  # noqa: E731
                                                      and (weight is None or parts(l)[2] == weight))
        fem = pick(lambda l: not is_efg(l))
        p2 = pick(lambda l: fem_family(l) == "P2")
        d2 = lambda basis, weight="cubic": lambda l: plain(basis, weight)(l) and parts(l)[3] == "2"  # noqa: E731
        panels.append(("%s: FEM and EFG linear (cubic weight)" % problem, "t_total_s", fem + pick(plain("linear", "cubic"))))
        # The other panels only when the runs they compare are there.
        quadratic = pick(plain("quadratic", "cubic"))
        if quadratic:
            panels.append(("%s: EFG quadratic (cubic weight)" % problem, "t_total_s", p2 + quadratic))
        if pick(plain("linear", "quartic")) + pick(plain("quadratic", "quartic")):
            panels.append(("%s: cubic against quartic weight, dmax 2" % problem, "t_total_s",
                           p2 + pick(d2("linear", "cubic")) + pick(d2("linear", "quartic"))
                           + pick(d2("quadratic", "cubic")) + pick(d2("quadratic", "quartic"))))
        consistent = pick(lambda l: l.startswith("EFG-vci"))
        if consistent:
            panels.append(("%s: consistent integration" % problem, "t_total_s",
                           p2 + pick(d2("linear")) + pick(d2("quadratic")) + consistent))
    for problem, configs in runs.items():
        for basis in ("linear", "quadratic"):
            levers = [(problem, l) for l in configs if is_lever(l) and parts(l)[1] == basis]
            if levers:
                base = [(problem, l) for l in configs if fem_family(l) == "P2" or l == "EFG %s cubi d2" % basis[:4]]
                panels.append(("%s: levers, EFG %s" % (problem, basis), "t_total_s", base + levers))
    for problem, configs in runs.items():
        chosen = [l for l in configs if not is_efg(l) or l in ("EFG line cubi d2", "EFG quad cubi d2")
                  or l.startswith("EFG-vci2 quad cubi d2")]
        panels.append(("%s: error against system size" % problem, "dofs", [(problem, l) for l in chosen]))
    return [p for p in panels if p[2]]


def plot(runs, png):
    panels = panels_of(runs)
    columns = min(4, len(panels))
    rows = (len(panels) + columns - 1) // columns
    fig, axes = plt.subplots(rows, columns, figsize=(5.4 * columns, 6.4 * rows), squeeze=False, layout="constrained")
    for ax, (title, xkey, lines) in zip(axes.flat, panels):
        levers = 0
        for problem, label in lines:
            lever = is_lever(label)
            data = runs[problem][label]
            ax.loglog([r[xkey] for r in data], [r["err_energy"] for r in data], label=legend_name(label),
                      **style(label, levers if lever else None))
            levers += lever
        for t in TARGETS:
            ax.axhline(t, color="0.75", lw=0.8, zorder=0)
        ax.set_xlabel("total wall time [s]" if xkey == "t_total_s" else "degrees of freedom")
        ax.set_ylabel("relative energy-norm error [-]")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        # Below the panel, never over the data.
        ax.legend(fontsize=7.5, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=1, frameon=False)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    fig.suptitle("Energy-norm error against run time\nFEM grey, brown, black; EFG linear blues, quadratic reds "
                 "(darker: larger dmax); grey lines at 1e-2, 1e-3, 1e-4", fontsize=10)
    fig.savefig(png, dpi=100)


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
