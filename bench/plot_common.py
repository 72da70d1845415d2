"""What the bench plot scripts share: matplotlib without a display (Agg backend) and the
`CSV_FILE OUT_DIR` command line. The scripts run as `python3 bench/plot_<name>.py`, so this
module is found next to them."""
import csv
import sys

# Axis labels in words with units for the bench CSV columns (plot.py's defaults).
AXIS_LABELS = {
    "cpu_s": "CPU time [s]",
    "time_s": "wall time [s]",
    "gvf_s": "GVF time [s]",
    "t_total_s": "total wall time [s]",
    "mean_dist_px": "mean contour distance [px]",
    "hausdorff_px": "Hausdorff distance [px]",
    "mcd_px": "mean contour distance [px]",
    "dice": "Dice overlap [-]",
    "epe_px": "mean end-point error [px]",
    "rms_err": "RMS error [-]",
    "neighbours": "neighbours per point",
    "points_per_s": "points per second [1/s]",
    "spacing": "particle spacing [px]",
    "spacing_px": "node spacing [px]",
    "particles": "particles",
    "iterations": "iterations",
    "dofs": "degrees of freedom",
    "err_energy": "relative energy-norm error [-]",
    "err_l2": "relative L2 error [-]",
    "residual": "GVF residual [-]",
    "size": "image side [px]",
}


def axis_label(column):
    """Words with units for a CSV column; the column name itself when it is not known."""
    return AXIS_LABELS.get(column, column)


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
    spacing_px, sorted), y against x; the lines named in `annotated` get an h= label per point.
    A style is a matplotlib format string ("o-") or a dict of line properties."""
    lines = {}
    for r in rows:
        lines.setdefault(r[key], []).append(r)
    for name, rs in sorted(lines.items()):
        rs.sort(key=lambda r: float(r["spacing_px"]))
        style = styles.get(name, "o-")
        xs, ys = [float(r[x]) for r in rs], [float(r[y]) for r in rs]
        if isinstance(style, dict):
            ax.loglog(xs, ys, label=name, **style)
        else:
            ax.loglog(xs, ys, style, label=name)
        if name in annotated:
            for r in rs:
                ax.annotate(f"h={float(r['spacing_px']):g} px", (float(r[x]), float(r[y])), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
