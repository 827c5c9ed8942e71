#!/usr/bin/env python3
"""Strong and weak scaling of distributed FV runs, and the cost of the communication layer
(docs/scaling.md, docs/adr/0012-distributed-runs.md).

Runs `pelton run` without MPI and `mpirun -np K pelton run` on the same scenes, alternating
the variants in each of --repeat rounds (a shared machine's load then hits all alike), and
prints the median wall time of the time stepping (summary.json's wall_time_s) and the
ratios. One OpenMP thread per rank.

  python3 bench/mpi_scaling.py --pelton build/bin/pelton [--ranks 1,2,4] [--repeat 5]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

SCENES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "share", "scenes")


def wall(cmd, out):
    env = dict(os.environ, OMP_NUM_THREADS="1", OMPI_MCA_btl_vader_single_copy_mechanism="none")
    p = subprocess.run(cmd + ["-o", out, "--no-progress"], capture_output=True, text=True, env=env)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    with open(os.path.join(out, "summary.json")) as f:
        j = json.load(f)
    return j["wall_time_s"], j["steps"], j["points"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pelton", required=True)
    ap.add_argument("--mpiexec", default="mpirun")
    ap.add_argument("--ranks", default="1,2,4")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cells", type=int, default=400, help="2D block: cells per axis on one rank")
    ap.add_argument("--cells-3d", type=int, default=64, help="3D block: cells per axis")
    a = ap.parse_args()
    ranks = [int(k) for k in a.ranks.split(",")]
    mpi = [a.mpiexec, "--allow-run-as-root", "--oversubscribe", "-x", "OMP_NUM_THREADS",
           "-x", "OMPI_MCA_btl_vader_single_copy_mechanism"]
    tg = os.path.join(SCENES, "taylor_green_2d_fv.toml")
    n = a.cells
    # Variants: (label, launcher, --set overrides).
    strong = [f"domains.fv.cells={n}", "run.end_time=0.004"]
    variants = [("2D strong, serial build path (no mpirun)", [a.pelton], tg, strong)]
    for k in ranks:
        variants.append((f"2D strong, {k} rank(s)", mpi + ["-np", str(k), a.pelton], tg, strong))
    for k in ranks:
        # Weak: about n^2 cells per rank (sqrt(k) n cells per axis of the unit square), over
        # about the same number of steps (end time / sqrt(k)).
        m = round(n * k ** 0.5)
        weak = [f"domains.fv.cells={m}", f"run.end_time={0.004 / k ** 0.5}"]
        variants.append((f"2D weak, {k} rank(s), {m}x{m} cells", mpi + ["-np", str(k), a.pelton], tg, weak))
    cube = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "mpi", "scenes", "fv_3d_graded.toml")
    m = a.cells_3d
    # The linearized solver and SSP-RK2 (the defaults): a cost per face that does not depend
    # on the state, so that the pieces' loads are equal (the exact solver iterates more in
    # the shock's half).
    three = [f"domains.fv.cells=[{m},{m},{m}]", "geometry.upper=[1.0,1.0,1.0]", "run.end_time=2e-5",
             "domains.fv.riemann={type=\"linearized\"}", "run.integrator=\"ssp-rk2\""]
    variants.append(("3D strong, serial build path (no mpirun)", [a.pelton], cube, three))
    for k in ranks:
        variants.append((f"3D strong, {k} rank(s)", mpi + ["-np", str(k), a.pelton], cube, three))
    times = {v[0]: [] for v in variants}
    info = {}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.repeat):
            for label, launcher, scene, sets in variants:
                cmd = launcher + ["run", scene] + [x for s in sets for x in ("--set", s)]
                w, steps, points = wall(cmd, os.path.join(tmp, f"r{r}"))
                times[label].append(w)
                info[label] = (steps, points)
    print(f"| run | points | steps | median wall (s) | point-steps/s |")
    print(f"|---|---|---|---|---|")
    for label, _, _, _ in variants:
        t = statistics.median(times[label])
        steps, points = info[label]
        print(f"| {label} | {points} | {steps} | {t:.4f} | {steps * points / t:.3g} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
