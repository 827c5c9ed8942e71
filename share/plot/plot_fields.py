#!/usr/bin/python3
"""Density and velocity fields of one 2D Pelton run, from its final.csv (or any samples
CSV Pelton writes: profile_NNNN.csv, failed_state.csv).

Two panels (--fields): the density, and the velocity magnitude (--velocity speed, the
default) or one component (--velocity u / v), one above the other for a wide view and side
by side for a squarer one (--layout). Particles are coloured dots of 1.5 particle spacings
(covered ones, weight 0, hollow); FV cells are drawn as a pcolormesh of their cells (the
cell centres must form a Cartesian grid), and each FV block is outlined with a rectangle.
Which domains are meshes: --mesh-domains, else summary.json beside the CSV (method "fv"),
else names starting with fv or mesh.

    /usr/bin/python3 share/plot/plot_fields.py out/channel --title "t = 20 us" --output fields.png
    /usr/bin/python3 share/plot/plot_fields.py results/shock_tube_2d_coupled --xlim 0.4 0.6 --output tube2d.png

Without --title, the title is the run folder's name and summary.json's end_time.

The lattice of `pelton reference` (2D, no domain column) is drawn as cells too, so the exact
field can be drawn as the run is. A 1D run gives line plots of the density and of u (as
share/plot/plot_profiles.py does for several runs); a 3D run is refused (open its VTK files
in ParaView, docs/output.md).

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


def view_spans(args, data):
    """(x span, y span) of what is drawn: --xlim/--ylim where given, else the data's extent."""
    xs = [x for c in data.values() for x in c["x"]]
    ys = [y for c in data.values() for y in c["y"]]
    xspan = (args.xlim[1] - args.xlim[0]) if args.xlim else (max(xs) - min(xs))
    yspan = (args.ylim[1] - args.ylim[0]) if args.ylim else (max(ys) - min(ys))
    return abs(xspan) or 1.0, abs(yspan) or 1.0


