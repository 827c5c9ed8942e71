#!/usr/bin/python3
"""Reads one .vtp or .vtr file with VTK's own XML reader (Debian python3-vtk9) and prints
what VTK found as JSON, for the C++ tests to compare with what was written:

    {"points": N, "cells": N, "errors": "...", "arrays": {NAME: {"components": C, "values": [...]}},
     "field": {"TimeValue": [t], "domain_names": [...]}, "points_xyz": [...] | "coordinates": [[x], [y], [z]]}

    /usr/bin/python3 tests/output/read_one.py FILE.vtp
"""
import json
import sys

import vtk
from vtk.util.numpy_support import vtk_to_numpy


def main():
    path = sys.argv[1]
    window = vtk.vtkStringOutputWindow()
    vtk.vtkOutputWindow.SetInstance(window)
    r = vtk.vtkXMLPolyDataReader() if path.endswith(".vtp") else vtk.vtkXMLRectilinearGridReader()
    r.SetFileName(path)
    r.Update()
    d = r.GetOutput()
    attrs = d.GetPointData() if path.endswith(".vtp") else d.GetCellData()
    out = {"points": d.GetNumberOfPoints(), "cells": d.GetNumberOfCells(), "errors": window.GetOutput(), "arrays": {},
           "field": {}}
    for i in range(attrs.GetNumberOfArrays()):
        a = attrs.GetArray(i)
        out["arrays"][a.GetName()] = {"components": a.GetNumberOfComponents(),
                                      "values": [float(v) for v in vtk_to_numpy(a).reshape(-1)]}
    fd = d.GetFieldData()
    for i in range(fd.GetNumberOfArrays()):
        a = fd.GetAbstractArray(i)
        out["field"][a.GetName()] = [a.GetValue(k) for k in range(a.GetNumberOfValues())]
    if path.endswith(".vtp"):
        out["points_xyz"] = [float(v) for v in vtk_to_numpy(d.GetPoints().GetData()).reshape(-1)] if d.GetPoints() else []
        out["verts"] = d.GetNumberOfVerts()
    else:
        out["coordinates"] = [[float(v) for v in vtk_to_numpy(c)] for c in
                              (d.GetXCoordinates(), d.GetYCoordinates(), d.GetZCoordinates())]
        out["dimensions"] = list(d.GetDimensions())
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()
