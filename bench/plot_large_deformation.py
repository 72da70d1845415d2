#!/usr/bin/env python3
"""Plots of bench/large_deformation: the compressed ring (Fig. 1 experiment).

    python3 bench/plot_large_deformation.py CSV MAP_CSV OUT_DIR

Writes OUT_DIR/large_deformation.png (relative L2 error of the radial strain against the
increment, one line per method) and OUT_DIR/large_deformation_map.png (eps_rr of the last
increment: Lamé theory | FEM on the initial mesh | EFG with refinement, one colour scale).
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
    sys.exit("plot_large_deformation.py: matplotlib is missing; install python3-matplotlib")

LABELS = {
    "efg_refined": "EFG, nodes re-seeded each increment",
    "efg_moved": "EFG, first cloud moved",
    "fem_initial": "P1 FEM, initial mesh moved",
    "fem_remeshed": "P1 FEM, remeshed each increment",
}
STYLES = {"efg_refined": "o-", "efg_moved": "s--", "fem_initial": "^-", "fem_remeshed": "v--"}


def error_plot(rows, out):
    lines = defaultdict(list)
    for r in rows:
        if r["method"] in LABELS:
            lines[r["method"]].append(r)
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for method, rs in sorted(lines.items()):
        rs.sort(key=lambda r: int(r["increment"]))
        ax.plot([int(r["increment"]) for r in rs], [100 * float(r["rel_l2_err_rr"]) for r in rs],
                STYLES.get(method, "o-"), label=LABELS[method])
    ax.set_xlabel("increment (inner radius driven down in equal steps)")
    ax.set_ylabel("relative L2 error of the radial strain [%]")
    ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out + "/large_deformation.png", dpi=120)


def grid_of(samples, key):
    nr = max(s["ir"] for s in samples) + 1
    nt = max(s["it"] for s in samples) + 1
    X = [[0.0] * (nt + 1) for _ in range(nr)]
    Y = [[0.0] * (nt + 1) for _ in range(nr)]
    Z = [[0.0] * (nt + 1) for _ in range(nr)]
    for s in samples:
        for j in ([s["it"], nt] if s["it"] == 0 else [s["it"]]):  # close the ring
            X[s["ir"]][j], Y[s["ir"]][j], Z[s["ir"]][j] = s["x"], s["y"], s[key]
    return X, Y, Z


def map_plot(samples_by_method, out):
    panels = []
    if "fem_initial" in samples_by_method or "efg_refined" in samples_by_method:
        reference = samples_by_method.get("efg_refined") or samples_by_method["fem_initial"]
        panels.append(("Lamé theory", grid_of(reference, "exact")))
    for method, title in (("fem_initial", "P1 FEM, initial mesh"), ("efg_refined", "EFG, re-seeded nodes")):
        if method in samples_by_method:
            panels.append((title, grid_of(samples_by_method[method], "computed")))
    values = [z for _, (_, _, Z) in panels for row in Z for z in row]
    lo, hi = min(values), max(values)
    # A signed strain gets a diverging map, white at zero and symmetric, so sign and magnitude
    # read directly; a one-signed one keeps viridis.
    cmap = "viridis"
    if lo < 0 < hi:
        cmap, bound = "RdBu_r", max(-lo, hi)
        lo, hi = -bound, bound
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels) + 1, 4.4), squeeze=False)
    mesh = None
    for ax, (title, (X, Y, Z)) in zip(axes[0], panels):
        mesh = ax.pcolormesh(X, Y, Z, vmin=lo, vmax=hi, cmap=cmap, shading="gouraud")
        ax.set_aspect("equal")
        ax.set_title(title)
        ax.set_xlabel("x [length units of the radii]")
    axes[0][0].set_ylabel("y [length units of the radii]")
    fig.colorbar(mesh, ax=axes[0].tolist(), label="radial strain eps_rr [-], last increment")
    fig.savefig(out + "/large_deformation_map.png", dpi=120)


def main():
    if len(sys.argv) != 4:
        sys.exit(__doc__)
    rows = list(csv.DictReader(open(sys.argv[1], newline="")))
    out = sys.argv[3]
    error_plot(rows, out)
    samples = defaultdict(list)
    for r in csv.DictReader(open(sys.argv[2], newline="")):
        samples[r["method"]].append({"ir": int(r["ir"]), "it": int(r["it"]), "x": float(r["x"]), "y": float(r["y"]),
                                     "exact": float(r["eps_rr_exact"]), "computed": float(r["eps_rr"])})
    wrote = out + "/large_deformation.png"
    if samples:  # none for the squeezed ring
        map_plot(samples, out)
        wrote += " and large_deformation_map.png"
    print("plot_large_deformation.py: wrote", wrote)


if __name__ == "__main__":
    main()
