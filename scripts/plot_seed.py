#!/usr/bin/python3
"""Plan-view renders of a square + sawtooth case in the manner of Cummins et al. 2021, Figs 5-9,
and the numbers docs/seed-scene.md compares with the paper.

  scripts/plot_seed.py RUN_DIR --scene designs/seed-scene.toml [--out DIR] [--stats FILE.json]

RUN_DIR is an `lpbf solve` output folder (fields.h5 + summary.json). A plan view shows, in each
lattice column, the particle seen from above (the highest one), as the paper's plan views do.
Writes DIR/seed-temperature.png (T at the snapshot times), DIR/seed-phases.png (beta with the
melt grey, alpha_ms, alpha_wid), DIR/seed-cooling.png (cooling rate at solidification and over
the beta transus -> Ms interval) and the statistics as JSON (stdout, or --stats).
"""
import argparse
import json
import sys
from pathlib import Path

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the tomli backport has the same API
    import tomli as tomllib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

SOLIDUS_K = 1878.0        # physics.md 1 (Ti-6Al-4V); the renders mark the melt by it
BETA_TRANSUS_K = 1268.0   # the solver's kinetics.beta_transus_K default


def load_snapshots(h5_path):
    with h5py.File(h5_path, "r") as f:
        snaps = []
        for name in sorted(k for k in f if k.startswith("snapshot_")):
            g = f[name]
            snaps.append({"t_s": float(g.attrs["time_s"]), **{k: g[k][()] for k in g}})
    if not snaps:
        sys.exit(f"{h5_path}: no snapshot groups (was [output] snapshots_s empty?)")
    return snaps


class PlanView:
    """Columns of the lattice of spacing p; top[i] is the particle index seen from above in cell i."""

    def __init__(self, xyz, spacing_m, extent_m):
        self.p = spacing_m
        self.nx = int(round(extent_m[0] / spacing_m))
        self.ny = int(round(extent_m[1] / spacing_m))
        ix = np.clip((xyz[:, 0] / spacing_m).astype(int), 0, self.nx - 1)
        iy = np.clip((xyz[:, 1] / spacing_m).astype(int), 0, self.ny - 1)
        cell = iy * self.nx + ix
        order = np.lexsort((xyz[:, 2], cell))   # by cell, then z: the last of each cell is the top
        last = np.r_[cell[order][1:] != cell[order][:-1], True]
        self.top = np.full(self.nx * self.ny, -1)
        self.top[cell[order][last]] = order[last]

    def image(self, values):
        img = np.full(self.nx * self.ny, np.nan)
        seen = self.top >= 0
        img[seen] = values[self.top[seen]]
        return img.reshape(self.ny, self.nx)


def square_of(scene, extent_m):
    laser = scene.get("laser", {})
    side = laser.get("pattern_size_m")
    if laser.get("pattern") != "square_sawtooth" or side is None:
        sys.exit("the scene's laser is not pattern = \"square_sawtooth\" with pattern_size_m")
    origin = laser.get("pattern_origin_m") or [(extent_m[0] - side) / 2, (extent_m[1] - side) / 2]
    return origin[0], origin[1], side


def nearest(snaps, t_s):
    return min(snaps, key=lambda s: abs(s["t_s"] - t_s))


def panel_grid(n, cols=4):
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.0 * rows), squeeze=False, constrained_layout=True)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat)


