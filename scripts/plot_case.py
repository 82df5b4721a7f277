#!/usr/bin/python3
"""Draw the melt pool of one solved case that kept its fields (CASE_DIR/fields.h5, written when
the scene sets output.snapshots_s): a plan view of the top surface and a cross-section across
the track of the peak temperature, with the solidus contour; where kinetics ran, the
cross-section of the martensite fraction alpha_ms too.

  scripts/plot_case.py CASE_DIR [--out PNG] [--snapshot N] [--section-x X_M] [--solidus-K T]

Default output: CASE_DIR/melt_pool.png (the file `lpbf report` links to); default snapshot: the
last one; default section: the middle of the melted track; the solidus is read from the case's
summary.json (its cooling-rate definition), else 1878 K (Ti-6Al-4V)."""
import argparse
import json
import os
import re
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def solidus_of(case_dir, given):
    if given is not None:
        return given
    try:
        with open(os.path.join(case_dir, "summary.json")) as f:
            text = json.load(f)["cooling_rate_K_per_s"]["at_solidification"]["definition"]
        m = re.search(r"secant from ([0-9.]+) K", text)
        if m:
            return float(m.group(1))
    except (OSError, KeyError, ValueError, TypeError):
        pass
    return 1878.0


def spacing_of(positions):
    # The lattice step: the smallest non-zero gap between distinct x coordinates.
    xs = np.unique(np.round(positions[:, 0], 12))
    gaps = np.diff(xs)
    gaps = gaps[gaps > 1e-12]
    return float(gaps.min()) if gaps.size else 1e-5


def panel(ax, u, v, value, h, title, unit, level=None, cmap="inferno"):
    # Particles binned into cells of one spacing (mean per cell): a lattice gives one particle per
    # cell, a powder bed its local average; empty cells stay blank.
    ue = np.arange(u.min() - 0.5 * h, u.max() + h, h)
    ve = np.arange(v.min() - 0.5 * h, v.max() + h, h)
    total, _, _ = np.histogram2d(u, v, bins=[ue, ve], weights=value)
    count, _, _ = np.histogram2d(u, v, bins=[ue, ve])
    with np.errstate(invalid="ignore"):
        grid = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    mesh = ax.pcolormesh(ue * 1e6, ve * 1e6, grid.T, cmap=cmap, shading="flat")
    plt.colorbar(mesh, ax=ax, label=unit, shrink=0.85)
    if level is not None and np.nanmin(grid) < level < np.nanmax(grid) and grid.shape[0] > 1 and grid.shape[1] > 1:
        uc, vc = 0.5 * (ue[:-1] + ue[1:]) * 1e6, 0.5 * (ve[:-1] + ve[1:]) * 1e6
        ax.contour(uc, vc, np.nan_to_num(grid.T, nan=np.nanmin(grid)), levels=[level], colors="cyan", linewidths=1.5)
        ax.plot([], [], color="cyan", label=f"solidus {level:g} K")
        ax.legend(loc="lower right", fontsize=8)
    ax.set_title(title, fontsize=10)
    ax.set_aspect("equal")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case_dir")
    ap.add_argument("--out", help="PNG to write (default CASE_DIR/melt_pool.png)")
    ap.add_argument("--snapshot", type=int, default=-1, help="snapshot index (default: the last)")
    ap.add_argument("--section-x", type=float, help="x of the cross-section [m] (default: middle of the melted track)")
    ap.add_argument("--solidus-K", type=float, help="solidus temperature [K] (default: from summary.json)")
    a = ap.parse_args()
    h5 = os.path.join(a.case_dir, "fields.h5")
    if not os.path.exists(h5):
        sys.exit(f"plot_case: {h5} does not exist: the case kept no fields (set output.snapshots_s in its scene and rerun it)")
    with h5py.File(h5, "r") as f:
        names = sorted(k for k in f.keys() if k.startswith("snapshot_"))
        if not names:
            sys.exit(f"plot_case: {h5} holds no snapshot")
        try:
            g = f[names[a.snapshot]]
        except IndexError:
            sys.exit(f"plot_case: --snapshot {a.snapshot}: {h5} has {len(names)} snapshot(s)")
        t_s = float(g.attrs.get("time_s", np.nan))
        pos = g["positions"][:]
        peak = g["peak_T_K"][:] if "peak_T_K" in g else g["T_K"][:]
        peak_name = "peak T" if "peak_T_K" in g else "T"
        alpha = g["alpha_ms"][:] if "alpha_ms" in g else None
    solidus = solidus_of(a.case_dir, a.solidus_K)
    h = spacing_of(pos)
    x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
    # Kinetics ran where alpha_ms is not the same everywhere.
    with_phases = alpha is not None and np.nanmax(alpha) - np.nanmin(alpha) > 1e-9
    melted = peak >= solidus
    if a.section_x is not None:
        xs = a.section_x
    else:
        xs = 0.5 * (x[melted].min() + x[melted].max()) if melted.any() else 0.5 * (x.min() + x.max())
    column = np.unique(np.round(x, 12))
    xs = column[np.argmin(np.abs(column - xs))]   # the lattice plane nearest the asked x
    section = np.abs(x - xs) < 0.25 * h
    top = z >= z.max() - 0.5 * h

    n = 3 if with_phases else 2
    fig, axes = plt.subplots(1, n, figsize=(5.2 * n, 4.2))
    panel(axes[0], x[top], y[top], peak[top], h, f"plan view (top surface): {peak_name}", f"{peak_name} [K]", solidus)
    axes[0].axvline(xs * 1e6, color="white", lw=0.8, ls="--")
    axes[0].set_xlabel("x along the track [µm]")
    axes[0].set_ylabel("y [µm]")
    panel(axes[1], y[section], z[section], peak[section], h, f"cross-section at x = {xs * 1e6:.0f} µm: {peak_name}",
          f"{peak_name} [K]", solidus)
    axes[1].set_xlabel("y across the track [µm]")
    axes[1].set_ylabel("z [µm]")
    if with_phases:
        panel(axes[2], y[section], z[section], alpha[section], h, "cross-section: alpha' (martensite) fraction", "alpha_ms [-]",
              None, cmap="viridis")
        axes[2].set_xlabel("y across the track [µm]")
        axes[2].set_ylabel("z [µm]")
    fig.suptitle(f"{os.path.basename(os.path.abspath(a.case_dir))}: {names[a.snapshot]} at t = {t_s * 1e3:.3g} ms, "
                 f"{int(melted.sum())} of {len(peak)} particles melted", fontsize=10)
    fig.tight_layout()
    out = a.out or os.path.join(a.case_dir, "melt_pool.png")
    fig.savefig(out, dpi=110)
    print(f"{out}: {int(melted.sum())} of {len(peak)} particles melted, section x = {xs:g} m, solidus {solidus:g} K")


if __name__ == "__main__":
    main()
