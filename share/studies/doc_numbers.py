#!/usr/bin/python3
"""The numbers that docs/studies.md and README.md quote, measured on this machine.

Runs the shipped studies with the built `pelton` (or reads a study.csv of
share/studies/shock_tube.toml that a run of it wrote), and prints a Markdown block: the
machine (CPU model, CPUs, date, Pelton commit), the wall time of each study, and L1(rho)
and wall time of 800 SPH-ALE particles + 200 FV cells (coupled) against 5000 particles
alone, with their ratios. With --update FILE the block replaces the lines between
`<!-- numbers:begin -->` and `<!-- numbers:end -->` in FILE.

    share/studies/doc_numbers.py --pelton build/bin/pelton                 # print the block
    share/studies/doc_numbers.py --pelton build/bin/pelton --update docs/studies.md
    share/studies/doc_numbers.py --csv shock_tube/study.csv --no-stability  # no runs

Python 3 standard library only. Wall times depend on the machine and on what else runs on
it: run on a quiet machine.
"""
import argparse
import csv
import datetime
import os
import pathlib
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parent.parent
BEGIN, END = "<!-- numbers:begin -->", "<!-- numbers:end -->"

# The runs the docs compare: the coupled scene at 800 particles + 200 cells, and SPH-ALE
# alone at 5000 particles (labels and values of share/studies/shock_tube.toml).
COUPLED = ("coupled, particles and cells", "800/200")
SPH = ("SPH-ALE", "5000")


def find_pelton(given):
    if given:
        return pathlib.Path(given)
    if os.environ.get("PELTON"):
        return pathlib.Path(os.environ["PELTON"])
    for candidate in sorted(REPO.glob("build*/bin/pelton")):
        if candidate.is_file():
            return candidate
    found = shutil.which("pelton")
    if found:
        return pathlib.Path(found)
    sys.exit("doc_numbers.py: no pelton found; give --pelton PATH (or set PELTON)")


