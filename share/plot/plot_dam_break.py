#!/usr/bin/python3
"""Surge front of the 2D dam break, Z = x/a against T = t sqrt(2g/a): Pelton runs, optional
PySPH runs and the experiments (Martin & Moyce 1952, Koshizuka & Oka 1996), with the mean
absolute error in Z of each run to each experiment.

Each RUN is a Pelton probes.csv (columns t, then one per probe) or a run folder holding one,
optionally followed by =LABEL; its front probe column (--front, default `front`) holds the
largest x of the fluid in metres, turned into Z = (x - x0)/a with the left wall at --x0
(default 0, Pelton's dam-break scene; one value for every run), the column width --a
(default 0.146 m) and T = t sqrt(2 g/a) with --g (default 9.81 m/s^2). --pysph
adds CSVs with columns T and Z (share/studies/dam_break_pysph.py writes them), drawn as
dashed lines. The experiments (share/data/dam_break_front.csv, columns source, T, Z) are
markers; --shift SOURCE=DT moves one of them by DT in T (the time origin of Martin & Moyce
is uncertain, see share/data/README.md).

For each run and experiment it prints the mean absolute error |Z_run - Z_exp| over the
experimental points with T inside the run's T range and Z at most --tank (the tank length
over a, default 4: points past the far wall are left out), the run linearly interpolated
in T (the runs' point sets differ when their T ranges do: the count is printed).

    /usr/bin/python3 share/plot/plot_dam_break.py out/dam_break/probes.csv=Pelton \
        --pysph dam_break_pysph/pysph_front_a40.csv="PySPH a/dx = 40" \
        --title "Dam break, a/dx = 40" --out dam_break_front.png

Run it with Debian's /usr/bin/python3 (python3-matplotlib); another python3 on PATH may
lack matplotlib.
"""
import argparse
import bisect
import csv
import math
import os
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
DATA = HERE.parent / "data" / "dam_break_front.csv"
SOURCE_LABELS = {"martin_moyce_1952": "Martin & Moyce (1952), $n^2$ = 2",
                 "koshizuka_oka_1996": "Koshizuka & Oka (1996)"}
SOURCE_MARKERS = {"martin_moyce_1952": "s", "koshizuka_oka_1996": "o"}


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return float("nan")


def read_columns(path, needed):
    """Returns {column: [floats]} of a CSV file, exiting with a clear message if a column
    of `needed` is missing."""
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None:
            sys.exit(f"{path}: empty file (no header)")
        names = [n.strip() for n in reader.fieldnames]
        missing = [c for c in needed if c not in names]
        if missing:
            sys.exit(f"{path}: no column {', '.join(repr(c) for c in missing)} "
                     f"(columns: {', '.join(names)})")
        out = {c: [] for c in names}
        for row in reader:
            for key, val in row.items():
                if key is None:
                    continue
                key = key.strip()
                out[key].append(val.strip() if isinstance(val, str) else val)
    return out


def split_spec(spec):
    """PATH[=LABEL] -> (path, label or None); a path that exists is never split."""
    if "=" in spec and not os.path.exists(spec):
        path, label = spec.split("=", 1)
        return path, label
    return spec, None


def read_pelton(spec, front, x0, a, g):
    path, label = split_spec(spec)
    csv_path = os.path.join(path, "probes.csv") if os.path.isdir(path) else path
    if not os.path.isfile(csv_path):
        sys.exit(f"{spec}: no such probes.csv or run folder ({csv_path})")
    cols = read_columns(csv_path, ["t", front])
    factor = math.sqrt(2.0 * g / a)
    pts = [(number(t) * factor, (number(x) - x0) / a) for t, x in zip(cols["t"], cols[front])]
    pts = [(T, Z) for T, Z in pts if math.isfinite(T) and math.isfinite(Z)]
    if not pts:
        sys.exit(f"{csv_path}: no row with a finite t and {front}")
    if label is None:
        parent = os.path.basename(os.path.dirname(os.path.abspath(csv_path)))
        label = parent or os.path.basename(csv_path)
    return label, sorted(pts)


def read_pysph(spec):
    path, label = split_spec(spec)
    if not os.path.isfile(path):
        sys.exit(f"{spec}: no such PySPH CSV ({path})")
    cols = read_columns(path, ["T", "Z"])
    pts = [(number(T), number(Z)) for T, Z in zip(cols["T"], cols["Z"])]
    pts = [(T, Z) for T, Z in pts if math.isfinite(T) and math.isfinite(Z)]
    if not pts:
        sys.exit(f"{path}: no row with a finite T and Z")
    return label or os.path.splitext(os.path.basename(path))[0], sorted(pts)


def read_experiments(path, shifts):
    if not os.path.isfile(path):
        sys.exit(f"{path}: no such experimental data file (give --data)")
    cols = read_columns(path, ["source", "T", "Z"])
    sets = {}
    for s, T, Z in zip(cols["source"], cols["T"], cols["Z"]):
        T, Z = number(T), number(Z)
        if math.isfinite(T) and math.isfinite(Z):
            sets.setdefault(s, []).append((T + shifts.get(s, 0.0), Z))
    unknown = [s for s in shifts if s not in sets]
    if unknown:
        sys.exit(f"--shift: no source {', '.join(unknown)} in {path} (sources: {', '.join(sets)})")
    return sets


