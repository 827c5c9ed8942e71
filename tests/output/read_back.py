#!/usr/bin/python3
"""Reads a Pelton run folder's VTK output back with VTK's own XML readers (Debian
python3-vtk9) and compares it with the CSV files of the same run.

    /usr/bin/python3 tests/output/read_back.py RUN_DIR

Checks: snapshots.pvd parses (Python's xml module) and every file it names reads without a
VTK error or warning; its times do not decrease and each time lists every domain once, as
part = the domain's index in summary.json; the numbered snapshots are those of profiles.csv
(same numbers and times); each file has as many points (.vtp) or cells (.vtr) as its domain
has rows in the matching CSV (profile_NNNN.csv or final.csv), the arrays rho, p, velocity
(3 components), volume, mass, weight and domain, and the CSV's values bit for bit (CSV
values have 17 digits); the field data TimeValue and domain_names; NAME_final files for every
domain; no VTK file in the folder that is not accounted for, and no temporary. Exit 0: all
good ("ok" and a count on stdout); 1: every problem found, one a line; 2: no VTK module.
"""
import csv
import json
import os
import sys
import xml.etree.ElementTree as ET

try:
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
except ImportError as e:  # pragma: no cover - the C++ test checks this first
    print(f"cannot import vtk ({e}): install Debian's python3-vtk9 (.ci/install-deps does)")
    sys.exit(2)

ARRAYS = ["rho", "p", "velocity", "volume", "mass", "weight", "domain"]
problems = []


def problem(msg):
    problems.append(msg)


def read_csv(path):
    """{domain: {column: [float]}} in row order."""
    out = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            cols = out.setdefault(row["domain"], {})
            for k, v in row.items():
                if k != "domain":
                    cols.setdefault(k, []).append(float(v))
    return out


def same(a, b):
    """Bit-for-bit equal lists of floats (NaN equal to NaN)."""
    if len(a) != len(b):
        return False
    return all(x == y or (x != x and y != y) for x, y in zip(a, b))


class Reader:
    def __init__(self):
        self.window = vtk.vtkStringOutputWindow()
        vtk.vtkOutputWindow.SetInstance(self.window)
        self.files = 0

    def read(self, path):
        ext = os.path.splitext(path)[1]
        r = vtk.vtkXMLPolyDataReader() if ext == ".vtp" else vtk.vtkXMLRectilinearGridReader()
        if not r.CanReadFile(path):
            problem(f"{path}: the VTK reader says it cannot read it")
            return None
        r.SetFileName(path)
        r.Update()
        text = self.window.GetOutput()
        if text:
            problem(f"{path}: VTK said: {text.strip()}")
            self.window = vtk.vtkStringOutputWindow()
            vtk.vtkOutputWindow.SetInstance(self.window)
        self.files += 1
        return r.GetOutput()


