#!/usr/bin/env python3
"""2D validation of docs/studies.md ("2D validation: Taylor-Green and acoustic pulse").

Runs the built `pelton` on

* the Taylor-Green vortex (share/scenes/taylor_green_2d.toml SPH-ALE alone,
  taylor_green_2d_fv.toml FV alone, taylor_green_2d_coupled.toml coupled) at three
  resolutions to t = L/U = 1 s (`--set run.end_time=1.0`; the shipped scenes stop at 0.25 s),
  and prints the kinetic-energy change KE(t)/KE(0) - 1, L1(u) (summary.json errors.u.L1),
  L1(|v - v_ref|) (errors.velocity.L1), the observed orders and the wall times;
* the acoustic pulse (share/scenes/acoustic_pulse_2d.toml, coupled, and
  acoustic_pulse_2d_sph.toml, the same particles alone), and prints the errors against the
  exact linear-acoustics solution and the reflected wave: max |p_coupled - p_sph| / A over
  the particles left of the block (x < 0.6), at every snapshot and at the end.

KE = sum 0.5 rho |v|^2 weight over the rows of final.csv (every point counted with its
weight: a particle under the FV block has weight 0 or its uncovered part). KE(0) is that
sum after one step to t = 1e-9 s (the initial layout and weights; the change in one such
step is ~1e-9 relative).

Python 3 standard library only.

    python3 share/studies/validation_2d.py --pelton build/bin/pelton [--work DIR]
        [--sizes 25,50,100] [--end-time 1.0] [--transport eulerian] [--variants]
        [--skip-tg] [--skip-pulse] [--snapshot-every 2.0e-5]
"""

import argparse
import csv
import json
import math
import pathlib
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
SCENES = HERE.parent / "scenes"
AMPLITUDE = 1.0e4  # acoustic_pulse_2d.toml initial.amplitude (Pa)
BLOCK_XMIN = 0.6  # acoustic_pulse_2d.toml domains.fv.region.lower[0]


def run(pelton, scene, sets, out):
    cmd = [str(pelton), "run", str(scene), "--output", str(out)]
    for k, v in sets.items():
        cmd += ["--set", f"{k}={v}"]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode not in (0, 3):  # 3: numerical failure, summary.json and final.csv still written
        sys.exit(f"failed ({r.returncode}): {' '.join(cmd)}\n{r.stderr}")
    with open(out / "summary.json") as f:
        summary = json.load(f)
    failure = summary.get("failure", {}).get("message") if r.returncode == 3 else None
    return {"cmd": " ".join(cmd), "wall": wall, "summary": summary, "rows": read_rows(out / "final.csv"),
            "failure": failure}


def read_rows(path):
    with open(path, newline="") as f:
        rows = []
        for r in csv.DictReader(f):
            d = {k: (v if k == "domain" else float(v)) for k, v in r.items()}
            rows.append(d)
        return rows


def kinetic_energy(rows):
    return sum(0.5 * r["rho"] * (r["u"] ** 2 + r["v"] ** 2) * r["weight"] for r in rows)


def order(e_coarse, e_fine, ratio=2.0):
    if e_coarse <= 0 or e_fine <= 0:
        return float("nan")
    return math.log(e_coarse / e_fine) / math.log(ratio)


# Blocks of the diagnosis, faces on particle box faces at 25, 50 and 100 particles: the four
# vortex centres (0.25 and 0.75) just inside the block, or just outside it.
WIDE = {"domains.fv.region": "{ lower = [0.24, 0.24], upper = [0.76, 0.76] }"}
NARROW = {"domains.fv.region": "{ lower = [0.26, 0.26], upper = [0.74, 0.74] }"}
QUADRATIC = {"coupling.interpolator": '{ type = "mls", order = 2 }'}


