#!/usr/bin/python3
"""Work-precision plot of a Pelton study: L1(rho) against wall time, log-log, one line per
series.

Reads the study.csv that `pelton study` writes (columns label, value, method, L1_rho,
wall_time_s, exit_code, pareto, ...). Each series is drawn in the order of its runs, each
point labelled with its sweep value; runs that failed (exit_code != 0) or have no error
(no exact solution) are left out and counted in the legend. The Pareto front over all
series (no other run both faster and more accurate) is drawn as a grey step line.

    /usr/bin/python3 share/plot/plot_study.py shock_tube/study.csv \
        --output shock_tube/work_precision.png --title "Shock tube"

`pelton study` runs it itself. Use Debian's /usr/bin/python3 (python3-matplotlib); another
python3 on PATH may lack matplotlib.
"""
import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib import ticker  # noqa: E402

# One colour per method, so that the series of a method read as a family.
METHOD_COLOURS = {"sph": "tab:blue", "fv": "tab:orange", "coupled": "tab:green"}
OTHER_COLOURS = ["tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan"]
MARKERS = ["o", "s", "^", "D", "v", "P", "X", "*"]
LINESTYLES = ["-", "--", "-.", ":"]


def number(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def read_study(path):
    """Returns [(label, method, [(time, L1, value)], skipped)] in file order."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        need = {"label", "method", "L1_rho", "wall_time_s", "exit_code"}
        if reader.fieldnames is None or not need <= set(reader.fieldnames):
            sys.exit(f"{path}: not a study.csv (needs columns {', '.join(sorted(need))})")
        series = {}
        for row in reader:
            s = series.setdefault(row["label"], {"method": row["method"], "points": [], "skipped": 0})
            if not s["method"]:
                s["method"] = row["method"]
            t, e = number(row["wall_time_s"]), number(row["L1_rho"])
            if row["exit_code"] != "0" or t is None or e is None or t <= 0 or e <= 0:
                s["skipped"] += 1
                continue
            s["points"].append((t, e, row.get("value", "")))
    return [(label, s["method"], s["points"], s["skipped"]) for label, s in series.items()]


def pareto_front(points):
    front, best = [], math.inf
    for t, e in sorted(points):
        if e < best:
            front.append((t, e))
            best = e
    return front


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", help="study.csv written by pelton study")
    ap.add_argument("-o", "--output", default="work_precision.png", help="picture file (.png, .pdf, .svg)")
    ap.add_argument("--title", default=None, help="plot title")
    ap.add_argument("--no-values", action="store_true", help="do not label points with their sweep values")
    args = ap.parse_args(argv)

    series = read_study(args.csv)
    fig, ax = plt.subplots(figsize=(8, 5.6), dpi=120)
    per_method = {}
    others = 0
    drawn = []
    for label, method, pts, skipped in series:
        k = per_method.get(method, 0)
        per_method[method] = k + 1
        if method in METHOD_COLOURS:
            colour = METHOD_COLOURS[method]
        else:
            colour = OTHER_COLOURS[others % len(OTHER_COLOURS)]
            others += 1
        name = f"{label} ({method})" if method and method.lower() not in label.lower() else label
        if skipped:
            name += f", {skipped} run{'s' if skipped > 1 else ''} not shown"
        if not pts:
            ax.plot([], [], color=colour, label=name + " (no data)")
            continue
        t, e, v = zip(*pts)
        ax.loglog(t, e, color=colour, marker=MARKERS[k % len(MARKERS)], linestyle=LINESTYLES[k % len(LINESTYLES)],
                  markersize=6, linewidth=1.5, label=name)
        drawn.extend(zip(t, e))
        if not args.no_values:
            for ti, ei, vi in pts:
                if vi:
                    ax.annotate(vi, (ti, ei), textcoords="offset points", xytext=(4, 4), fontsize=7, color=colour)
    front = pareto_front(drawn)
    if len(front) > 1:
        ft, fe = zip(*front)
        ax.step(ft, fe, where="post", color="0.5", linewidth=4, alpha=0.3, zorder=0, label="Pareto front")
    ax.set_xscale("log")
    ax.set_yscale("log")
    # Errors of a study often span about a decade: label 1-2-5 steps, not only powers of ten.
    ax.yaxis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax.yaxis.set_major_formatter(ticker.FormatStrFormatter("%g"))
    ax.yaxis.set_minor_formatter(ticker.NullFormatter())
    ax.set_xlabel("wall time (s)")
    ax.set_ylabel(r"$L_1(\rho)$ error (kg/m$^3$)")
    if args.title:
        ax.set_title(args.title)
    ax.grid(True, which="both", alpha=0.3)
    if series:
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.output)
    print(f"{args.output}: {len(drawn)} runs in {len(series)} series")
    return 0


if __name__ == "__main__":
    sys.exit(main())