def check_file(reader, path, cols, part, names, time, dim):
    """One VTK file against its domain's CSV columns."""
    data = reader.read(path)
    if data is None:
        return
    n = len(cols["rho"])
    block = path.endswith(".vtr")
    where = f"{os.path.basename(path)}"
    if block:
        count = data.GetNumberOfCells()
        attrs = data.GetCellData()
    else:
        count = data.GetNumberOfPoints()
        attrs = data.GetPointData()
        if data.GetNumberOfVerts() != n:
            problem(f"{where}: {data.GetNumberOfVerts()} vertex cells for {n} points")
    if count != n:
        problem(f"{where}: {count} {'cells' if block else 'points'}, the CSV has {n} rows of domain {names[part]}")
        return
    have = sorted(attrs.GetArrayName(i) for i in range(attrs.GetNumberOfArrays()))
    if have != sorted(ARRAYS):
        problem(f"{where}: arrays {have}, expected {sorted(ARRAYS)}")
        return
    arr = {a: vtk_to_numpy(attrs.GetArray(a)) for a in ARRAYS}
    if attrs.GetArray("velocity").GetNumberOfComponents() != 3:
        problem(f"{where}: velocity has {attrs.GetArray('velocity').GetNumberOfComponents()} components")
        return
    for key in ("rho", "p", "weight"):
        if not same(list(arr[key]), cols[key]):
            problem(f"{where}: {key} differs from the CSV")
    vnames = ["u", "v", "w"]
    for d in range(3):
        want = cols[vnames[d]] if d < dim else [0.0] * n
        if not same(list(arr["velocity"][:, d]), want):
            problem(f"{where}: velocity component {d} differs from the CSV column {vnames[d] if d < dim else '(zero)'}")
    if not same(list(arr["mass"]), [r * v for r, v in zip(arr["rho"], arr["volume"])]):
        problem(f"{where}: mass is not rho * volume")
    if any(v <= 0 for v in arr["volume"]):
        problem(f"{where}: a volume is not positive")
    if any(w > v * (1 + 1e-12) for w, v in zip(arr["weight"], arr["volume"])):
        problem(f"{where}: a cut weight exceeds the volume")
    if any(int(k) != part for k in arr["domain"]):
        problem(f"{where}: domain ids are not all {part}")
    xnames = ["x", "y", "z"]
    if block:
        coords = [vtk_to_numpy(c) for c in (data.GetXCoordinates(), data.GetYCoordinates(), data.GetZCoordinates())]
        dims = [len(c) - 1 for c in coords]
        i = 0
        for kz in range(max(dims[2], 1)):
            for ky in range(max(dims[1], 1)):
                for kx in range(dims[0]):
                    centre = [(coords[0][kx] + coords[0][kx + 1]) / 2, (coords[1][ky] + coords[1][min(ky + 1, dims[1])]) / 2,
                              (coords[2][kz] + coords[2][min(kz + 1, dims[2])]) / 2]
                    for d in range(dim):
                        x = cols[xnames[d]][i]
                        if abs(centre[d] - x) > 1e-9 * max(1.0, abs(x)):
                            problem(f"{where}: cell {i} has its centre at {centre[d]} along {xnames[d]}, the CSV says {x}")
                            return
                    i += 1
    else:
        pts = vtk_to_numpy(data.GetPoints().GetData())
        for d in range(3):
            want = cols[xnames[d]] if d < dim else [0.0] * n
            if not same(list(pts[:, d]), want):
                problem(f"{where}: point coordinate {xnames[d]} differs from the CSV")
    fd = data.GetFieldData()
    tv = fd.GetArray("TimeValue")
    if tv is None or tv.GetValue(0) != time:
        problem(f"{where}: TimeValue {None if tv is None else tv.GetValue(0)}, expected {time}")
    dn = fd.GetAbstractArray("domain_names")
    got = [] if dn is None else [dn.GetValue(i) for i in range(dn.GetNumberOfValues())]
    if got != names:
        problem(f"{where}: domain_names {got}, expected {names}")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    run = sys.argv[1]
    summary = json.load(open(os.path.join(run, "summary.json")))
    names = [d["name"] for d in summary["domains"]]
    with open(os.path.join(run, "final.csv"), newline="") as f:
        header = next(csv.reader(f))
    dim = 1 + ("y" in header) + ("z" in header)
    pvd = os.path.join(run, "snapshots.pvd")
    root = ET.parse(pvd).getroot()
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        problem(f"{pvd}: not a VTK collection")
    sets = root.findall("./Collection/DataSet")
    if not sets:
        problem(f"{pvd}: no DataSet")
    reader = Reader()

    # Snapshots of profiles.csv: number -> time.
    snaps = {}
    index = os.path.join(run, "profiles.csv")
    if os.path.exists(index):
        with open(index, newline="") as f:
            for row in csv.DictReader(f):
                snaps[int(row["snapshot"])] = float(row["t"])

    listed = set()
    by_time = {}
    last = None
    for ds in sets:
        t, part, file = float(ds.get("timestep")), int(ds.get("part")), ds.get("file")
        if last is not None and t < last:
            problem(f"{pvd}: time {t} after {last}")
        last = t
        by_time.setdefault(t, []).append(part)
        listed.add(file)
        if ds.get("name") != names[part]:
            problem(f"{pvd}: part {part} is named {ds.get('name')}, summary.json says {names[part]}")
        stem, ext = os.path.splitext(file)
        domain, _, tag = stem.rpartition("_")
        if domain != names[part]:
            problem(f"{pvd}: {file} is listed as part {part} ({names[part]})")
            continue
        if tag == "final":
            csv_path, want_t = os.path.join(run, "final.csv"), summary["end_time"]
        else:
            k = int(tag)
            if k not in snaps:
                problem(f"{pvd}: {file}: snapshot {k} is not in profiles.csv")
                continue
            csv_path, want_t = os.path.join(run, f"profile_{k:04d}.csv"), snaps[k]
        if t != want_t:
            problem(f"{pvd}: {file} at {t}, expected {want_t}")
        cols = read_csv(csv_path).get(names[part], {"rho": []})
        check_file(reader, os.path.join(run, file), cols, part, names, t, dim)
    for t, parts in by_time.items():
        if sorted(parts) != list(range(len(names))):
            problem(f"{pvd}: time {t} lists parts {sorted(parts)}, expected each of 0..{len(names) - 1} once")
    for k, t in snaps.items():
        if t not in by_time:
            problem(f"{pvd}: snapshot {k} (t = {t}) is not listed")

    # The final files, listed or not (not when the last snapshot has the same time).
    final = read_csv(os.path.join(run, "final.csv"))
    files = os.listdir(run)
    for part, name in enumerate(names):
        mine = [f for f in files if f.startswith(name + "_final.")]
        if len(mine) != 1:
            problem(f"{run}: final VTK files of {name}: {mine}")
            continue
        if mine[0] not in listed:
            if not (snaps and max(snaps.values()) == summary["end_time"]):
                problem(f"{pvd}: {mine[0]} is not listed though no snapshot has the end time")
            check_file(reader, os.path.join(run, mine[0]), final[name], part, names, summary["end_time"], dim)
    for f in files:
        if f.startswith(".tmp."):
            problem(f"{run}: temporary left behind: {f}")
        elif f.endswith((".vtp", ".vtr")) and f not in listed and "_final." not in f:
            problem(f"{run}: {f} is not in snapshots.pvd")
    if problems:
        print("\n".join(problems))
        sys.exit(1)
    print(f"ok: {reader.files} VTK files read, {len(sets)} data sets in snapshots.pvd, {len(snaps)} snapshots")


if __name__ == "__main__":
    main()
