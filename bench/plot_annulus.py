#!/usr/bin/env python3
"""Plot of bench/annulus: boundary error against CPU time, per start and SNR.

    python3 bench/plot_annulus.py ANNULUS_CSV OUT_DIR

Writes OUT_DIR/annulus.png: one panel per (scenario, SNR), one line per method through the node
spacings (labelled), mean contour distance of the two boundaries (px) against CPU seconds after
GVF, with the issue's 50 ms target as a vertical line.
Needs matplotlib (Debian: python3-matplotlib); no display is used (Agg backend).
"""
from plot_common import pyplot, rows_and_out, spacing_lines

plt = pyplot("plot_annulus.py")


def main():
    rows, out = rows_and_out(__doc__)
    panels = sorted({(r["scenario"], float(r["snr"])) for r in rows})
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.5), squeeze=False, sharey=True)
    styles = {"efg": "o-", "efg_no_refine": "s--", "efg_every_step": "D:", "fem": "^-"}
    for ax, (scenario, snr) in zip(axes[0], panels):
        panel = [r for r in rows if r["scenario"] == scenario and float(r["snr"]) == snr]
        spacing_lines(ax, panel, "method", "cpu_s", "mcd_px", styles, annotated=("efg", "fem"))
        ax.axvline(0.05, color="grey", lw=0.8, ls="--")
        ax.text(0.05, ax.get_ylim()[1], " 50 ms", fontsize=7, va="top", color="grey")
        ax.set_title(f"start {scenario}, SNR {snr:g} dB")
        ax.set_xlabel("CPU time after GVF [s], one thread")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("mean contour distance [px]\n(inner and outer averaged)")
    # Outside the last panel, never over the data.
    axes[0][-1].legend(fontsize=8, title="method", title_fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1))
    fig.suptitle("Elastic annulus on the 256 px ring phantom: error against run time over node spacings")
    fig.tight_layout()
    fig.savefig(f"{out}/annulus.png", dpi=120, bbox_inches="tight")
    print(f"wrote {out}/annulus.png")


if __name__ == "__main__":
    main()
