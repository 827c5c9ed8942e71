#!/usr/bin/python3
"""PySPH's own 2D dam break (pysph.examples.dam_break_2d, Debian python3-pysph) as an
outside reference for Pelton's dam-break case: surge front Z = x/a against T = t sqrt(2g/a).

Runs the example through PySPH's Application API, in a child process, on one core
(--no-openmp, and OMP_NUM_THREADS=1 in the environment) with spacing dx = a / (a/dx),
records the surge front after every time step (a post-step callback; the example's own
dumps are too sparse), and writes to --out DIR

* pysph_front_a<N>.csv: columns T, Z (largest x of the fluid particles over a, the
  definition of the example's own post_process and of Pelton's `front` probe), then
  Z_no_isolated (the same with isolated fluid particles, fewer than 2 other fluid
  particles within 2 dx, left out), t (s), x_front (m), step, vmax (largest fluid speed,
  m/s); one row at the first step past each multiple of --dT in T, and the last step;
  written as the run goes, so that a crash keeps the front up to it;
* pysph_front_a<N>.json: status (ok or failed, with the failure), wall and CPU times
  (setup = building and compiling, or loading, the generated Cython code; solve = time
  stepping only; total; the whole child process), whether the setup compiled, the load
  average, particle counts, steps, dx, h, c0, scheme, PySPH version, Z at T = 1, 2, 3
  (linear interpolation between steps) and the settings;
* pysph_output_a<N>/: PySPH's own output folder (its log, dumps at t = 0, at the end and at
  the example's output_at_times within the run, 0.4 and 0.6 s, and one
  every --pfreq steps if given).

(N is a/dx; other schemes add _<scheme>, --as-shipped adds _shipped.)

    /usr/bin/python3 share/studies/dam_break_pysph.py [--a-over-dx 40|80|160] \
        [--out DIR] [--tf 3] [--dT 0.01] [--scheme wcsph] [--pfreq N] [--as-shipped]

It exits non-zero with a message if PySPH is missing or if its run fails.

Geometry (the example's, in metres; a = fluid_column_width = 1 m): column a x 2a, tank 4a
long with side walls 4a high and no lid, g = 9.81 m/s^2, 4 layers of wall particles (the
innermost at x = 0, y = 0 and x = 4a), fluid particles on the grid from x = dx to a + dx
and y = dx to 2a + dx, i.e. (a/dx + 1) x (2a/dx + 1) particles of area dx^2: the column
is a + dx wide and 2a + dx high once the wall face is put half a spacing off the wall
particles. The fluid starts at rest with rho = rho0 and p = 0 everywhere (not
hydrostatic). Z is measured from x = 0 as the example does (so Z = 1 + dx/a at T = 0).
The flow is inviscid (nu = 0) and c0 = 10 sqrt(2 g 2a), so T and Z do not depend on the
scale: a = 1 m matches Pelton's a = 0.146 m by Froude similarity (c0 = 62.6 m/s here is
23.9 m/s at a = 0.146 m). Scheme: the example's default, WCSPH (Tait EOS, gamma 7, rho0
1000, artificial viscosity alpha 0.1, beta 0, Hughes-Graham wall correction, continuity
density, XSPH, h updated as per Ferrari), Wendland quintic kernel with h = 1.3 dx, PEC
integrator, adaptive time step (CFL 0.3, first step 0.125 h / c0, damped over 50 steps).

The shipped example gives its particles the module-level h = 1.3 * 0.03 and m = 0.03^2 *
1000 whatever --dx is (create_particles uses the globals h and m, not self.h and
self.dx), so at any other dx the particles are too heavy and h/dx is not 1.3 (and with h
updated as per Ferrari, h = 1.3 (m/rho)^(1/2) stays 0.039). By default this script sets
those two globals to 1.3 dx and dx^2 * 1000 before the particles are made; --as-shipped
leaves them as shipped (at dx = 0.025 that run goes unstable near T = 1.5 and crashes).

Measured with PySPH 1.0b1 (Debian 12): the default wcsph runs to T = 3 at a/dx = 40 (the
front reaches the right wall at T ~ 2.95), but at a/dx = 80 and 160 a few fluid particles
near the free surface along the left wall (x ~ 0.07 a, y ~ 1.2-1.3 a) reach 20-90 m/s
(the flow's own speeds are below 8 m/s) and the run ends in a segmentation fault of
PySPH's linked-list neighbour search, at T = 2.46 and 1.36; the fronts up to there agree
with a/dx = 40 to 0.02 in Z.

Needs Debian's /usr/bin/python3 with python3-pysph (and a C compiler: PySPH compiles its
generated code on the first run of a configuration, into ~/.pysph/source, about 10 s).
The solve time never includes the compilation; run twice to see a setup without it.
"""
import argparse
import csv
import json
import math
import os
import pathlib
import subprocess
import sys
import time