def show(ax, view, values, extent_mm, title, **kw):
    im = ax.imshow(view.image(values), origin="lower", extent=extent_mm, interpolation="nearest", **kw)
    ax.set_title(title, fontsize=9)
    ax.set_xticks([0, extent_mm[1] / 2, extent_mm[1]])
    ax.set_yticks([0, extent_mm[3] / 2, extent_mm[3]])
    ax.tick_params(labelsize=7)
    return im


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--scene", type=Path, required=True, help="the scene TOML the run used")
    ap.add_argument("--out", type=Path, help="folder for the PNGs (default: RUN_DIR)")
    ap.add_argument("--stats", type=Path, help="write the statistics JSON here instead of stdout")
    ap.add_argument("--temperature-times-ms", default="1,4,6,9,12,14,18,22")
    ap.add_argument("--phase-times-ms", default="4,9,14,22")
    a = ap.parse_args()
    out = a.out or a.run_dir
    out.mkdir(parents=True, exist_ok=True)
    summary = json.loads((a.run_dir / "summary.json").read_text())
    with open(a.scene, "rb") as f:
        scene = tomllib.load(f)
    snaps = load_snapshots(a.run_dir / "fields.h5")
    spacing = summary["numerics"]["spacing_m"]
    extent_m = scene["domain"]["size_m"]
    extent_mm = [0, extent_m[0] * 1e3, 0, extent_m[1] * 1e3]
    # The bed is frozen in the thermal rungs: one plan view serves every snapshot. With melt flow the
    # top particle changes, so each snapshot gets its own.
    moving = summary.get("physics") and "melt_flow" in summary["physics"]
    views = {}

    def view_of(s):
        key = s["t_s"] if moving else 0
        if key not in views:
            views[key] = PlanView(s["positions"], spacing, extent_m)
        return views[key]

    t_temp = [float(t) * 1e-3 for t in a.temperature_times_ms.split(",")]
    t_phase = [float(t) * 1e-3 for t in a.phase_times_ms.split(",")]

    fig, axes = panel_grid(len(t_temp))
    T_hi = max(float(np.nanmax(nearest(snaps, t)["T_K"])) for t in t_temp)
    for ax, t in zip(axes, t_temp):
        s = nearest(snaps, t)
        im = show(ax, view_of(s), s["T_K"], extent_mm, f"T, t = {s['t_s'] * 1e3:.0f} ms", cmap="inferno", vmin=300,
                  vmax=T_hi)
    fig.colorbar(im, ax=axes, shrink=0.6, label="T [K]")
    fig.savefig(out / "seed-temperature.png", dpi=130)
    plt.close(fig)

    rows = [("beta", "β (melt grey)"), ("alpha_ms", "α_ms"), ("alpha_wid", "α_wid")]
    fig, axes = plt.subplots(len(rows), len(t_phase), figsize=(3.2 * len(t_phase), 3.0 * len(rows)), squeeze=False,
                             constrained_layout=True)
    # One alpha_wid scale for all four times: its largest value, which the last snapshot holds.
    last_wid = snaps[-1]["alpha_wid"]
    grey = matplotlib.colormaps["viridis"].copy()
    grey.set_bad("0.6")
    for r, (field, label) in enumerate(rows):
        for c, t in enumerate(t_phase):
            s = nearest(snaps, t)
            v = np.array(s[field], dtype=float)
            if field == "beta" and "liquid_fraction" in s:
                v[s["liquid_fraction"] > 0] = np.nan
            vmax = 1.0 if field != "alpha_wid" else max(1e-6, float(np.nanmax(last_wid)))
            im = show(axes[r][c], view_of(s), v, extent_mm, f"{label}, t = {s['t_s'] * 1e3:.0f} ms", cmap=grey, vmin=0,
                      vmax=vmax)
        fig.colorbar(im, ax=list(axes[r]), shrink=0.8)
    fig.savefig(out / "seed-phases.png", dpi=130)
    plt.close(fig)

    last = snaps[-1]
    view = view_of(last)
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), constrained_layout=True)
    for ax, (field, label) in zip(axes, [("cooling_rate_solidification_K_per_s", "at the solidus"),
                                         ("cooling_rate_transus_to_ms_K_per_s", "β transus → Ms")]):
        if field not in last:   # written since 2026-12-13; older runs have the transus rate only
            ax.set_visible(False)
            continue
        with np.errstate(divide="ignore", invalid="ignore"):
            v = np.log10(last[field])
        im = show(ax, view, v, extent_mm, f"log10 cooling rate {label} [K/s]", cmap="turbo", vmin=3, vmax=7)
        ax.set_xlabel("x [mm]")
    fig.colorbar(im, ax=list(axes), shrink=0.8)
    fig.savefig(out / "seed-cooling.png", dpi=130)
    plt.close(fig)

    text = json.dumps(statistics(snaps, summary, scene, extent_m, view_of), indent=2)
    if a.stats:
        a.stats.write_text(text + "\n")
    else:
        print(text)


def band_quantiles(view, snap, melted, powder, band_m):
    seen = view.top >= 0
    top_melted = np.zeros(view.top.shape, bool)
    top_melted[seen] = melted[view.top[seen]]
    grid = top_melted.reshape(view.ny, view.nx)
    near = grid.copy()
    r = int(round(band_m / view.p))
    for dy in range(-r, r + 1):
        for dx in range(-r, r + 1):
            if dx * dx + dy * dy <= r * r:
                near |= np.roll(np.roll(grid, dy, 0), dx, 1)
    band = (near & ~grid).ravel() & seen
    idx = view.top[band]
    idx = idx[powder[idx] & ~melted[idx]]
    v = snap["peak_T_K"][idx]
    return [float(np.quantile(v, 0.5)), float(np.quantile(v, 0.9))] if v.size else None


