#!/usr/bin/env python3
"""Distributed runs give the serial run's results bit for bit (docs/adr/0012-distributed-runs.md).

Runs a scene with `pelton run` (one process, no MPI) and with `mpirun -np K pelton run` for
each K given, and compares final.csv (and probes.csv, profiles) byte for byte and summary.json's steps, end time,
conservation totals and error norms exactly; summary.json must say `ranks = K`.
Exit 0 when every rank count matches, 1 with the first difference otherwise.

Also:  --expect-exit N --expect-text TEXT  (a scene every rank count must refuse, or fail
on, with exit code N and TEXT in its output: the same for every K, and no rank left waiting;
--run-arg adds arguments to pelton run).
       --checkpoint-every T  (checkpoints written on the first rank count, each run then
restarted from the first checkpoint on every rank count and on one rank: the final.csv of
the uninterrupted serial run, bit for bit).
       --stop-after S  (SIGTERM to mpirun S seconds into a run on the first rank count: every
rank stops at one step boundary (exit 143; mpirun itself exits 1) and writes a checkpoint, from which the other
rank counts finish the run with the serial run's final.csv).
"""
import glob
import signal
import time
import argparse
import json
import os
import subprocess
import sys
import tempfile


def run(cmd, timeout):
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        print(f"FAIL: timed out after {timeout} s (a rank left waiting?): {' '.join(cmd)}")
        sys.exit(1)
    return p


def summary_facts(folder):
    with open(os.path.join(folder, "summary.json")) as f:
        j = json.load(f)
    return j, {k: j.get(k) for k in ("status", "steps", "end_time", "points", "conservation", "errors")}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pelton", required=True)
    ap.add_argument("--mpiexec", required=True)
    ap.add_argument("--mpiexec-flags", default="")
    ap.add_argument("--scene", required=True)
    ap.add_argument("--set", action="append", default=[])
    ap.add_argument("--ranks", default="2,3,4")
    ap.add_argument("--timeout", type=float, default=300)
    ap.add_argument("--expect-exit", type=int)
    ap.add_argument("--expect-text")
    ap.add_argument("--run-arg", action="append", default=[], help="more arguments of pelton run (expect mode)")
    ap.add_argument("--checkpoint-every")
    ap.add_argument("--stop-after", type=float)
    a = ap.parse_args()
    sets = [x for s in a.set for x in ("--set", s)]
    ranks = [int(k) for k in a.ranks.split(",")]
    mpi = [a.mpiexec] + a.mpiexec_flags.split()
    with tempfile.TemporaryDirectory() as tmp:
        if a.expect_exit is not None:
            for k in ranks:
                out = os.path.join(tmp, f"np{k}")
                p = run(mpi + ["-np", str(k), a.pelton, "run", a.scene, "-o", out, "--no-progress"] + a.run_arg + sets,
                        a.timeout)
                if p.returncode != a.expect_exit or (a.expect_text and a.expect_text not in p.stdout + p.stderr):
                    print(f"FAIL: {k} ranks: exit {p.returncode} (expected {a.expect_exit}); output:\n{p.stdout}{p.stderr}")
                    return 1
                print(f"{k} ranks: exit {p.returncode} as expected")
            return 0
        serial = os.path.join(tmp, "serial")
        p = run([a.pelton, "run", a.scene, "-o", serial, "--no-progress"] + sets, a.timeout)
        if p.returncode not in (0, 3):
            print(f"FAIL: the serial run exited {p.returncode}:\n{p.stderr}")
            return 1
        with open(os.path.join(serial, "final.csv"), "rb") as f:
            ref_csv = f.read()
        _, ref = summary_facts(serial)
        if a.checkpoint_every or a.stop_after:
            return restarts(a, mpi, sets, ranks, tmp, ref_csv)
        for k in ranks:
            out = os.path.join(tmp, f"np{k}")
            p = run(mpi + ["-np", str(k), a.pelton, "run", a.scene, "-o", out, "--no-progress"] + sets, a.timeout)
            if p.returncode != (0 if ref["status"] == "ok" else 3):
                print(f"FAIL: {k} ranks exited {p.returncode}:\n{p.stderr}")
                return 1
            with open(os.path.join(out, "final.csv"), "rb") as f:
                csv = f.read()
            j, facts = summary_facts(out)
            if j.get("ranks") != k:
                print(f"FAIL: {k} ranks: summary.json says ranks = {j.get('ranks')}")
                return 1
            if csv != ref_csv:
                a_lines, b_lines = ref_csv.decode().splitlines(), csv.decode().splitlines()
                for i, (x, y) in enumerate(zip(a_lines, b_lines)):
                    if x != y:
                        print(f"FAIL: {k} ranks: final.csv line {i + 1} differs:\n  1 rank : {x}\n  {k} ranks: {y}")
                        break
                else:
                    print(f"FAIL: {k} ranks: final.csv has {len(b_lines)} lines, the serial one {len(a_lines)}")
                return 1
            # Probes and profiles, where the scene writes them: the same bytes too.
            for name in sorted(os.listdir(serial)):
                if name == "probes.csv" or name == "profiles.csv" or name.startswith("profile_"):
                    with open(os.path.join(serial, name), "rb") as f1, open(os.path.join(out, name), "rb") as f2:
                        if f1.read() != f2.read():
                            print(f"FAIL: {k} ranks: {name} differs from the serial run's")
                            return 1
            if facts != ref:
                for key in ref:
                    if facts[key] != ref[key]:
                        print(f"FAIL: {k} ranks: summary.json {key}: {facts[key]} against {ref[key]} on 1 rank")
                return 1
            print(f"{k} ranks: final.csv ({len(csv)} bytes) and summary.json identical to the serial run "
                  f"({ref['steps']} steps)")
    return 0