OMP_THREADS = "1"
os.environ["OMP_NUM_THREADS"] = OMP_THREADS  # before numpy/pysph load their runtimes

G = 9.81
T_REPORT = (1.0, 2.0, 3.0)


def load_pysph():
    try:
        import pysph
        import numpy as np
        from pysph.examples import dam_break_2d as db
    except ImportError as exc:
        sys.exit(f"dam_break_pysph.py: PySPH is missing ({exc}); install Debian's python3-pysph "
                 "(apt-get install python3-pysph) and run this with /usr/bin/python3")
    return np, pysph, db


def interp(ts, zs, t):
    """Linear interpolation of zs(ts) at t, or None outside [ts[0], ts[-1]]."""
    if not ts or t < ts[0] or t > ts[-1] + 1e-3:
        return None
    if t >= ts[-1]:  # the last step stops within round-off (below 1e-3 in T) of the end
        return zs[-1]
    lo, hi = 0, len(ts) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    if ts[hi] == ts[lo]:
        return zs[lo]
    w = (t - ts[lo]) / (ts[hi] - ts[lo])
    return zs[lo] + w * (zs[hi] - zs[lo])


def parse_args(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--a-over-dx", type=int, default=40, choices=(40, 80, 160),
                    help="column width over particle spacing (default 40)")
    ap.add_argument("--out", default="dam_break_pysph", help="output folder (default ./dam_break_pysph)")
    ap.add_argument("--tf", type=float, default=3.0, help="end time in T = t sqrt(2g/a) units (default 3)")
    ap.add_argument("--dT", type=float, default=0.01, help="T interval of the CSV rows (default 0.01)")
    ap.add_argument("--scheme", default="wcsph", choices=("wcsph", "aha", "edac", "iisph", "gtvf", "sisph"),
                    help="the example's --scheme (default wcsph, the example's default)")
    ap.add_argument("--pfreq", type=int, default=None,
                    help="PySPH dump every PFREQ steps into its output folder (default: t = 0, the end "
                         "and the example's own output_at_times 0.4, 0.6 s)")
    ap.add_argument("--as-shipped", action="store_true",
                    help="keep the example's h = 0.039 and m = 0.9 whatever dx is (see above)")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    return ap.parse_args(argv)


def names(args):
    out = pathlib.Path(args.out).resolve()
    tag = f"a{args.a_over_dx}" + ("" if args.scheme == "wcsph" else f"_{args.scheme}") + \
        ("_shipped" if args.as_shipped else "")
    return out, tag, out / f"pysph_front_{tag}.csv", out / f"pysph_front_{tag}.json", \
        out / f"pysph_output_{tag}"