def plot_2d(args, data, meshes):
    vlabel = "speed |v| (m/s)" if args.velocity == "speed" else f"velocity {args.velocity} (m/s)"
    named = {"rho": ("rho", "density (kg/m$^3$)"), "velocity": ("velocity", vlabel)}
    fields = [named[f] for f in args.fields]
    xspan, yspan = view_spans(args, data)
    layout = args.layout
    if layout == "auto":  # a wide strip: panels one above the other; a squarer view: side by side
        layout = "columns" if len(fields) > 1 and yspan / xspan > 0.4 else "rows"
    height = args.height
    if layout == "columns":
        panel_w = max(args.width / len(fields) - 1.2, 1.0)  # room for each colour bar
        if height is None:
            height = min(max(panel_w * yspan / xspan, 1.3), 6.0) + 1.0
        fig, axes = plt.subplots(1, len(fields), figsize=(args.width, height), squeeze=False)
        panels = list(axes[0, :])
    else:
        if height is None:  # panels as wide as the figure, as high as the view's aspect asks
            height = len(fields) * min(max(0.75 * args.width * yspan / xspan, 1.3), 5.0) + 1.0
        fig, axes = plt.subplots(len(fields), 1, figsize=(args.width, height), squeeze=False)
        panels = list(axes[:, 0])
    scatters = []  # (axes, particle scatter, spacing in m): sized to the spacing once laid out
    for ax, (key, label) in zip(panels, fields):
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
            if not name and "weight" not in cols:  # no domain, no weight: `pelton reference`'s lattice
                g = cell_grid(cols, vals)
                if g is not None:
                    mappable = ax.pcolormesh(g[0], g[1], g[2], norm=norm, cmap=args.cmap, shading="flat", zorder=1)
                    continue
            if is_mesh(name, meshes):
                g = cell_grid(cols, vals)
                if g is None:  # not a Cartesian block: its cells as squares
                    mappable = ax.scatter(cols["x"], cols["y"], c=vals, norm=norm, cmap=args.cmap, s=args.size or 6.0,
                                          marker="s", zorder=2)
                else:
                    fx, fy, grid = g
                    mappable = ax.pcolormesh(fx, fy, grid, norm=norm, cmap=args.cmap, shading="flat", zorder=2)
                    ax.add_patch(Rectangle((fx[0], fy[0]), fx[-1] - fx[0], fy[-1] - fy[0], fill=False,
                                           edgecolor="k", lw=1.0, zorder=3))
                    ax.annotate(name, (fx[0], fy[-1]), fontsize=7, va="bottom", zorder=3,
                                bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none", alpha=0.7))
                continue
            w = cols.get("weight", [1.0] * len(vals))
            live = [i for i in range(len(vals)) if w[i] > 0]
            dead = [i for i in range(len(vals)) if not w[i] > 0]
            mappable = ax.scatter([cols["x"][i] for i in live], [cols["y"][i] for i in live],
                                  c=[vals[i] for i in live], norm=norm, cmap=args.cmap, s=args.size or 6.0, lw=0,
                                  zorder=1)
            spacing = particle_spacing(w) if "weight" in cols else None
            if args.size is None and spacing:
                scatters.append((ax, mappable, spacing))
            if dead:
                ax.scatter([cols["x"][i] for i in dead], [cols["y"][i] for i in dead], s=args.size or 6.0,
                           facecolors="none", edgecolors="0.5", lw=0.5, zorder=1)
        fig.colorbar(mappable, ax=ax, label=label, shrink=0.9)
        ax.set_aspect("equal")
        if layout == "columns" or ax is panels[-1]:
            ax.set_xlabel("x (m)")
        if layout == "rows" or ax is panels[0]:
            ax.set_ylabel("y (m)")
        if args.xlim:
            ax.set_xlim(*args.xlim)
        if args.ylim:
            ax.set_ylim(*args.ylim)
    return fig, scatters


def particle_spacing(weights):
    """A particle's spacing (m): the square root of the median positive 2D volume, or None."""
    w = sorted(x for x in weights if x > 0)
    return math.sqrt(w[len(w) // 2]) if w else None


def size_particles(fig, scatters):
    """Gives each particle dot a diameter of 1.5 spacings at the laid-out scale, so that a
    regular lattice of particles reads as a field, without gaps between the dots."""
    if not scatters:
        return
    fig.canvas.draw()
    for ax, sc, spacing in scatters:
        x0, x1 = ax.get_xlim()
        points_per_m = ax.get_window_extent().width * 72.0 / fig.dpi / abs(x1 - x0)
        d = 1.5 * spacing * points_per_m  # > sqrt(2): covers the diagonal gaps of a lattice
        sc.set_sizes([max(d * d, 0.5)])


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


def default_title(csv_path):
    """"RUN, t = T s" from summary.json beside the CSV (the time of final.csv), or None."""
    folder = os.path.dirname(os.path.abspath(csv_path))
    try:
        with open(os.path.join(folder, "summary.json")) as f:
            t = json.load(f)["end_time"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if os.path.basename(csv_path) != "final.csv":
        return os.path.basename(folder)  # a snapshot: its time is in profiles.csv, not summary.json
    return f"{os.path.basename(folder)}, t = {t:g} s"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", metavar="RUN", help="run folder (its final.csv is read) or a samples CSV")
    ap.add_argument("--velocity", choices=["speed", "u", "v"], default="speed",
                    help="second panel: velocity magnitude (default) or one component")
    ap.add_argument("--fields", nargs="+", choices=["rho", "velocity"], default=["rho", "velocity"],
                    help="2D panels drawn, in order (default: rho velocity)")
    ap.add_argument("--layout", choices=["auto", "rows", "columns"], default="auto",
                    help="2D panels one above the other (rows) or side by side (columns); auto: side by side "
                         "when the view (--xlim/--ylim, else the data) is at least 0.4 times as high as wide")
    ap.add_argument("--mesh-domains", nargs="+", metavar="NAME", default=None,
                    help="domains drawn as FV cells; default: summary.json's fv domains, else names fv*/mesh*")
    ap.add_argument("--xlim", nargs=2, type=float, metavar=("XMIN", "XMAX"))
    ap.add_argument("--ylim", nargs=2, type=float, metavar=("YMIN", "YMAX"))
    ap.add_argument("--cmap", default="viridis")
    ap.add_argument("--size", type=float, default=None,
                    help="marker size of the particles (points^2); default: a diameter of 1.5 particle spacings")
    ap.add_argument("--title", default=None,
                    help="figure title; default: the run folder's name and end_time from summary.json, if found")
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
    scatters = []
    if dim == 2:
        fig, scatters = plot_2d(args, data, meshes)
    else:
        fig = plot_1d(args, data, meshes)
    title = args.title if args.title is not None else default_title(path)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    size_particles(fig, scatters)
    fig.savefig(args.output, dpi=args.dpi)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