def machine():
    """(CPU model, CPU count text, date, commit text)."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    logical = os.cpu_count() or 0
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = logical
    cpus = f"{logical} logical CPUs" + (f" ({usable} usable by this process)" if usable != logical else "")
    try:
        with open("/proc/loadavg") as f:
            cpus += f", load average {f.read().split()[0]} before the runs"
    except (OSError, IndexError):
        pass
    date = datetime.date.today().isoformat()
    commit = "unknown commit"
    try:
        rev = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short=12", "HEAD"], capture_output=True,
                             text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
        commit = f"commit {rev}" + (" with local changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        pass
    return model, cpus, date, commit


def run_study(pelton, study, out, plot=True):
    """Runs `pelton study`; returns its wall time in seconds (the whole command)."""
    cmd = [str(pelton), "study", str(study), "--output", str(out)] + ([] if plot else ["--no-plot"])
    env = dict(os.environ, PELTON_PLUGIN_PATH=os.environ.get("PELTON_PLUGIN_PATH", ""))
    start = time.monotonic()
    done = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.monotonic() - start
    if done.returncode != 0:
        sys.stderr.write(done.stdout + done.stderr)
        sys.exit(f"doc_numbers.py: {' '.join(cmd)} exited with {done.returncode}")
    return wall


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def find_row(rows, label, value):
    for r in rows:
        if r["label"] == label and r.get("value") == value:
            if r["exit_code"] != "0":
                sys.exit(f"doc_numbers.py: run {label} {value} failed: {r.get('message', '')}")
            return r
    sys.exit(f"doc_numbers.py: study.csv has no run '{label}' with value {value}")


def pareto_coupled_from(rows):
    """The wall time from which every run on the Pareto front is coupled, or None."""
    front = sorted((float(r["wall_time_s"]), r["method"]) for r in rows if r.get("pareto") == "1")
    start = None
    for t, method in front:
        if method == "coupled":
            if start is None:
                start = t
        else:
            start = None
    return start


def seconds(t):
    return f"{t:.2g} s" if t < 1 else f"{t:.1f} s"


def block(tube_rows, tube_wall, tube_file, stability, info):
    model, cpus, date, commit = info
    repeats = {r.get("repeats", "") for r in tube_rows}
    c, s = find_row(tube_rows, *COUPLED), find_row(tube_rows, *SPH)
    c_l1, c_t = float(c["L1_rho"]), float(c["wall_time_s"])
    s_l1, s_t = float(s["L1_rho"]), float(s["wall_time_s"])
    lines = [
        f"Measured on {model}, {cpus}, on {date}, Pelton {commit}, by "
        "`share/studies/doc_numbers.py` (one OpenMP thread, the default).",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| `{tube_file}`: runs (repetitions each) | {len(tube_rows)} ({', '.join(sorted(repeats))}) |",
        f"| `{tube_file}`: wall time of `pelton study` (plot included) | "
        + (seconds(tube_wall) if tube_wall is not None else "not measured (read from study.csv)") + " |",
        f"| 800 particles + 200 cells, coupled: L1(rho), wall time | {c_l1:.3g} kg/m^3, {seconds(c_t)} |",
        f"| 5000 particles, SPH-ALE alone: L1(rho), wall time | {s_l1:.3g} kg/m^3, {seconds(s_t)} |",
        f"| coupled 800 + 200 against 5000 particles: wall time ratio, L1 ratio | "
        f"{s_t / c_t:.1f} times faster, {c_l1 / s_l1:.2f} times the error |",
    ]
    start = pareto_coupled_from(tube_rows)
    if start is not None:
        lines.append(f"| Pareto front: only coupled runs from | {seconds(start)} on |")
    if stability is not None:
        runs, wall = stability
        lines.append(f"| `share/studies/stability.toml`: runs, wall time of `pelton study` | {runs} runs, "
                     f"{seconds(wall)} |")
    return "\n".join(lines) + "\n"


def update(path, text):
    path = pathlib.Path(path)
    try:
        doc = path.read_text()
    except OSError as e:
        sys.exit(f"doc_numbers.py: cannot read {path}: {e.strerror}")
    pattern = re.compile(re.escape(BEGIN) + r".*?" + re.escape(END), re.S)
    if not pattern.search(doc):
        sys.exit(f"doc_numbers.py: {path} has no {BEGIN} ... {END} block")
    new = pattern.sub(lambda _: f"{BEGIN}\n{text}{END}", doc, count=1)
    if new != doc:
        path.write_text(new)
    print(f"{path}: numbers block {'updated' if new != doc else 'unchanged'}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pelton", help="pelton executable (default: $PELTON, build*/bin/pelton, pelton on PATH)")
    ap.add_argument("--study", default=str(HERE / "shock_tube.toml"), help="the shock tube study file")
    ap.add_argument("--csv", help="read this study.csv of the shock tube study instead of running it")
    ap.add_argument("--output", help="keep the study folders here (default: a temporary folder)")
    ap.add_argument("--no-stability", action="store_true", help="do not run share/studies/stability.toml")
    ap.add_argument("--update", metavar="FILE", help="rewrite the numbers block of FILE (e.g. docs/studies.md)")
    args = ap.parse_args(argv)

    info = machine()  # before the runs, so that the load average is the machine's own
    with tempfile.TemporaryDirectory(prefix="pelton_doc_numbers_") as tmp:
        out = pathlib.Path(args.output) if args.output else pathlib.Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        need_pelton = not args.csv or not args.no_stability
        pelton = find_pelton(args.pelton) if need_pelton else None
        if args.csv:
            tube_rows, tube_wall = read_rows(args.csv), None
        else:
            tube_wall = run_study(pelton, args.study, out / "shock_tube")
            tube_rows = read_rows(out / "shock_tube" / "study.csv")
        stability = None
        if not args.no_stability:
            wall = run_study(pelton, HERE / "stability.toml", out / "stability", plot=False)
            stability = (len(read_rows(out / "stability" / "study.csv")), wall)
        text = block(tube_rows, tube_wall, "share/studies/" + pathlib.Path(args.study).name, stability, info)
    print(text, end="")
    if args.update:
        update(args.update, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
