#!/usr/bin/env python3
"""Calls and inclusive instruction counts (Ir) per call of chosen functions in a
callgrind output file. Instruction counts are stable on a shared machine where wall and
CPU times are not, so they give the reproducible form of the benchmarks' ratios:

    valgrind --tool=callgrind --callgrind-out-file=cg.out \
        build/bin/bench_dispatch --benchmark_filter='/n:10000$' --benchmark_min_time=0.01
    bench/callgrind_calls.py cg.out 'PointwiseRiemann<.*Linearized' 'solve_inline<.*linearized_flux>'

Each pattern is a Python regular expression searched in the (demangled) function names;
every matching function is listed with its calls, inclusive Ir and Ir per call.
"""
import re
import sys
from collections import defaultdict


def parse(path):
    names = {}
    self_ir = defaultdict(int)
    call_ir = defaultdict(int)  # inclusive cost of the calls made from a function
    calls = defaultdict(int)  # times a function was called
    fn = None
    pending_callee = None
    pending_calls = 0
    name_re = re.compile(r"^(c?fn)=\((\d+)\)(?: (.*))?$")
    with open(path, encoding="utf-8", errors="replace") as f:
        for raw in f:
            line = raw.rstrip("\n")
            m = name_re.match(line)
            if m:
                kind, ident, name = m.groups()
                if name:
                    names[ident] = name
                if kind == "fn":
                    fn = names.get(ident, ident)
                else:
                    pending_callee = names.get(ident, ident)
                continue
            if line.startswith("calls="):
                pending_calls = int(line.split("=", 1)[1].split()[0])
                continue
            if not line or not (line[0].isdigit() or line[0] in "+-*"):
                continue
            parts = line.split()
            if len(parts) < 2 or fn is None:
                continue
            cost = int(parts[1])
            if pending_calls:
                call_ir[fn] += cost
                calls[pending_callee] += pending_calls
                pending_calls = 0
                pending_callee = None
            else:
                self_ir[fn] += cost
    inclusive = {f: self_ir[f] + call_ir[f] for f in set(self_ir) | set(call_ir)}
    return inclusive, calls


def main():
    if len(sys.argv) < 3:
        print(__doc__)
        return 2
    inclusive, calls = parse(sys.argv[1])
    for pattern in sys.argv[2:]:
        rx = re.compile(pattern)
        for name in sorted(n for n in inclusive if rx.search(n)):
            c = calls.get(name, 0)
            per = inclusive[name] / c if c else float("nan")
            print(f"{c:8d} calls {inclusive[name]:14d} Ir {per:14.0f} Ir/call  {name[:110]}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