def statistics(snaps, summary, scene, extent_m, view_of):
    """The quantities the paper reports in its section 3, each from the plan view or the particles."""
    x0, y0, side = square_of(scene, extent_m)
    last = snaps[-1]
    melted = last["peak_T_K"] >= SOLIDUS_K
    powder = last["grain_id"] >= 0
    view = view_of(last)
    ix, iy = np.meshgrid(np.arange(view.nx), np.arange(view.ny))
    cx, cy = (ix.ravel() + 0.5) * view.p, (iy.ravel() + 0.5) * view.p
    inside = (cx > x0) & (cx < x0 + side) & (cy > y0) & (cy < y0 + side) & (view.top >= 0)

    def q(v, p):
        v = v[np.isfinite(v)]
        return float(np.quantile(v, p)) if v.size else None

    rate_s = last.get("cooling_rate_solidification_K_per_s", np.full(melted.shape, np.nan))
    # The track edge: melted particles whose peak was within 100 K of the solidus.
    edge = melted & (last["peak_T_K"] < SOLIDUS_K + 100)
    core = melted & (last["peak_T_K"] > 2500)
    affected = ~melted & (last["peak_T_K"] > BETA_TRANSUS_K)
    rate_b = last["cooling_rate_transus_to_ms_K_per_s"]
    s14 = nearest(snaps, 14e-3)
    top14 = view_of(s14).top[inside]
    beta14 = s14["beta"][top14] + (s14["liquid_fraction"][top14] if "liquid_fraction" in s14 else 0)
    stats = {
        "snapshot_times_ms": [round(s["t_s"] * 1e3, 3) for s in snaps],
        "square": {"origin_m": [x0, y0], "side_m": side, "plan_cells": int(inside.sum())},
        "cooling_rate_at_solidus_K_per_s": {
            "melt_core_median (peak T > 2500 K)": q(rate_s[core], 0.5),
            "all_melted_p10_p50_p90": [q(rate_s[melted], 0.1), q(rate_s[melted], 0.5), q(rate_s[melted], 0.9)],
            "track_edge_median (peak T < solidus + 100 K)": q(rate_s[edge], 0.5),
        },
        "cooling_rate_transus_to_ms_K_per_s": {
            "melt_core_median (peak T > 2500 K)": q(rate_b[core], 0.5),
            "all_melted_p10_p50_p90": [q(rate_b[melted], 0.1), q(rate_b[melted], 0.5), q(rate_b[melted], 0.9)],
            "track_edge_median (peak T < solidus + 100 K)": q(rate_b[edge], 0.5),
            "heat_affected_unmelted_median (transus < peak T < solidus)": q(rate_b[affected], 0.5),
        },
        "unmelted_powder_peak_T_K": {
            "max": float(np.max(last["peak_T_K"][powder & ~melted], initial=-np.inf)),
            "p99": q(last["peak_T_K"][powder & ~melted], 0.99),
            # The paper's "adjacent (un-melted) powder": plan cells within one grain diameter
            # (40 um) outside the melted footprint, whose top particle is unmelted powder.
            "adjacent_band_median_p90": band_quantiles(view, last, melted, powder, 40e-6),
        },
        "alpha_wid": {"max": float(np.max(last["alpha_wid"])),
                      "max_unmelted": float(np.max(last["alpha_wid"][~melted], initial=0.0)),
                      "mean_melted": float(np.mean(last["alpha_wid"][melted])) if melted.any() else None},
        "square_interior_beta_at_14ms": {"t_ms": round(s14["t_s"] * 1e3, 3),
                                         "area_fraction_beta_or_melt_gt_0.5": float(np.mean(beta14 > 0.5)),
                                         "mean_beta_plus_melt": float(np.mean(beta14))},
        "final_melted_mean": {k: float(np.mean(last[k][melted])) if melted.any() else None
                              for k in ("beta", "alpha_ms", "alpha_wid", "alpha_gb")},
        "alpha_gb_max": float(np.max(last["alpha_gb"])),
        "summary": {k: summary.get(k) for k in ("melt_pool", "max_T_K", "phases", "counts", "timing")},
    }
    return stats


if __name__ == "__main__":
    main()
