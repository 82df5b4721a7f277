#!/usr/bin/python3
"""Process window of a campaign database: laser power vs scan speed, coloured by melt depth,
marker by melt-pool regime (the solver's regime label and criterion are stored per case).

usage: scripts/plot_window.py RESULTS.db OUT.png [--campaign NAME] [--lpbf PATH]

The database is read through `lpbf export` and `lpbf campaign status --json` (lpbf from --lpbf,
else $LPBF, else PATH).
"""
import argparse
import json
import os
import shutil
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MARKERS = {"conduction": "o", "keyhole": "^", "lack_of_fusion": "s", "no_melting": "x", "balling": "D"}


def lpbf_json(lpbf, *args):
    """Run one read-only lpbf verb and parse its JSON (the database schema stays lpbf's business)."""
    out = subprocess.run([lpbf, *args], capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"plot_window: {lpbf} {' '.join(args)}: {out.stderr.strip() or 'exit ' + str(out.returncode)}")
    return json.loads(out.stdout)


def load(db, campaign="", lpbf=None):
    """(finished rows, failed cases) of one campaign, or of every campaign when none is named."""
    lpbf = lpbf or os.environ.get("LPBF") or shutil.which("lpbf") or "lpbf"
    scope = ["--campaign", campaign] if campaign else []
    rows = [(r.get("power_W"), r.get("speed_m_per_s"), r.get("melt_depth_m"), r.get("regime") or "?",
             r.get("regime_criterion"))
            for r in lpbf_json(lpbf, "export", "--db", db, "--format", "json", *scope)]
    rows = [r for r in rows if r[0] is not None and r[1] is not None]
    failed = []
    for c in lpbf_json(lpbf, "campaign", "status", "--db", db, "--json", *scope)["campaigns"]:
        for f in c["failures"]:
            v = f.get("values") or {}
            if "laser.power_W" in v and "laser.speed_m_per_s" in v:
                failed.append((v["laser.power_W"], v["laser.speed_m_per_s"], f["status"]))
    if not rows:
        raise SystemExit(f"{db}: no finished cases to plot")
    return rows, failed


def draw(rows, failed):
    """The P-v figure: speed in m/s (the unit of the keys, the database and every lpbf plot), markers by regime, failed cases as red crosses."""
    P = np.array([r[0] for r in rows])
    v = np.array([r[1] for r in rows])
    d_um = np.array([np.nan if r[2] is None else 1e6 * r[2] for r in rows])
    regimes = [r[3] for r in rows]
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=120)
    vmin, vmax = np.nanmin(d_um), np.nanmax(d_um)
    sc = None
    for reg in sorted(set(regimes)):
        m = np.array([r == reg for r in regimes])
        sc = ax.scatter(v[m], P[m], c=d_um[m], cmap="viridis", vmin=vmin, vmax=vmax, s=90,
                        marker=MARKERS.get(reg, "P"), edgecolors="k", linewidths=0.6, label=reg)
    for Pf, vf, st in failed:
        ax.scatter([vf], [Pf], marker="X", s=110, c="red", label=f"failed ({st})")
    # Lines of constant linear energy density P/v, the usual first guide on a P-v map.
    vs = np.linspace(v.min() * 0.95, v.max() * 1.05, 50)
    for e in (100, 200, 300):
        ax.plot(vs, e * vs, color="0.6", lw=0.8, ls="--")
        if e * vs[-1] <= P.max() * 1.1:
            ax.annotate(f"{e} J/m", (vs[-1], e * vs[-1]), fontsize=7, color="0.4")
    ax.set_ylim(P.min() * 0.9, P.max() * 1.1)
    cb = fig.colorbar(sc, ax=ax)
    cb.set_label("melt depth [µm]")
    ax.set_xlabel("scan speed [m/s]")
    ax.set_ylabel("laser power [W]")
    handles, labels = ax.get_legend_handles_labels()
    uniq = dict(zip(labels, handles))
    ax.legend(uniq.values(), uniq.keys(), fontsize=8, loc="upper left", title="regime", title_fontsize=8)
    crit = rows[0][4] or ""
    ax.set_title("Process window (Ti-6Al-4V single track)", fontsize=10)
    if crit:
        fig.text(0.01, 0.005, "regime: " + crit[:150], fontsize=5.5, color="0.3")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return fig


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("db")
    ap.add_argument("png")
    ap.add_argument("--campaign", default="")
    ap.add_argument("--lpbf", default=None, help="the lpbf binary (default: $LPBF, else lpbf on PATH)")
    a = ap.parse_args()
    draw(*load(a.db, a.campaign, a.lpbf)).savefig(a.png)
    print(a.png)


if __name__ == "__main__":
    main()
