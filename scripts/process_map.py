#!/usr/bin/python3
"""Process map (power vs speed) from `lpbf surrogate map` output.

  scripts/process_map.py MAP.csv --out map.png [--points POINTS.csv] [--layer-m LAYER]
                         [--keyhole-ratio 0.5] [--response melt_pool.depth_m]

MAP.csv: grid rows with the two inputs (laser.speed_m_per_s, laser.power_W) and, per model,
<response> and <response>_sd (surrogate mean and standard deviation).
POINTS.csv (optional): the simulated cases (`surrogate map --points`), drawn on top, marked by
their stored regime when the column exists.

Drawn: filled contours of the response mean; black contour lines; for each regime boundary the
mean's contour (solid) and its +-2 sd band (the region where the surrogate cannot tell which side
of the boundary a point is on, |mean - level| < 2 sd, hatched).
Regime criterion (the solver's, solver/metrics/summary.cpp): lack of fusion where the melt-pool
depth is below the powder layer thickness (powder scenes only: without --layer-m, which `lpbf
surrogate map` takes from the campaign's scene, there is no such line); keyhole where depth / width > keyhole ratio (0.5 =
depth beyond the half-width); conduction between. The keyhole boundary needs both a depth and a
width model in MAP.csv; with only one it is left out (and the legend says so).
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

POWER = "laser.power_W"
SPEED = "laser.speed_m_per_s"
DEPTH = "melt_pool.depth_m"
WIDTH = "melt_pool.width_m"


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"process_map: {path}: no rows")
    return rows


def grid(rows, column):
    """Reshape a column of the row-major map onto (speed, power) axes."""
    speeds = sorted({float(r[SPEED]) for r in rows})
    powers = sorted({float(r[POWER]) for r in rows})
    z = np.full((len(powers), len(speeds)), np.nan)
    si = {v: i for i, v in enumerate(speeds)}
    pi = {v: i for i, v in enumerate(powers)}
    for r in rows:
        z[pi[float(r[POWER])], si[float(r[SPEED])]] = float(r[column])
    return np.array(speeds), np.array(powers), z


def band(ax, S, P, mean, sd, level, colour, label):
    """Boundary mean = level with its +-2 sd band."""
    if np.nanmin(mean) < level < np.nanmax(mean):
        ax.contour(S, P, mean, levels=[level], colors=[colour], linewidths=2.0)
    else:
        label += ": not crossed in this map"
    inside = (np.abs(mean - level) < 2.0 * sd).astype(float)
    if inside.any():
        ax.contourf(S, P, inside, levels=[0.5, 1.5], colors="none", hatches=["////"])
        if not inside.all():
            ax.contour(S, P, inside, levels=[0.5], colors=[colour], linewidths=0.6, linestyles="dashed")
    return plt.Line2D([0], [0], color=colour, lw=2, label=label)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("map_csv")
    ap.add_argument("--out", required=True)
    ap.add_argument("--points")
    ap.add_argument("--response", default=None, help="column to colour (default: depth if present, else the first)")
    ap.add_argument("--layer-m", type=float, default=None,
                    help="powder layer thickness of the scene [m]; omit for a bare plate (no lack-of-fusion line)")
    ap.add_argument("--keyhole-ratio", type=float, default=0.5, help="depth/width above which the pool is a keyhole")
    ap.add_argument("--title", default="")
    a = ap.parse_args()

    rows = read_csv(a.map_csv)
    cols = rows[0].keys()
    for c in (POWER, SPEED):
        if c not in cols:
            sys.exit(f"process_map: {a.map_csv}: needs a '{c}' column (a map over power and speed)")
    responses = [c for c in cols if c not in (POWER, SPEED) and not c.endswith("_sd")]
    response = a.response or (DEPTH if DEPTH in responses else responses[0])
    if response not in responses:
        sys.exit(f"process_map: {a.map_csv}: no column '{response}' (have {', '.join(responses)})")

    s, p, mean = grid(rows, response)
    _, _, sd = grid(rows, response + "_sd")
    S, P = np.meshgrid(s, p)  # speed in m/s, as in every lpbf plot
    scale, unit = (1e6, "um") if response.endswith("_m") else (1.0, "")

    fig, ax = plt.subplots(figsize=(7.5, 5.5), dpi=130)
    filled = ax.contourf(S, P, mean * scale, levels=14, cmap="viridis")
    lines = ax.contour(S, P, mean * scale, levels=filled.levels[::2], colors="k", linewidths=0.5)
    ax.clabel(lines, fmt="%.0f", fontsize=7)
    fig.colorbar(filled, ax=ax, label=f"{response} [{unit}] (surrogate mean)")

    handles = []
    if DEPTH in responses and a.layer_m:
        _, _, d = grid(rows, DEPTH)
        _, _, dsd = grid(rows, DEPTH + "_sd")
        handles.append(band(ax, S, P, d, dsd, a.layer_m, "tab:red",
                            f"lack of fusion: depth < layer {a.layer_m * 1e6:g} um (+-2 sd hatched)"))
    elif DEPTH in responses:
        handles.append(plt.Line2D([0], [0], color="none", label="no lack-of-fusion line: bare plate (no powder layer)"))
    if DEPTH in responses and WIDTH in responses:
        _, _, d = grid(rows, DEPTH)
        _, _, w = grid(rows, WIDTH)
        _, _, dsd = grid(rows, DEPTH + "_sd")
        _, _, wsd = grid(rows, WIDTH + "_sd")
        # g = depth - r * width; its sd from independent GPs: sqrt(sd_d^2 + r^2 sd_w^2).
        g = d - a.keyhole_ratio * w
        gsd = np.sqrt(dsd**2 + (a.keyhole_ratio * wsd) ** 2)
        handles.append(band(ax, S, P, g, gsd, 0.0, "tab:orange",
                            f"keyhole: depth/width > {a.keyhole_ratio:g} (+-2 sd hatched)"))
    else:
        handles.append(plt.Line2D([0], [0], color="none", label="keyhole boundary needs depth and width models"))

    if a.points:
        pts = read_csv(a.points)
        markers = {"lack_of_fusion": ("v", "tab:red"), "conduction": ("o", "white"), "keyhole": ("^", "tab:orange"),
                   "no_melting": ("x", "grey")}
        seen = set()
        for r in pts:
            reg = r.get("regime", "") or "simulated"
            m, c = markers.get(reg, ("o", "white"))
            ax.scatter(float(r[SPEED]), float(r[POWER]), marker=m, c=c, edgecolors="k", s=36, zorder=5,
                       clip_on=False, label=None if reg in seen else f"simulated: {reg}")
            seen.add(reg)
        h, _ = ax.get_legend_handles_labels()
        handles += h

    ax.set_xlabel("scan speed [m/s]")
    ax.set_ylabel("laser power [W]")
    ax.set_title(a.title or f"process map: {response}")
    ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.85)
    fig.tight_layout()
    fig.savefig(a.out)
    print(a.out)


if __name__ == "__main__":
    main()
