#!/usr/bin/python3
"""Density and velocity fields of one 2D Pelton run, from its final.csv (or any samples
CSV Pelton writes: profile_NNNN.csv, failed_state.csv).

Two panels: the density, and the velocity magnitude (--velocity speed, the default) or one
component (--velocity u / v). Particles are coloured dots (covered ones, weight 0, hollow);
FV cells are drawn as a pcolormesh of their cells (the cell centres must form a Cartesian
grid), and each FV block is outlined with a rectangle. Which domains are meshes: --mesh-domains,
else summary.json beside the CSV (method "fv"), else names starting with fv or mesh.

    /usr/bin/python3 share/plot/plot_fields.py out/channel --title "t = 20 us" --output fields.png

A 1D run gives line plots of the density and of u (as share/plot/plot_profiles.py does for
several runs); a 3D run is refused (open its VTK files in ParaView, docs/output.md).

Run it with Debian's /usr/bin/python3 (python3-matplotlib); another python3 on PATH may
lack matplotlib.
"""
import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402


def read_samples(path):
    """(dimension, {domain: {column: [values]}}) of a Pelton samples CSV."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        cols = reader.fieldnames or []
        if "x" not in cols or "rho" not in cols:
            sys.exit(f"{path}: not a Pelton samples CSV (no x or rho column in the header)")
        dim = 1 + ("y" in cols) + ("z" in cols)
        out = {}
        for row in reader:
            dom = out.setdefault(row.get("domain", "") or "", {})
            for key, val in row.items():
                if key == "domain" or val in (None, ""):
                    continue
                dom.setdefault(key, []).append(float(val))
    return dim, out


def mesh_domains(csv_path, given):
    if given is not None:
        return set(given)
    summary = os.path.join(os.path.dirname(os.path.abspath(csv_path)), "summary.json")
    try:
        with open(summary) as f:
            return {d["name"] for d in json.load(f).get("domains", []) if d.get("method") == "fv"}
    except (OSError, ValueError, KeyError, TypeError):
        return None


def is_mesh(name, meshes):
    if meshes is not None:
        return name in meshes
    return name.startswith("fv") or name.startswith("mesh")


def velocity(cols, which, dim):
    comps = [cols.get(c, [0.0] * len(cols["x"])) for c in ("u", "v", "w")[:dim]]
    if which == "speed":
        return [math.sqrt(sum(c[i] ** 2 for c in comps)) for i in range(len(cols["x"]))]
    if which not in cols:
        sys.exit(f"no velocity component '{which}' in a {dim}D run")
    return cols[which]


def edges(centres):
    """Cell faces from sorted cell centres (midpoints; the ends mirrored)."""
    c = sorted(set(centres))
    if len(c) == 1:
        return [c[0] - 0.5, c[0] + 0.5]  # one cell across: a nominal width
    mids = [(a + b) / 2 for a, b in zip(c, c[1:])]
    return [c[0] - (mids[0] - c[0])] + mids + [c[-1] + (c[-1] - mids[-1])]


def cell_grid(cols, values):
    """(x faces, y faces, 2D list [j][i]) of cells whose centres form a Cartesian grid, or None."""
    xs, ys = sorted(set(cols["x"])), sorted(set(cols["y"]))
    if len(xs) * len(ys) != len(cols["x"]):
        return None
    ix = {x: i for i, x in enumerate(xs)}
    iy = {y: j for j, y in enumerate(ys)}
    grid = [[math.nan] * len(xs) for _ in ys]
    for x, y, v in zip(cols["x"], cols["y"], values):
        grid[iy[y]][ix[x]] = v
    return edges(xs), edges(ys), grid


def plot_2d(args, data, meshes):
    vlabel = "speed |v| (m/s)" if args.velocity == "speed" else f"velocity {args.velocity} (m/s)"
    fields = [("rho", "density (kg/m$^3$)"), ("velocity", vlabel)]
    height = args.height
    if height is None:  # panels as wide as the figure, as high as the data's aspect asks
        xs = [x for c in data.values() for x in c["x"]]
        ys = [y for c in data.values() for y in c["y"]]
        xspan, yspan = (max(xs) - min(xs)) or 1.0, (max(ys) - min(ys)) or 1.0
        height = len(fields) * min(max(0.75 * args.width * yspan / xspan, 1.3), 5.0) + 1.0
    fig, axes = plt.subplots(len(fields), 1, figsize=(args.width, height), squeeze=False)
    for ax, (key, label) in zip(axes[:, 0], fields):
        per_dom = {n: (c["rho"] if key == "rho" else velocity(c, args.velocity, 2)) for n, c in data.items()}
        every = [v for vals in per_dom.values() for v in vals if math.isfinite(v)]
        if not every:
            sys.exit("no finite values to draw")
        lo, hi = min(every), max(every)
        if hi == lo:
            hi = lo + max(abs(lo), 1.0) * 1e-9
        norm = Normalize(vmin=lo, vmax=hi)
        mappable = None
        for name, cols in data.items():
            vals = per_dom[name]
            if is_mesh(name, meshes):
                g = cell_grid(cols, vals)
                if g is None:  # not a Cartesian block: its cells as squares
                    mappable = ax.scatter(cols["x"], cols["y"], c=vals, norm=norm, cmap=args.cmap, s=args.size,
                                          marker="s", zorder=2)
                else:
                    fx, fy, grid = g
                    mappable = ax.pcolormesh(fx, fy, grid, norm=norm, cmap=args.cmap, shading="flat", zorder=2)
                    ax.add_patch(Rectangle((fx[0], fy[0]), fx[-1] - fx[0], fy[-1] - fy[0], fill=False,
                                           edgecolor="k", lw=1.0, zorder=3))
                    ax.annotate(name, (fx[0], fy[-1]), fontsize=7, va="bottom", zorder=3)
                continue
            w = cols.get("weight", [1.0] * len(vals))
            live = [i for i in range(len(vals)) if w[i] > 0]
            dead = [i for i in range(len(vals)) if not w[i] > 0]
            mappable = ax.scatter([cols["x"][i] for i in live], [cols["y"][i] for i in live],
                                  c=[vals[i] for i in live], norm=norm, cmap=args.cmap, s=args.size, lw=0, zorder=1)
            if dead:
                ax.scatter([cols["x"][i] for i in dead], [cols["y"][i] for i in dead], s=args.size,
                           facecolors="none", edgecolors="0.5", lw=0.5, zorder=1)
        fig.colorbar(mappable, ax=ax, label=label)
        ax.set_aspect("equal")
        ax.set_ylabel("y (m)")
        if args.xlim:
            ax.set_xlim(*args.xlim)
        if args.ylim:
            ax.set_ylim(*args.ylim)
    axes[-1, 0].set_xlabel("x (m)")
    return fig


def plot_1d(args, data, meshes):
    fig, axes = plt.subplots(2, 1, sharex=True, figsize=(args.width, args.height or 6.0))
    for name, cols in data.items():
        order = sorted(range(len(cols["x"])), key=lambda i: cols["x"][i])
        xs = [cols["x"][i] for i in order]
        for ax, vals in zip(axes, (cols["rho"], cols["u"])):
            ys = [vals[i] for i in order]
            if is_mesh(name, meshes):
                ax.plot(xs, ys, "-", lw=1.0, marker=".", ms=2, label=name)
                continue
            w = [cols["weight"][i] for i in order] if "weight" in cols else [1.0] * len(xs)
            live = [k for k in range(len(xs)) if w[k] > 0]
            dead = [k for k in range(len(xs)) if not w[k] > 0]
            line, = ax.plot([xs[k] for k in live], [ys[k] for k in live], "o", ms=3, label=name)
            if dead:  # covered by a mesh: hollow
                ax.plot([xs[k] for k in dead], [ys[k] for k in dead], "o", ms=3, mfc="none", alpha=0.5,
                        color=line.get_color(), label=f"{name}, covered")
    axes[0].set_ylabel("density (kg/m$^3$)")
    axes[1].set_ylabel("velocity u (m/s)")
    axes[1].set_xlabel("x (m)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        if args.xlim:
            ax.set_xlim(*args.xlim)
    axes[0].legend(fontsize=8, loc="best")
    return fig


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", metavar="RUN", help="run folder (its final.csv is read) or a samples CSV")
    ap.add_argument("--velocity", choices=["speed", "u", "v"], default="speed",
                    help="second panel: velocity magnitude (default) or one component")
    ap.add_argument("--mesh-domains", nargs="+", metavar="NAME", default=None,
                    help="domains drawn as FV cells; default: summary.json's fv domains, else names fv*/mesh*")
    ap.add_argument("--xlim", nargs=2, type=float, metavar=("XMIN", "XMAX"))
    ap.add_argument("--ylim", nargs=2, type=float, metavar=("YMIN", "YMAX"))
    ap.add_argument("--cmap", default="viridis")
    ap.add_argument("--size", type=float, default=6.0, help="marker size of the particles (points^2)")
    ap.add_argument("--title", default=None)
    ap.add_argument("--width", type=float, default=8.0, help="figure width (inches)")
    ap.add_argument("--height", type=float, default=None, help="figure height (inches; default: from the aspect)")
    ap.add_argument("--output", "-o", default="fields.png", help="PNG file written")
    ap.add_argument("--dpi", type=int, default=150)
    args = ap.parse_args(argv)

    path = os.path.join(args.run, "final.csv") if os.path.isdir(args.run) else args.run
    if not os.path.isfile(path):
        sys.exit(f"{args.run}: no such run folder or CSV file ({path})")
    dim, data = read_samples(path)
    if not data or not any(c.get("rho") for c in data.values()):
        sys.exit(f"{path}: no samples")
    if dim == 3:
        sys.exit(f"{path}: a 3D run; plot_fields.py draws 1D and 2D runs only "
                 "(write VTK files with [output] vtk = true and open snapshots.pvd in ParaView)")
    if dim == 1 and args.velocity == "v":
        sys.exit(f"{path}: a 1D run has no velocity component v")
    meshes = mesh_domains(path, args.mesh_domains)
    fig = plot_2d(args, data, meshes) if dim == 2 else plot_1d(args, data, meshes)
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    fig.savefig(args.output, dpi=args.dpi)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
