#!/usr/bin/python3
"""Draw a powder bed (HDF5 from `lpbf bed`) as a plan view and a cross-section PNG, like
Figure 3 of the reference paper. Grains are coloured by id or by their shape exponent m.

  scripts/plot_bed.py bed.h5 --out bed.png [--color m|grain] [--section-y Y_M]

Plan view: each grain's outline projected on the plate (convex hull of surface points).
Cross-section: the grains' outlines in the plane y = Y_M (default: mid-tile)."""
import argparse

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import PolyCollection


def quat_to_matrix(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def surface_points(a, b, c, m, n=600):
    # Fibonacci directions projected radially onto |x/a|^m + |y/b|^m + |z/c|^m = 1
    k = np.arange(n)
    zz = 1 - (2 * k + 1) / n
    r = np.sqrt(1 - zz * zz)
    phi = np.pi * (3 - np.sqrt(5)) * k
    d = np.stack([r * np.cos(phi), r * np.sin(phi), zz], axis=1)
    g = (np.abs(d[:, 0] / a) ** m + np.abs(d[:, 1] / b) ** m + np.abs(d[:, 2] / c) ** m) ** (1 / m)
    return d / g[:, None]


def hull(points):
    # Andrew's monotone chain (2-D convex hull)
    pts = sorted(map(tuple, points))
    def half(seq):
        out = []
        for p in seq:
            while len(out) >= 2 and np.cross(np.subtract(out[-1], out[-2]), np.subtract(p, out[-2])) <= 0:
                out.pop()
            out.append(p)
        return out
    lower, upper = half(pts), half(reversed(pts))
    return np.array(lower[:-1] + upper[:-1])


def section(a, b, c, m, R, center, y0, n=200):
    """Outline of the grain in the world plane y = y0 as a polygon (x, z), or None."""
    # sample the plane around the grain and keep the boundary of the inside set by rays
    half = max(a, b, c) * 1.3
    angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    # centre of the cut: the plane point nearest the grain centre
    origin = np.array([center[0], y0, center[2]])
    out = []
    for t in angles:
        d = np.array([np.cos(t), 0.0, np.sin(t)])
        lo, hi = 0.0, half * 2
        body = lambda s: R.T @ (origin + s * d - center)
        F = lambda s: (np.abs(body(s)[0] / a) ** m + np.abs(body(s)[1] / b) ** m + np.abs(body(s)[2] / c) ** m)
        if F(0.0) >= 1:
            return None
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            if F(mid) < 1:
                lo = mid
            else:
                hi = mid
        p = origin + lo * d
        out.append((p[0], p[2]))
    return np.array(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("bed")
    ap.add_argument("--out", required=True)
    ap.add_argument("--color", choices=["m", "grain"], default="m")
    ap.add_argument("--section-y", type=float, default=None)
    args = ap.parse_args()

    with h5py.File(args.bed, "r") as f:
        centers = f["/grains/center"][...]
        quats = f["/grains/orientation"][...]
        axes = f["/grains/semi_axes"][...]
        ms = f["/grains/shape_m"][...]
        ids = f["/grains/id"][...]
        size = f.attrs["domain_size_m"]
        layer = float(f.attrs["layer_height_m"])
        phi = float(f.attrs["packing_fraction"])
    um = 1e6
    y0 = size[1] / 2 if args.section_y is None else args.section_y
    values = ms if args.color == "m" else ids % 20
    cmap = plt.get_cmap("viridis" if args.color == "m" else "tab20")
    norm = plt.Normalize(values.min(), max(values.max(), values.min() + 1e-9))

    plan, plan_c, cut, cut_c = [], [], [], []
    for i in range(len(centers)):
        R = quat_to_matrix(quats[i])
        pts = surface_points(*axes[i], ms[i]) @ R.T + centers[i]
        plan.append(hull(pts[:, :2]) * um)
        plan_c.append(values[i])
        if abs(centers[i][1] - y0) < np.max(axes[i]) * 1.3:
            poly = section(*axes[i], ms[i], R, centers[i], y0)
            if poly is not None:
                cut.append(poly * um)
                cut_c.append(values[i])

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 10), gridspec_kw={"height_ratios": [3, 1]})
    pc = PolyCollection(plan, array=np.array(plan_c), cmap=cmap, norm=norm, edgecolors="k", linewidths=0.2)
    ax1.add_collection(pc)
    ax1.set_xlim(0, size[0] * um)
    ax1.set_ylim(0, size[1] * um)
    ax1.set_aspect("equal")
    ax1.set_xlabel("x [um]")
    ax1.set_ylabel("y [um]")
    ax1.set_title(f"{len(centers)} grains, packing fraction {phi:.3f} of the {layer * um:.0f} um layer")
    ax1.axhline(y0 * um, color="r", lw=0.8, ls="--")
    cc = PolyCollection(cut, array=np.array(cut_c), cmap=cmap, norm=norm, edgecolors="k", linewidths=0.3)
    ax2.add_collection(cc)
    ax2.axhline(0, color="k", lw=1)
    ax2.axhline(layer * um, color="r", lw=0.8, ls="--")
    ax2.set_xlim(0, size[0] * um)
    ax2.set_ylim(-5, max(layer * 1.6, 1e-9) * um)
    ax2.set_aspect("equal")
    ax2.set_xlabel("x [um]")
    ax2.set_ylabel("z [um]")
    ax2.set_title(f"cross-section at y = {y0 * um:.0f} um (dashed: layer height)")
    fig.colorbar(pc, ax=[ax1, ax2], label="shape exponent m" if args.color == "m" else "grain id mod 20", shrink=0.6)
    fig.savefig(args.out, dpi=150)
    print(args.out)


if __name__ == "__main__":
    main()
