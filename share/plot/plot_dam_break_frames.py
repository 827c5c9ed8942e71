#!/usr/bin/python3
"""Frames of a 2D dam-break run: the particles coloured by speed |v| at a few times
T = t sqrt(2 g / a), side by side, the tank outlined (the README's picture).

RUN is a Pelton run folder written with run.output_every > 0 (its profiles.csv index and
profile_NNNN.csv snapshots, and final.csv); for each --T the snapshot nearest in time is
drawn. --a is the column width (default 0.146 m), --g gravity (9.81 m/s^2). --scene
SCENE.toml draws the obstacles of the scene's domains (`[[domains.NAME.obstacle]]`) in grey.

    build/bin/pelton run share/scenes/dam_break_2d.toml --set domains.water.particles=320 \\
        --set run.output_every=0.043142 --output out/dam_break_80
    /usr/bin/python3 share/plot/plot_dam_break_frames.py out/dam_break_80 --T 0.5 1.5 2.5 3.5 \\
        --out docs/images/dam_break_frames.png

Run it with Debian's /usr/bin/python3 (python3-matplotlib).
"""
import argparse
import csv
import math
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_index(run):
    """(t, file) of every snapshot of the run, final.csv included (its t from summary.json)."""
    index = run / "profiles.csv"
    if not index.is_file():
        sys.exit(f"{run}: no profiles.csv: run the scene with run.output_every > 0")
    out = []
    with open(index, newline="") as f:
        for row in csv.DictReader(f):
            out.append((float(row["t"]), run / row["file"]))
    summary = run / "summary.json"
    if (run / "final.csv").is_file() and summary.is_file():
        import json

        out.append((float(json.loads(summary.read_text())["end_time"]), run / "final.csv"))
    if not out:
        sys.exit(f"{index}: no snapshot listed")
    return out


def read_particles(path):
    x, y, speed = [], [], []
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        for need in ("x", "y", "u", "v"):
            if need not in (reader.fieldnames or []):
                sys.exit(f"{path}: no column {need} (a 2D samples CSV has x,y,rho,u,v,p,domain,weight)")
        for row in reader:
            x.append(float(row["x"]))
            y.append(float(row["y"]))
            speed.append(math.hypot(float(row["u"]), float(row["v"])))
    return x, y, speed


def read_obstacles(scene):
    """The obstacles of every domain of a scene file: ("block", lower, upper) or
    ("cylinder", center, radius)."""
    import tomllib

    try:
        with open(scene, "rb") as f:
            doc = tomllib.load(f)
    except (OSError, tomllib.TOMLDecodeError) as e:
        sys.exit(f"{scene}: {e}")
    out = []
    for name, dom in doc.get("domains", {}).items():
        for k, o in enumerate(dom.get("obstacle", [])):
            shape = o.get("shape")
            if shape == "block" and "lower" in o and "upper" in o:
                out.append(("block", o["lower"], o["upper"]))
            elif shape == "cylinder" and "center" in o and "radius" in o:
                out.append(("cylinder", o["center"], o["radius"]))
            else:
                sys.exit(f"{scene}: domains.{name}.obstacle[{k}]: a block needs lower/upper, a cylinder center/radius")
    return out


def draw_obstacles(ax, obstacles):
    from matplotlib.patches import Circle, Rectangle

    for shape, a, b in obstacles:
        if shape == "block":
            ax.add_patch(Rectangle((a[0], a[1]), b[0] - a[0], b[1] - a[1], color="0.55", lw=0))
        else:
            ax.add_patch(Circle((a[0], a[1]), b, color="0.55", lw=0))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="run folder with profiles.csv")
    ap.add_argument("--T", type=float, nargs="+", default=[0.5, 1.5, 2.5, 3.5], help="times T to draw (the nearest snapshot each)")
    ap.add_argument("--a", type=float, default=0.146, help="column width (m)")
    ap.add_argument("--g", type=float, default=9.81, help="gravity (m/s^2)")
    ap.add_argument("--tank", type=float, nargs=2, default=[4.0, 3.0], help="tank length and height over a")
    ap.add_argument("--out", "--output", "-o", dest="out", default="dam_break_frames.png", help="PNG written")
    ap.add_argument("--dpi", type=int, default=150)
    ap.add_argument("--scene", help="the run's scene file: its obstacles are drawn")
    args = ap.parse_args()
    run = pathlib.Path(args.run)
    if not run.is_dir():
        sys.exit(f"{run}: not a run folder")
    obstacles = read_obstacles(args.scene) if args.scene else []
    snaps = read_index(run)
    k = math.sqrt(2.0 * args.g / args.a)
    frames = []
    for T in args.T:
        t, path = min(snaps, key=lambda s: abs(s[0] * k - T))
        frames.append((t * k, read_particles(path)))
    vmax = max(max(s) for _, (_, _, s) in frames) or 1.0
    L, H = args.tank[0] * args.a, args.tank[1] * args.a
    fig, axes = plt.subplots(1, len(frames), figsize=(3.2 * len(frames), 2.9), squeeze=False)
    sc = None
    for ax, (T, (x, y, s)) in zip(axes[0], frames):
        sc = ax.scatter(x, y, c=s, s=1.2, cmap="viridis", vmin=0.0, vmax=vmax, linewidths=0)
        ax.plot([0, L, L, 0, 0], [0, 0, H, H, 0], color="0.3", lw=0.8)
        draw_obstacles(ax, obstacles)
        ax.set_xlim(-0.02 * L, 1.02 * L)
        ax.set_ylim(-0.02 * H, 1.02 * H)
        ax.set_aspect("equal")
        ax.set_title(f"T = {T:.2f}", fontsize=9)
        ax.axis("off")
    cb = fig.colorbar(sc, ax=axes[0].tolist(), fraction=0.02, pad=0.01)
    cb.set_label("|v| (m/s)")
    fig.savefig(args.out, dpi=args.dpi, bbox_inches="tight")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
