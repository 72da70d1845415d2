#!/usr/bin/env python3
"""Plot columns of a CSV file on log-log axes, one line per group, to a PNG.

    python3 bench/plot.py CSV --x COL --y COL [--group COL[,COL]] --out PNG [--title TEXT]

Rows are grouped by the values of the --group columns (joined with " "), each group drawn as
one line sorted by x. Rows whose x or y is empty or not positive are skipped (log axes).
Needs matplotlib (Debian: python3-matplotlib); no display is used (Agg backend).
"""
import argparse
import csv
import sys
from collections import OrderedDict

from plot_common import axis_label

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot.py: matplotlib is missing; install python3-matplotlib "
             "(with a pyenv or venv python, run /usr/bin/python3 bench/plot.py ...)")


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def as_positive(text):
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if value > 0 else None


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("csv", help="input CSV file with a header line")
    parser.add_argument("--x", required=True, help="column for the horizontal axis")
    parser.add_argument("--y", required=True, help="column for the vertical axis")
    parser.add_argument("--group", default="", help="comma-separated columns that name one line each")
    parser.add_argument("--out", required=True, help="output PNG file")
    parser.add_argument("--title", default="", help="plot title")
    parser.add_argument("--xlabel", default=None, help="axis label (default: words for known columns, e.g. cpu_s -> 'CPU time [s]')")
    parser.add_argument("--ylabel", default=None, help="axis label (default: as --xlabel)")
    args = parser.parse_args()

    rows = read_rows(args.csv)
    if not rows:
        sys.exit(f"plot.py: {args.csv} has no data rows")
    groups = [g for g in args.group.split(",") if g]
    for column in [args.x, args.y] + groups:
        if column not in rows[0]:
            sys.exit(f"plot.py: column '{column}' not in {args.csv}; columns: {', '.join(rows[0].keys())}")

    lines = OrderedDict()
    for row in rows:
        x, y = as_positive(row[args.x]), as_positive(row[args.y])
        if x is None or y is None:
            continue
        name = " ".join(row[g] for g in groups) if groups else axis_label(args.y)
        lines.setdefault(name, []).append((x, y))
    if not lines:
        sys.exit(f"plot.py: no row of {args.csv} has positive '{args.x}' and '{args.y}'")

    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=120)
    for name, points in lines.items():
        points.sort()
        ax.loglog([p[0] for p in points], [p[1] for p in points], marker="o", label=name)
    ax.set_xlabel(args.xlabel or axis_label(args.x))
    ax.set_ylabel(args.ylabel or axis_label(args.y))
    if args.title:
        ax.set_title(args.title)
    ax.grid(True, which="both", alpha=0.3)
    if len(lines) > 1 or groups:
        ax.legend(fontsize=8, title=", ".join(groups) if groups else None, title_fontsize=8)
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
