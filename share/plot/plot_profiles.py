#!/usr/bin/python3
"""Density, velocity and pressure profiles of one or more Pelton runs (seed paper,
figures 6-7 style).

Each RUN is a run folder (its final.csv is read) or a CSV file written by Pelton (header
with x, rho, u, p, domain and optionally weight), optionally followed by =LABEL. Every
domain of a run is drawn separately: particles as markers (covered particles, weight 0,
as hollow markers), FV cells as a line with small dots.

    /usr/bin/python3 share/plot/plot_profiles.py out/coupled=coupled out/sph=SPH \
        --exact exact.csv --xlim 0.3 0.7 --title "Shock tube, t = 1e-5 s" --output tube.png

Run it with Debian's /usr/bin/python3 (python3-matplotlib); another python3 on PATH may
lack matplotlib.
"""
import argparse
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FIELDS = [("rho", "density (kg/m$^3$)"), ("u", "velocity (m/s)"), ("p", "pressure (Pa)")]


def read_csv(path):
    """Returns {domain: {column: [values]}}; files without a domain column give one domain ''."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or "x" not in reader.fieldnames:
            sys.exit(f"{path}: not a profile CSV (no 'x' column in the header)")
        out = {}
        for row in reader:
            dom = row.get("domain", "") or ""
            cols = out.setdefault(dom, {})
            for key, val in row.items():
                if key == "domain" or val is None or val == "":
                    continue
                try:
                    cols.setdefault(key, []).append(float(val))
                except ValueError:
                    pass
    return out


def parse_run(spec):
    path, label = spec, None
    if "=" in spec and not os.path.exists(spec):
        path, label = spec.rsplit("=", 1)
    csv_path = os.path.join(path, "final.csv") if os.path.isdir(path) else path
    if not os.path.isfile(csv_path):
        sys.exit(f"{spec}: no such run folder or CSV file ({csv_path})")
    if label is None:
        label = os.path.basename(os.path.normpath(path))
    return csv_path, label


def sorted_by_x(cols):
    order = sorted(range(len(cols["x"])), key=lambda i: cols["x"][i])
    return {k: [v[i] for i in order] for k, v in cols.items() if len(v) == len(order)}


def is_mesh(domain_name, mesh_names):
    # The CSV does not say which solver made a domain; only the drawing style depends on it.
    if mesh_names is not None:
        return domain_name in mesh_names
    return domain_name.startswith("fv") or domain_name.startswith("mesh")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", metavar="RUN[=LABEL]",
                    help="run folder (with final.csv) or profile CSV, optionally =LABEL")
    ap.add_argument("--exact", metavar="CSV", help="exact solution CSV (columns x and rho/u/p)")
    ap.add_argument("--exact-label", default="exact", help="legend label of the exact solution")
    ap.add_argument("--xlim", nargs=2, type=float, metavar=("XMIN", "XMAX"), help="x range shown")
    ap.add_argument("--title", default=None, help="figure title")
    ap.add_argument("--output", "-o", default="profiles.png", help="PNG file written")
    ap.add_argument("--mesh-domains", nargs="+", metavar="NAME", default=None,
                    help="domains drawn as meshes (lines); default: names starting with fv or mesh")
    ap.add_argument("--dpi", type=int, default=150)
    args = ap.parse_args(argv)

    fig, axes = plt.subplots(len(FIELDS), 1, sharex=True, figsize=(7.5, 9.0))
    prop = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    markers = ["o", "s", "^", "D", "v", "x"]

    if args.exact:
        ex = read_csv(args.exact)
        for cols in ex.values():
            cols = sorted_by_x(cols)
            for ax, (key, _) in zip(axes, FIELDS):
                if key in cols:
                    ax.plot(cols["x"], cols[key], "-", color="k", lw=1.2, label=args.exact_label, zorder=5)
            break

    series = 0
    for r, spec in enumerate(args.runs):
        path, label = parse_run(spec)
        data = read_csv(path)
        for dom, cols in data.items():
            cols = sorted_by_x(cols)
            color = prop[series % len(prop)]
            series += 1
            name = f"{label} ({dom})" if dom and len(data) > 1 else label
            mesh = is_mesh(dom, args.mesh_domains)
            w = cols.get("weight")
            for ax, (key, _) in zip(axes, FIELDS):
                if key not in cols:
                    continue
                if mesh:
                    ax.plot(cols["x"], cols[key], "-", color=color, lw=1.0, marker=".", ms=2, label=name)
                    continue
                m = markers[r % len(markers)]
                xs = cols["x"]
                ys = cols[key]
                if w is None:
                    ax.plot(xs, ys, m, color=color, ms=3, label=name)
                    continue
                live = [i for i in range(len(xs)) if w[i] > 0]
                dead = [i for i in range(len(xs)) if w[i] <= 0]
                ax.plot([xs[i] for i in live], [ys[i] for i in live], m, color=color, ms=3, label=name)
                if dead:
                    ax.plot([xs[i] for i in dead], [ys[i] for i in dead], m, color=color, ms=3,
                            mfc="none", alpha=0.5, label=f"{name}, covered")

    for ax, (key, ylabel) in zip(axes, FIELDS):
        ax.set_ylabel(ylabel)
        ax.grid(True, alpha=0.3)
        if args.xlim:
            ax.set_xlim(*args.xlim)
            # Scale y to what is visible, not to the whole domain.
            ys = [y for line in ax.get_lines() for x, y in zip(line.get_xdata(), line.get_ydata())
                  if args.xlim[0] <= x <= args.xlim[1]]
            if ys:
                lo, hi = min(ys), max(ys)
                pad = 0.05 * (hi - lo) if hi > lo else max(abs(hi), 1.0) * 1e-3
                ax.set_ylim(lo - pad, hi + pad)
    axes[-1].set_xlabel("x (m)")
    axes[0].legend(fontsize=8, loc="best")
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    fig.savefig(args.output, dpi=args.dpi)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