def interpolate(pts, T):
    ts = [p[0] for p in pts]
    i = bisect.bisect_left(ts, T)
    if i < len(ts) and ts[i] == T:
        return pts[i][1]
    if i == 0 or i == len(ts):
        return None
    (t0, z0), (t1, z1) = pts[i - 1], pts[i]
    return z0 + (T - t0) / (t1 - t0) * (z1 - z0)


def mean_abs_error(run, exp, tank):
    lo, hi = run[0][0], run[-1][0]
    errs = []
    for T, Z in exp:
        if lo <= T <= hi and Z <= tank:
            z = interpolate(run, T)
            if z is not None:
                errs.append(abs(z - Z))
    return (sum(errs) / len(errs), len(errs)) if errs else (float("nan"), 0)


def parse_shifts(items):
    shifts = {}
    for item in items or []:
        if "=" not in item:
            sys.exit(f"--shift {item}: expected SOURCE=DT")
        s, dt = item.split("=", 1)
        try:
            shifts[s] = float(dt)
        except ValueError:
            sys.exit(f"--shift {item}: DT is not a number")
    return shifts


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="*", metavar="RUN[=LABEL]",
                    help="Pelton probes.csv or run folder, optionally =LABEL")
    ap.add_argument("--pysph", action="append", default=[], metavar="CSV[=LABEL]",
                    help="PySPH front CSV (columns T, Z), optionally =LABEL; repeatable")
    ap.add_argument("--data", default=str(DATA), help=f"experimental data (default {DATA})")
    ap.add_argument("--front", default="front", help="front probe column of probes.csv (default front)")
    ap.add_argument("--x0", type=float, default=0.0, help="left wall x in the Pelton scene (m, default 0)")
    ap.add_argument("--a", type=float, default=0.146, help="column width a (m, default 0.146)")
    ap.add_argument("--g", type=float, default=9.81, help="gravity (m/s^2, default 9.81)")
    ap.add_argument("--tank", type=float, default=4.0,
                    help="tank length over a (default 4): experimental points past it are not scored")
    ap.add_argument("--shift", action="append", metavar="SOURCE=DT",
                    help="shift an experimental data set by DT in T (e.g. martin_moyce_1952=-0.3)")
    ap.add_argument("--xlim", nargs=2, type=float, metavar=("TMIN", "TMAX"), help="T range shown")
    ap.add_argument("--ylim", nargs=2, type=float, metavar=("ZMIN", "ZMAX"), help="Z range shown")
    ap.add_argument("--title", default=None, help="figure title")
    ap.add_argument("--out", "--output", "-o", dest="out", default="dam_break_front.png",
                    help="PNG file written (default dam_break_front.png)")
    ap.add_argument("--dpi", type=int, default=150)
    args = ap.parse_intermixed_args(argv)  # runs may come before and after options
    if args.a <= 0 or args.g <= 0:
        sys.exit("--a and --g must be positive")

    shifts = parse_shifts(args.shift)
    exps = read_experiments(args.data, shifts)
    runs = [read_pelton(s, args.front, args.x0, args.a, args.g) + ("pelton",) for s in args.runs]
    runs += [read_pysph(s) + ("pysph",) for s in args.pysph]
    if not runs:
        print("no run given: plotting the experimental data only", file=sys.stderr)

    fig, ax = plt.subplots(figsize=(7.0, 5.0))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (label, pts, kind) in enumerate(runs):
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "--" if kind == "pysph" else "-",
                color=colours[i % len(colours)], lw=1.4, label=label)
    tmax = max([pts[-1][0] for _, pts, _ in runs], default=3.5)
    for s, pts in exps.items():
        name = SOURCE_LABELS.get(s, s)
        if s in shifts:
            name += f", T {shifts[s]:+g}"
        ax.plot([p[0] for p in pts], [p[1] for p in pts], SOURCE_MARKERS.get(s, "^"),
                color="k", mfc="none" if s == "koshizuka_oka_1996" else "k", ms=6, label=name,
                zorder=5)
    ax.set_xlim(*(args.xlim or (0.0, max(tmax, 0.5) * 1.02)))
    ax.set_ylim(*(args.ylim or (0.8, args.tank + 0.3)))
    ax.axhline(args.tank, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel(r"$T = t\,\sqrt{2g/a}$")
    ax.set_ylabel(r"$Z = x/a$")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    if args.title:
        ax.set_title(args.title)
    fig.tight_layout()
    fig.savefig(args.out, dpi=args.dpi)

    if runs:
        print(f"mean |Z_run - Z_exp| over the experimental points inside each run's T range "
              f"(Z <= {args.tank:g}):")
        for label, pts, _ in runs:
            for s, exp in exps.items():
                mae, n = mean_abs_error(pts, exp, args.tank)
                shifted = f" (T {shifts[s]:+g})" if s in shifts else ""
                value = f"{mae:.3f}" if n else "  -  "
                print(f"  {label}: {s}{shifted}: MAE = {value} over {n} points, "
                      f"run T = {pts[0][0]:.3f}..{pts[-1][0]:.3f}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
