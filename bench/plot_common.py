"""What the bench plot scripts share: matplotlib without a display (Agg backend) and the
`CSV_FILE OUT_DIR` command line. The scripts run as `python3 bench/plot_<name>.py`, so this
module is found next to them."""
import csv
import sys


def pyplot(script):
    """matplotlib.pyplot with the Agg backend, or exit naming `script` when matplotlib is missing."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.exit(f"{script}: matplotlib is missing; install python3-matplotlib")
    return plt


def rows_and_out(usage):
    """The rows of the CSV named by argv[1] and the output folder argv[2]; exits with `usage` otherwise."""
    if len(sys.argv) != 3:
        sys.exit(usage)
    with open(sys.argv[1], newline="") as f:
        return list(csv.DictReader(f)), sys.argv[2]


def spacing_lines(ax, rows, key, x, y, styles, annotated=()):
    """On log-log axes, one line per value of rows[key] through the node spacings (column
    spacing_px, sorted), y against x; the lines named in `annotated` get an h= label per point."""
    lines = {}
    for r in rows:
        lines.setdefault(r[key], []).append(r)
    for name, rs in sorted(lines.items()):
        rs.sort(key=lambda r: float(r["spacing_px"]))
        ax.loglog([float(r[x]) for r in rs], [float(r[y]) for r in rs], styles.get(name, "o-"), label=name)
        if name in annotated:
            for r in rs:
                ax.annotate(f"h={float(r['spacing_px']):g} px", (float(r[x]), float(r[y])), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
