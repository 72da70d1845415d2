#!/usr/bin/env python3
"""Plot of bench/lv: end-point error against run time, per SNR.

    python3 bench/plot_lv.py LV_CSV OUT_DIR

Writes OUT_DIR/lv.png: one panel per SNR, one line per model (efg solid, fem dashed: the P1
baseline), estimator and measurements (the crossings alone: hollow markers, faded) through the
node spacings (labelled), mean end-point error (px) against seconds for 16 frames. A CSV without
a model or measurements column is read as efg with dense phases.
Needs matplotlib (Debian: python3-matplotlib); no display is used (Agg backend).
"""
from plot_common import pyplot, rows_and_out, spacing_lines

plt = pyplot("plot_lv.py")


def main():
    rows, out = rows_and_out(__doc__)
    snrs = sorted({float(r["snr"]) for r in rows}, reverse=True)
    fig, axes = plt.subplots(1, len(snrs), figsize=(5 * len(snrs), 4.5), squeeze=False, sharey=True)
    # One colour and marker per estimator, the model by line style: efg and fem of one estimator
    # read as a pair.
    markers = {"static": "o", "kalman": "s", "smoother": "D", "h_infinity": "^", "crossings": "x"}
    colours = {"static": "tab:blue", "kalman": "tab:green", "smoother": "tab:red", "h_infinity": "tab:orange",
               "crossings": "tab:gray"}
    lines = {"efg": "-", "fem": "--"}
    alone = " (crossings alone)"
    for r in rows:
        only = r.get("measurements", "phase") == "crossings" and r["estimator"] != "crossings"
        r["line"] = f'{r.get("model", "efg")} {r["estimator"]}' + (alone if only else "")
    styles = {f"{m} {e}": dict(color=colours[e], marker=marker, ls=":" if e == "crossings" else line)
              for m, line in lines.items() for e, marker in markers.items()}
    for m, line in lines.items():
        for e, marker in markers.items():
            styles[f"{m} {e}{alone}"] = dict(color=colours[e], marker=marker, ls=line, alpha=0.45, mfc="none")
    styles["fem crossings"] = dict(color="tab:gray", marker="+", ls=":")
    for ax, snr in zip(axes[0], snrs):
        panel = [r for r in rows if float(r["snr"]) == snr]
        spacing_lines(ax, panel, "line", "time_s", "epe_px", styles, annotated=("efg smoother", "fem smoother"))
        ax.set_title(f"SNR {snr:g} (linear)")
        ax.set_xlabel("time for 16 frames [s], one thread\n(synthesis excluded)")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("mean end-point error over the wall [px]")
    # Outside the last panel, never over the data.
    axes[0][-1].legend(fontsize=8, title="model, estimator", title_fontsize=8, loc="upper left",
                       bbox_to_anchor=(1.02, 1))
    fig.suptitle("LV tracking on the tagged-MRI phantom: error against run time over node spacings")
    fig.tight_layout()
    fig.savefig(f"{out}/lv.png", dpi=120, bbox_inches="tight")
    print(f"wrote {out}/lv.png")


if __name__ == "__main__":
    main()
