#!/usr/bin/python3
"""Work-precision plot of a Pelton study: L1(rho) against wall time, log-log, one line per
series.

Reads the study.csv that `pelton study` writes (columns label, value, method, L1_rho,
wall_time_s, exit_code, pareto, ...). Each series is drawn in the order of its runs, each
point labelled with its sweep value; runs that failed (exit_code != 0) or have no error
(no exact solution) are left out and counted in the legend. Labels are placed one by one
beside their point, on the side where they cover no other label, marker, line or the
legend (or as little of them as possible). The Pareto front over all series (no other run
both faster and more accurate) is drawn as a grey step line.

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
import matplotlib.transforms  # noqa: E402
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


# Label positions tried around a point, in order of preference: (dx, dy) in points and the
# text alignment that puts the label on that side.
_SIDES = [((1, 1), "left", "bottom"), ((1, -1), "left", "top"), ((-1, 1), "right", "bottom"),
          ((-1, -1), "right", "top"), ((1, 0), "left", "center"), ((-1, 0), "right", "center"),
          ((0, 1), "center", "bottom"), ((0, -1), "center", "top")]
_CANDIDATES = [((dx * r, dy * r), ha, va) for r in (4, 9, 15, 22) for (dx, dy), ha, va in _SIDES]


def _segment_hits_box(p, q, box):
    """Whether the segment p-q (display coordinates) meets the rectangle box (Bbox)."""
    (x0, y0), (x1, y1) = p, q
    t0, t1 = 0.0, 1.0
    dx, dy = x1 - x0, y1 - y0
    # Liang-Barsky clipping.
    for pk, qk in ((-dx, x0 - box.x0), (dx, box.x1 - x0), (-dy, y0 - box.y0), (dy, box.y1 - y0)):
        if pk == 0:
            if qk < 0:
                return False
        else:
            t = qk / pk
            if pk < 0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
            if t0 > t1:
                return False
    return True


def place_labels(fig, ax, labels, lines, fontsize=7):
    """Annotates each (x, y, text, colour) of `labels` at the candidate position that overlaps
    the fewest placed labels, markers, line segments and the legend (greedy, in order)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    to_display = ax.transData.transform
    marker_r = 4.0 * fig.dpi / 72.0
    markers = []
    for x, y, _, _ in labels:
        px, py = to_display((x, y))
        markers.append(matplotlib.transforms.Bbox([[px - marker_r, py - marker_r], [px + marker_r, py + marker_r]]))
    segments = []
    for xs, ys in lines:
        pts = [to_display(p) for p in zip(xs, ys)]
        segments.extend(zip(pts, pts[1:]))
    legend = ax.get_legend()
    fixed = [legend.get_window_extent(renderer)] if legend else []
    frame = ax.get_window_extent(renderer)
    placed = []
    for i, (x, y, text, colour) in enumerate(labels):
        ann = ax.annotate(text, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=fontsize, color=colour)
        best = None
        for rank, (offset, ha, va) in enumerate(_CANDIDATES):
            ann.set_position(offset)
            ann.set_ha(ha)
            ann.set_va(va)
            box = ann.get_window_extent(renderer).padded(1.0)
            cost = 1000.0 * sum(box.overlaps(b) for b in placed)
            cost += 300.0 * sum(box.overlaps(b) for b in fixed)
            cost += 300.0 * sum(box.overlaps(b) for j, b in enumerate(markers) if j != i)
            cost += 20.0 * sum(_segment_hits_box(p, q, box) for p, q in segments)
            if not (frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1):
                cost += 500.0
            cost += rank
            if best is None or cost < best[0]:
                best = (cost, offset, ha, va, box)
        _, offset, ha, va, box = best
        ann.set_position(offset)
        ann.set_ha(ha)
        ann.set_va(va)
        placed.append(box)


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
    labels, lines = [], []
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
        lines.append((t, e))
        if not args.no_values:
            labels.extend((ti, ei, vi, colour) for ti, ei, vi in pts if vi)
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
    # After the layout, so that the display positions the labels are placed by are final.
    place_labels(fig, ax, labels, lines)
    fig.savefig(args.output)
    print(f"{args.output}: {len(drawn)} runs in {len(series)} series")
    return 0


if __name__ == "__main__":
    sys.exit(main())
