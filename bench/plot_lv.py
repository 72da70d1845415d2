#!/usr/bin/env python3
"""Plot of bench/lv: end-point error against run time, per SNR.

    python3 bench/plot_lv.py LV_CSV OUT_DIR

Writes OUT_DIR/lv.png: one panel per SNR, one line per estimator through the node spacings
(labelled), mean end-point error (px) against seconds for 16 frames.
Needs matplotlib (Debian: python3-matplotlib); no display is used (Agg backend).
"""
import csv
import sys
from collections import defaultdict

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    sys.exit("plot_lv.py: matplotlib is missing; install python3-matplotlib")


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    rows = list(csv.DictReader(open(sys.argv[1], newline="")))
    out = sys.argv[2]
    snrs = sorted({float(r["snr"]) for r in rows}, reverse=True)
    fig, axes = plt.subplots(1, len(snrs), figsize=(5 * len(snrs), 4.5), squeeze=False, sharey=True)
    styles = {"static": "o-", "kalman": "s-", "smoother": "D-", "h_infinity": "^--", "crossings": "x:"}
    for ax, snr in zip(axes[0], snrs):
        lines = defaultdict(list)
        for r in rows:
            if float(r["snr"]) == snr:
                lines[r["estimator"]].append(r)
        for estimator, rs in sorted(lines.items()):
            rs.sort(key=lambda r: float(r["spacing_px"]))
            t = [float(r["time_s"]) for r in rs]
            e = [float(r["epe_px"]) for r in rs]
            ax.loglog(t, e, styles.get(estimator, "o-"), label=estimator)
            if estimator == "smoother":
                for r in rs:
                    ax.annotate(f"h={float(r['spacing_px']):g} px", (float(r["time_s"]), float(r["epe_px"])),
                                fontsize=7, xytext=(3, 3), textcoords="offset points")
        ax.set_title(f"SNR {snr:g}")
        ax.set_xlabel("seconds for 16 frames, one thread (synthesis excluded)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("mean end-point error over the wall, px")
    axes[0][-1].legend(fontsize=8)
    fig.suptitle("LV tracking on the tagged-MRI phantom: error against run time over node spacings")
    fig.tight_layout()
    fig.savefig(f"{out}/lv.png", dpi=120)
    print(f"wrote {out}/lv.png")


if __name__ == "__main__":
    main()
