#!/usr/bin/python3
"""Error vs wall time of an accuracy study (`lpbf study accuracy ... --format json`).

usage: plot_accuracy.py REPORT.json OUT.png

One line per quantity through its (wall time, |relative error|) points in order of wall time;
each point is labelled with its rung and spacing. Points on the quantity's Pareto front (no
other point is both faster and more accurate) are ringed. The reference case (error 0 by
definition) is the dashed vertical line at its wall time. Errors below 1e-4 are drawn at 1e-4.

A study against measurements (`--against`, the report has "against") is drawn instead as one
panel per measured target: mean |relative error| against the measurements vs mean wall time
per case, one line per rung through its spacings (labelled), rung 0 a single point.
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FLOOR = 1e-4
LABELS = {
    "melt_pool.width_m": "melt-pool width",
    "melt_pool.depth_m": "melt-pool depth",
    "melt_pool.length_m": "melt-pool length",
    "melt_pool.max_T_K": "peak temperature",
    "cooling_rate_K_per_s.median": "median cooling rate",
    "phases.melted.alpha_ms": "final alpha_ms",
}


def pareto(points):
    """Indices of points (t, e) not dominated by another point (t' <= t and e' <= e, one strictly)."""
    front = []
    for i, (t, e) in enumerate(points):
        dominated = any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for j, (t2, e2) in enumerate(points) if j != i)
        if not dominated:
            front.append(i)
    return front


def tag(row):
    p = row["spacing_m"]
    return f"r{row['rung']}" + (f" {p * 1e6:g}um" if p is not None else "")


def plot_against(rep, out):
    targets = rep["against"]["targets"]
    fig, axes = plt.subplots(1, len(targets), figsize=(max(7.0, 5.5 * len(targets)), 4.8), squeeze=False)
    for k, (ax, target) in enumerate(zip(axes[0], targets)):
        missing = []
        for rung in sorted({r["rung"] for r in rep["rows"]}):
            pts = sorted((r["wall_s"], 100.0 * r["measured_error"][k]["mean_rel_error"], r) for r in rep["rows"]
                         if r["rung"] == rung and r["wall_s"] is not None
                         and r["measured_error"][k]["mean_rel_error"] is not None)
            if not pts:
                missing.append(str(rung))
                continue
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=f"rung {rung}")
            for t, e, r in pts:
                ax.annotate(tag(r), (t, e), textcoords="offset points", xytext=(4, 4), fontsize=7)
        used = max((r["measured_error"][k]["rows_used"] for r in rep["rows"]), default=0)
        empty = rep["rows"][0]["measured_error"][k]["rows_empty"] if rep["rows"] else 0
        ax.set_xscale("log")
        ax.set_ylim(bottom=0)
        ax.set_xlabel("mean wall time per case [s]")
        ax.set_ylabel("mean |sim - measured| / measured [%]")
        ax.set_title(f"{target['column']} -> {target['quantity']}\n({used} measured rows"
                     + (f", {empty} empty cell(s) skipped" if empty else "") + ")", fontsize=9)
        if missing:
            ax.annotate(f"no value from rung {', '.join(missing)} (summary lacks {target['quantity']}, or cases failed)",
                        (0.02, 0.02), xycoords="axes fraction", fontsize=7, color="grey")
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.suptitle(f"Error against measurements vs cost\n{rep['campaign']}", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(out)


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with open(sys.argv[1]) as f:
        rep = json.load(f)
    if "against" in rep:
        plot_against(rep, sys.argv[2])
        return
    ref = rep["reference"]
    rows = [r for r in rep["rows"] if r["case_id"] != ref["case_id"] and r["wall_s"] is not None]
    fig, ax = plt.subplots(figsize=(8, 5.5))
    drawn = 0
    for q, label in LABELS.items():
        pts = sorted((r["wall_s"], max(abs(r["error"][q]), FLOOR), r) for r in rows if r["error"].get(q) is not None)
        if not pts:
            continue
        t = [p[0] for p in pts]
        e = [p[1] for p in pts]
        (line,) = ax.plot(t, e, marker="o", label=label)
        front = pareto([(a, b) for a, b, _ in pts])
        ax.scatter([t[i] for i in front], [e[i] for i in front], s=160, facecolors="none", edgecolors=line.get_color(),
                   linewidths=1.5)
        if drawn == 0:
            for a, b, r in pts:
                ax.annotate(tag(r), (a, b), textcoords="offset points", xytext=(4, 4), fontsize=7)
        drawn += 1
    ref_row = next((r for r in rep["rows"] if r["case_id"] == ref["case_id"]), None)
    if ref_row and ref_row["wall_s"]:
        ax.axvline(ref_row["wall_s"], color="grey", linestyle="--", linewidth=1)
        ax.annotate(f"reference ({tag(ref_row)})", (ref_row["wall_s"], FLOOR), rotation=90, fontsize=7,
                    textcoords="offset points", xytext=(-10, 4), color="grey")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time per case [s]")
    ax.set_ylabel("|relative error| vs reference")
    ax.set_title(f"What accuracy costs: {rep['campaign']}\n(rings: Pareto front per quantity; labels: rung, spacing; "
                 f"errors below {FLOOR:g} drawn at {FLOOR:g})", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    if drawn:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=120)
    print(sys.argv[2])


if __name__ == "__main__":
    main()