def taylor_green(pelton, work, sizes, end_time, transport, variants):
    t = {"domains.sph.transport": f'"{transport}"'} if transport else {}
    cases = {
        "SPH-ALE": ("taylor_green_2d.toml", lambda n: {"domains.sph.particles": n, **t}),
        "FV": ("taylor_green_2d_fv.toml", lambda n: {"domains.fv.cells": n}),
        # The block is 0.5 wide: n/2 cells give the particle spacing (25 particles: 13 cells,
        # 0.0385 m against 0.04 m).
        "coupled": ("taylor_green_2d_coupled.toml",
                    lambda n: {"domains.sph.particles": n, "domains.fv.cells": (n + 1) // 2, **t}),
    }
    if variants:
        # The diagnosis of docs/studies.md: the coupled scene with quadratic MLS ghosts, and
        # with blocks [0.24, 0.76]^2 (0.52 n cells) and [0.26, 0.74]^2 (0.48 n cells).
        cases["coupled, quadratic ghosts"] = (
            "taylor_green_2d_coupled.toml",
            lambda n: {"domains.sph.particles": n, "domains.fv.cells": (n + 1) // 2, **QUADRATIC, **t})
        cases["coupled, block 0.24-0.76"] = (
            "taylor_green_2d_coupled.toml",
            lambda n: {"domains.sph.particles": n, "domains.fv.cells": n * 52 // 100, **WIDE, **t})
        cases["coupled, block 0.24-0.76, quadratic"] = (
            "taylor_green_2d_coupled.toml",
            lambda n: {"domains.sph.particles": n, "domains.fv.cells": n * 52 // 100, **WIDE, **QUADRATIC, **t})
        cases["coupled, block 0.26-0.74, quadratic"] = (
            "taylor_green_2d_coupled.toml",
            lambda n: {"domains.sph.particles": n, "domains.fv.cells": n * 48 // 100, **NARROW, **QUADRATIC, **t})
    results = {}
    for method, (scene, sets_of) in cases.items():
        for n in sizes:
            sets = dict(sets_of(n))
            tag = "tg_" + "".join(c for c in method if c.isalnum()) + f"_{n}"
            r0 = run(pelton, SCENES / scene, {**sets, "run.end_time": "1.0e-9"}, work / (tag + "_t0"))
            r = run(pelton, SCENES / scene, {**sets, "run.end_time": end_time}, work / tag)
            ke0, ke = kinetic_energy(r0["rows"]), kinetic_energy(r["rows"])
            e = r["summary"]["errors"]
            results[(method, n)] = {
                "ke_change": ke / ke0 - 1.0,
                "l1u": e["u"]["L1"],
                "l1vel": e["velocity"]["L1"],
                "steps": r["summary"].get("steps"),
                "mass_drift": r["summary"]["conservation"]["mass_drift"],
                "wall": r["wall"],
                "cmd": r["cmd"],
                "failure": r["failure"],
                "t": r["summary"]["end_time"],
            }
            if r["failure"]:
                print(f"  {method:33s} n = {n:4d}: FAILED at t = {r['summary']['end_time']:.4f} s: {r['failure']}")
            print(f"  {method:33s} n = {n:4d}: KE/KE0 - 1 = {ke / ke0 - 1:+.4e}, L1(u) = {e['u']['L1']:.4e}, "
                  f"L1(|v - v_ref|) = {e['velocity']['L1']:.4e}, mass drift {results[(method, n)]['mass_drift']:.2e}, "
                  f"wall {r['wall']:.2f} s", flush=True)
    print(f"\nTaylor-Green at t = {end_time} s\n")
    print("| method | n (along x) | KE(t)/KE(0) - 1 | order | L1(u) (m/s) | order | L1(\\|v - v_ref\\|) | mass drift | wall time (s) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for method in cases:
        prev = None
        for n in sizes:
            x = results[(method, n)]
            if prev is None:
                ok = ou = "-"
            else:
                ok = f"{order(abs(prev['ke_change']), abs(x['ke_change'])):.2f}"
                ou = f"{order(prev['l1u'], x['l1u']):.2f}"
            if x["failure"]:
                print(f"| {method} | {n} | failed at t = {x['t']:.3f} s | | | | | | {x['wall']:.1f} |")
                prev = None
                continue
            print(f"| {method} | {n} | {x['ke_change']:+.3e} | {ok} | {x['l1u']:.4f} | {ou} | {x['l1vel']:.4f} | "
                  f"{x['mass_drift']:.1e} | {x['wall']:.1f} |")
            prev = x
    for method in [m for m in cases if m.startswith("coupled")]:
        print(f"\n{method} / SPH-ALE at the same particle spacing:")
        for n in sizes:
            c, s = results[(method, n)], results[("SPH-ALE", n)]
            if c["failure"] or s["failure"]:
                print(f"  n = {n}: a run failed")
                continue
            print(f"  n = {n}: L1(u) ratio {c['l1u'] / s['l1u']:.3f}, |KE change| ratio "
                  f"{abs(c['ke_change']) / abs(s['ke_change']):.3f}")
    return results


def sph_rows(rows):
    return [r for r in rows if r["domain"] == "sph"]


def reflection(coupled_rows, sph_rows_ref, x_max):
    """max |p_c - p_s| / A over the particles with x < x_max, matched by order (checked)."""
    a, b = sph_rows(coupled_rows), sph_rows(sph_rows_ref)
    if len(a) != len(b):
        sys.exit(f"particle counts differ: {len(a)} coupled, {len(b)} SPH-ALE alone")
    worst, dx_max = 0.0, 0.0
    for ra, rb in zip(a, b):
        dx_max = max(dx_max, abs(ra["x"] - rb["x"]), abs(ra["y"] - rb["y"]))
        if ra["x"] < x_max and rb["x"] < x_max:
            worst = max(worst, abs(ra["p"] - rb["p"]))
    if dx_max > 1e-4:  # particle spacing 0.01 m: the runs must hold the same particles in the same order
        sys.exit(f"particles do not match between the runs (max position difference {dx_max:.2e} m)")
    return worst / AMPLITUDE


def acoustic_pulse(pelton, work, every):
    sets = {"run.output_every": every}
    c = run(pelton, SCENES / "acoustic_pulse_2d.toml", sets, work / "pulse_coupled")
    s = run(pelton, SCENES / "acoustic_pulse_2d_sph.toml", sets, work / "pulse_sph")
    for name, r in (("coupled", c), ("SPH-ALE alone", s)):
        e = r["summary"]["errors"]["p"]
        print(f"  {name:14s}: L1(p) = {e['L1']:.2f} Pa ({e['L1'] / AMPLITUDE:.2e} A), Linf(p) = {e['Linf']:.1f} Pa "
              f"({e['Linf'] / AMPLITUDE:.3e} A), L1(|v - v_ref|) = {r['summary']['errors']['velocity']['L1']:.3e} m/s, "
              f"steps {r['summary'].get('steps')}, wall {r['wall']:.2f} s")
    h = 1.97 * 0.01  # kernel h of the particles
    print("\n  reflected wave, max |p_coupled - p_sph| / A left of the block:")
    print("  | t (s) | x < 0.6 | x < 0.6 - 2h |")
    print("  |---|---|---|")
    out = {"coupled": c, "sph": s, "snapshots": []}

    def snapshots(folder):
        with open(folder / "profiles.csv", newline="") as f:
            return [(float(r["t"]), folder / r["file"]) for r in csv.DictReader(f)]

    for (tc, fc), (ts, fs) in zip(snapshots(work / "pulse_coupled"), snapshots(work / "pulse_sph")):
        if abs(tc - ts) > 1e-6 * tc:  # the two runs' steps differ in the last digits
            print(f"  snapshot times differ: {tc} and {ts}; skipped")
            continue
        rc, rs = read_rows(fc), read_rows(fs)
        r0, r2h = reflection(rc, rs, BLOCK_XMIN), reflection(rc, rs, BLOCK_XMIN - 2 * h)
        out["snapshots"].append((tc, r0, r2h))
        print(f"  | {tc:.3e} | {r0:.3e} | {r2h:.3e} |")
    r0, r2h = reflection(c["rows"], s["rows"], BLOCK_XMIN), reflection(c["rows"], s["rows"], BLOCK_XMIN - 2 * h)
    print(f"  | {c['summary']['end_time']:.3e} (end) | {r0:.3e} | {r2h:.3e} |")
    allp = max(abs(a["p"] - b["p"]) for a, b in zip(sph_rows(c["rows"]), sph_rows(s["rows"])) if a["weight"] > 0)
    print(f"  everywhere (uncovered particles, end): {allp / AMPLITUDE:.3e} A (the transmitted wave's change included)")
    out["end"] = (r0, r2h)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pelton", default="build/bin/pelton")
    ap.add_argument("--work", default=None, help="folder for the runs (default: a temporary one)")
    ap.add_argument("--sizes", default="25,50,100")
    ap.add_argument("--end-time", default="1.0")
    ap.add_argument("--snapshot-every", default="2.0e-5")
    ap.add_argument("--transport", default=None,
                    help="domains.sph.transport of the Taylor-Green particle runs (default: the scenes', lagrangian)")
    ap.add_argument("--variants", action="store_true",
                    help="also the coupled diagnosis runs (quadratic ghosts; blocks 0.24-0.76 and 0.26-0.74)")
    ap.add_argument("--skip-tg", action="store_true")
    ap.add_argument("--skip-pulse", action="store_true")
    a = ap.parse_args()
    work = pathlib.Path(a.work) if a.work else pathlib.Path(tempfile.mkdtemp(prefix="validation_2d_"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"runs in {work}")
    if not a.skip_tg:
        taylor_green(a.pelton, work, [int(s) for s in a.sizes.split(",")], a.end_time, a.transport, a.variants)
    if not a.skip_pulse:
        print("\nAcoustic pulse")
        acoustic_pulse(a.pelton, work, a.snapshot_every)


if __name__ == "__main__":
    main()