def write_json(path, summary):
    tmp = path.with_suffix(".json.tmp")
    with open(tmp, "w") as f:
        json.dump(summary, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


def worker(args):
    """Runs PySPH in this process; the CSV is written as the run goes (a crash keeps it)."""
    np, pysph, db = load_pysph()

    a = float(db.fluid_column_width)  # the example's own column width (1 m)
    factor = math.sqrt(2.0 * G / a)  # T = t * factor
    dx = a / args.a_over_dx
    hdx = float(db.hdx)
    if not args.as_shipped:
        db.h = hdx * dx
        db.m = dx ** 2 * db.ro
    elif abs(dx - 0.03) > 1e-12:
        print(f"warning: --as-shipped at dx = {dx:g}: particles get h = {db.h:g} and m = {db.m:g} "
              f"(made for dx = 0.03)", file=sys.stderr)
    t_end = args.tf / factor

    out, tag, csv_path, json_path, pysph_dir = names(args)
    out.mkdir(parents=True, exist_ok=True)

    records = []  # (T, Z, Z_no_isolated) at every step, for the interpolation at T = 1, 2, 3
    f_csv = open(csv_path, "w", newline="")
    w_csv = csv.writer(f_csv)
    w_csv.writerow(["T", "Z", "Z_no_isolated", "t", "x_front", "step", "vmax"])
    state = {"next_T": 0.0, "last_row": None}

    def front(x, y):
        order = np.argsort(x)[::-1]
        raw = float(x[order[0]])
        r2 = (2.0 * dx) ** 2
        for i in order[:200]:
            near = np.count_nonzero((x - x[i]) ** 2 + (y - y[i]) ** 2 <= r2) - 1
            if near >= 2:
                return raw, float(x[i])
        return raw, float("nan")

    def record(t, step, fluid, force=False):
        raw, kept = front(fluid.x, fluid.y)
        T = t * factor
        records.append((T, raw / a, kept / a))
        row = [f"{T:.6f}", f"{raw / a:.6f}", f"{kept / a:.6f}", f"{t:.6e}", f"{raw:.6e}", step,
               f"{float(np.sqrt(np.max(fluid.u ** 2 + fluid.v ** 2))):.4g}"]
        if force or T >= state["next_T"] - 1e-12:
            w_csv.writerow(row)
            f_csv.flush()
            state["last_row"] = None
            while state["next_T"] <= T + 1e-12:
                state["next_T"] += args.dT
        else:
            state["last_row"] = row

    class Run(db.DamBreak2D):
        def post_step(self, solver):
            fluid = next(pa for pa in self.particles if pa.name == "fluid")
            record(float(solver.t), int(solver.count), fluid)

    pysph_argv = ["--dx", repr(dx), "--no-openmp", "--tf", repr(t_end), "-d", str(pysph_dir),
                  "--pfreq", str(args.pfreq or 100000000), "-q", "--scheme", args.scheme]
    app = Run(fname="dam_break_2d")
    load0 = os.getloadavg()[0]
    t0, c0 = time.perf_counter(), time.process_time()
    app.setup(pysph_argv)
    fluid = next(pa for pa in app.particles if pa.name == "fluid")
    boundary = next(pa for pa in app.particles if pa.name == "boundary")
    record(0.0, 0, fluid, force=True)
    t1, c1 = time.perf_counter(), time.process_time()

    summary = {
        "status": "running",
        "pysph_version": pysph.__version__,
        "example": "pysph.examples.dam_break_2d (python3-pysph, Debian)",
        "scheme": args.scheme,
        "scheme_details": ("wcsph (the example's default): Tait EOS gamma 7, rho0 1000, alpha 0.1, "
                           "beta 0, Hughes-Graham wall correction, continuity density, XSPH, h "
                           "updated as per Ferrari; WendlandQuintic kernel; PECIntegrator, adaptive "
                           "time step, n_damp 50" if args.scheme == "wcsph" else
                           "see pysph/examples/dam_break_2d.py (configure_scheme, create_scheme)"),
        "openmp": False, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"),
        "as_shipped": args.as_shipped,
        "a_m": a, "a_over_dx": args.a_over_dx, "dx_m": dx, "hdx": hdx,
        "h_fluid_initial_m": float(fluid.h[0]), "h_over_dx": float(fluid.h[0]) / dx,
        "m_fluid_kg": float(fluid.m[0]), "c0_m_per_s": float(app.co), "g": G,
        "geometry": {"column_width": a, "column_height": float(db.fluid_column_height),
                     "tank_length": float(db.container_width),
                     "tank_wall_height": float(db.container_height), "lid": False,
                     "wall_layers": 4, "innermost_wall_particles": "x = 0, y = 0 and x = 4a",
                     "fluid_particles": "x = dx .. a + dx, y = dx .. 2a + dx",
                     "initial_state": "rho = rho0, p = 0, at rest (not hydrostatic)"},
        "n_fluid": int(fluid.get_number_of_particles()),
        "n_boundary": int(boundary.get_number_of_particles()),
        "T_end_requested": args.tf,
        "wall_setup_s": t1 - t0, "cpu_setup_s": c1 - c0,
        "loadavg_1min_start": load0,
        "front": "Z = max x of the fluid particles / a, x from the innermost wall particles "
                 "(x = 0); Z_no_isolated leaves out fluid particles with fewer than 2 other "
                 "fluid particles within 2 dx",
        "csv": str(csv_path), "pysph_output": str(pysph_dir),
    }
    write_json(json_path, summary)

    app.solve()
    t2, c2 = time.perf_counter(), time.process_time()
    solver = app.solver
    if state["last_row"] is not None:
        w_csv.writerow(state["last_row"])
    f_csv.close()

    compiled = None  # did this run's setup compile the generated code (PySPH's log says)?
    log_path = pysph_dir / "dam_break_2d.log"
    if log_path.is_file():
        text = log_path.read_text(errors="replace")
        if "Compiling code at" in text:
            compiled = True
        elif "Precompiled code from" in text:
            compiled = False

    ts = [r[0] for r in records]
    summary.update({
        "status": "ok",
        "steps": int(solver.count), "t_end_s": float(solver.t), "T_end": float(solver.t) * factor,
        "wall_solve_s": t2 - t1, "wall_total_s": t2 - t0, "setup_compiled_code": compiled,
        "cpu_solve_s": c2 - c1, "cpu_total_s": c2 - c0,
        "loadavg_1min_end": os.getloadavg()[0], "cpus": os.cpu_count(),
        "Z_at_T": {f"{T:g}": interp(ts, [r[1] for r in records], T) for T in T_REPORT},
        "Z_no_isolated_at_T": {f"{T:g}": interp(ts, [r[2] for r in records], T) for T in T_REPORT},
    })
    write_json(json_path, summary)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    args = parse_args(argv)
    if args.worker:
        worker(args)
        return
    load_pysph()  # a clear message now if PySPH is missing
    out, tag, csv_path, json_path, _ = names(args)
    for p in (csv_path, json_path):
        if p.exists():
            p.unlink()
    # PySPH runs in a child process: a crash of PySPH (it can end in a segmentation fault
    # of its neighbour search when a particle runs away) still leaves a clear message, the
    # front up to the crash in the CSV and the JSON marked failed.
    env = dict(os.environ, OMP_NUM_THREADS=OMP_THREADS)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, os.path.abspath(__file__)] + argv + ["--worker"], env=env)
    wall = time.perf_counter() - t0
    if not json_path.is_file():
        sys.exit(f"dam_break_pysph.py: PySPH failed before the time stepping (exit {r.returncode})")
    with open(json_path) as f:
        summary = json.load(f)
    summary["wall_process_s"] = wall
    summary["command"] = " ".join([sys.executable, os.path.abspath(__file__)] + argv)
    last = None
    if csv_path.is_file():
        with open(csv_path, newline="") as f:
            rows = list(csv.DictReader(f))
        last = rows[-1] if rows else None
    if r.returncode != 0 or summary.get("status") != "ok":
        how = f"signal {-r.returncode}" if r.returncode < 0 else f"exit {r.returncode}"
        summary["status"] = "failed"
        summary["failure"] = f"PySPH process ended with {how} during the time stepping" + (
            f"; last front row T = {last['T']}, Z = {last['Z']}, step {last['step']}, "
            f"max fluid speed {last['vmax']} m/s" if last else "")
        summary["wall_until_failure_s"] = wall
        write_json(json_path, summary)
        sys.exit(f"dam_break_pysph.py: {summary['failure']}; the front up to there is in "
                 f"{csv_path}, the settings in {json_path}")
    write_json(json_path, summary)

    print(f"PySPH {summary['pysph_version']} dam_break_2d ({summary['scheme']}), "
          f"a/dx = {args.a_over_dx}, dx = {summary['dx_m']:g} m, h/dx = {summary['h_over_dx']:.3f}, "
          f"{summary['n_fluid']} fluid + {summary['n_boundary']} wall particles, "
          f"{summary['steps']} steps to T = {summary['T_end']:.3f}")
    how = {True: "compiled the generated code", False: "generated code already compiled",
           None: "compilation not known"}[summary["setup_compiled_code"]]
    print(f"wall time: setup {summary['wall_setup_s']:.1f} s ({how}), solve "
          f"{summary['wall_solve_s']:.1f} s, total {summary['wall_total_s']:.1f} s, whole process "
          f"{wall:.1f} s (one core; CPU time of the solve {summary['cpu_solve_s']:.1f} s, "
          f"load average {summary['loadavg_1min_start']:.1f} -> {summary['loadavg_1min_end']:.1f} "
          f"on {summary['cpus']} CPUs)")
    for T in T_REPORT:
        z, k = summary["Z_at_T"][f"{T:g}"], summary["Z_no_isolated_at_T"][f"{T:g}"]
        if z is not None:
            print(f"T = {T:g}: Z = {z:.3f} (no isolated particles: {k:.3f})")
    print(f"wrote {csv_path} and {json_path}")


if __name__ == "__main__":
    main()