def restarts(a, mpi, sets, ranks, tmp, ref_csv):
    """Checkpoints of a distributed run restart on any rank count (and on one)."""
    first = os.path.join(tmp, "first")
    cmd = mpi + ["-np", str(ranks[0]), a.pelton, "run", a.scene, "-o", first, "--no-progress"] + sets
    if a.checkpoint_every:
        cmd += ["--set", f"run.checkpoint_every={a.checkpoint_every}"]
        p = run(cmd, a.timeout)
        if p.returncode != 0:
            print(f"FAIL: {ranks[0]} ranks with checkpoints exited {p.returncode}:\n{p.stderr}")
            return 1
    else:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(a.stop_after)
        proc.send_signal(signal.SIGTERM)
        try:
            _, err = proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            print("FAIL: the ranks did not stop within 60 s of SIGTERM (a rank left waiting?)")
            return 1
        with open(os.path.join(first, "summary.json")) as f:
            j = json.load(f)
        # Every rank exits 128 + 15; OpenMPI's mpirun, having forwarded the signal, exits 1.
        if proc.returncode == 0 or j["status"] != "interrupted" or j.get("interrupted", {}).get("signal") != 15:
            print(f"FAIL: the stopped run exited {proc.returncode} with status {j['status']} "
                  f"(expected a non-zero exit, interrupted by signal 15):\n{err}")
            return 1
        print(f"{ranks[0]} ranks stopped by SIGTERM at step {j['steps']}, t = {j['end_time']:.6g} s")
    ckpts = sorted(glob.glob(os.path.join(first, "checkpoint_*.ckpt")))
    if not ckpts:
        print("FAIL: no checkpoint written")
        return 1
    for k in dict.fromkeys([1] + ranks):
        folder = os.path.join(tmp, f"restart{k}")
        os.makedirs(folder)
        ck = os.path.join(folder, os.path.basename(ckpts[0]))
        with open(ckpts[0], "rb") as src, open(ck, "wb") as dst:
            dst.write(src.read())
        launcher = [a.pelton] if k == 1 else mpi + ["-np", str(k), a.pelton]
        p = run(launcher + ["run", a.scene, "--restart", ck, "--no-progress"] + sets, a.timeout)
        if p.returncode != 0:
            print(f"FAIL: the restart on {k} rank(s) exited {p.returncode}:\n{p.stderr}")
            return 1
        with open(os.path.join(folder, "final.csv"), "rb") as f:
            if f.read() != ref_csv:
                print(f"FAIL: restarted on {k} rank(s) from {os.path.basename(ck)} written on {ranks[0]}: "
                      "final.csv differs from the uninterrupted serial run")
                return 1
        print(f"{os.path.basename(ck)} of {ranks[0]} ranks restarted on {k} rank(s): the serial final.csv, bit for bit")
    return 0


if __name__ == "__main__":
    sys.exit(main())
