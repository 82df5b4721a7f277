#!/usr/bin/env python3
"""Process window of a campaign database: laser power vs scan speed, coloured by melt depth,
marker by melt-pool regime (the solver's regime label and criterion are stored per case).

usage: scripts/plot_window.py RESULTS.db OUT.png [--campaign NAME]
"""
import argparse
import sqlite3

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MARKERS = {"conduction": "o", "keyhole": "^", "lack_of_fusion": "s", "no_melting": "x", "balling": "D"}


def load(db, campaign=""):
    """(finished rows, failed cases) of one campaign, or of every campaign when none is named."""
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    where, args = ("WHERE campaign = ?", (campaign,)) if campaign else ("", ())
    table = "campaign_results" if campaign else "results"
    rows = con.execute(
        f"SELECT power_W, speed_m_per_s, melt_depth_m, coalesce(regime, '?'), regime_criterion FROM {table} {where}", args
    ).fetchall()
    # Failed cases of the campaign asked for (all campaigns only when none is named).
    in_campaign = (" AND la.case_id IN (SELECT p.case_id FROM point p JOIN campaign k USING (campaign_id) WHERE k.name = ?)"
                   if campaign else "")
    failed = con.execute(
        "SELECT c.power_W, c.speed_m_per_s, la.status FROM latest_attempt la JOIN case_ c USING (case_id) "
        "WHERE la.status NOT IN ('ok', 'running', 'lost', 'cancelled')" + in_campaign, args
    ).fetchall()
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
    a = ap.parse_args()
    draw(*load(a.db, a.campaign)).savefig(a.png)
    print(a.png)


if __name__ == "__main__":
    main()
