#!/usr/bin/env python3
"""Reads back the ParaView files of `stiffmap point X Y --vtu DIR` with Python's xml module and
checks them against `point --json` of the same run: the collection, node count, connectivity,
part ids, the static displacement and every mode's frequency and shape at B.

Usage: vtu_readback.py STIFFMAP_BINARY SCRATCH_DIR (run by ctest, test `vtu_readback`)."""
import json
import math
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

VTK_VERTEX, VTK_LINE = 1, 3
checks = 0


def check(ok, what):
    global checks
    checks += 1
    if not ok:
        print("FAIL: " + what)
        sys.exit(1)


def near(a, b, scale, rel=1e-9):
    return abs(a - b) <= rel * scale


def run(binary, *args):
    return subprocess.run([binary, *args], capture_output=True, text=True, timeout=120)


def data_arrays(parent):
    out = {}
    if parent is None:
        return out
    for a in parent.findall("DataArray"):
        kind = int if a.get("type").startswith(("Int", "UInt")) else float
        out[a.get("Name")] = (int(a.get("NumberOfComponents", "1")),
                              [kind(t) for t in (a.text or "").split()])
    return out


def read_vtu(path):
    root = ET.parse(path).getroot()
    check(root.tag == "VTKFile" and root.get("type") == "UnstructuredGrid",
          path + ": not a VTKFile of type UnstructuredGrid")
    pieces = root.findall("UnstructuredGrid/Piece")
    check(len(pieces) == 1, path + ": one Piece expected")
    piece = pieces[0]
    g = {"points": int(piece.get("NumberOfPoints")), "cells": int(piece.get("NumberOfCells"))}
    comps, xyz = data_arrays(piece.find("Points"))["Points"]
    check(comps == 3 and len(xyz) == 3 * g["points"], path + ": Points size")
    g["xyz"] = [xyz[3 * i:3 * i + 3] for i in range(g["points"])]
    cells = data_arrays(piece.find("Cells"))
    g["conn"], g["offsets"], g["types"] = (cells[n][1] for n in ("connectivity", "offsets", "types"))
    g["point"] = data_arrays(piece.find("PointData"))
    g["cell"] = data_arrays(piece.find("CellData"))
    g["field"] = data_arrays(root.find("UnstructuredGrid/FieldData"))
    return g


def check_grid(g, fe, name):
    n, c = g["points"], g["cells"]
    check(n == fe["nodes"], "%s: %d points, point --json says %d nodes" % (name, n, fe["nodes"]))
    check(len(g["offsets"]) == c and len(g["types"]) == c, name + ": offsets/types per cell")
    check(g["offsets"][-1] == len(g["conn"]), name + ": last offset = connectivity size")
    start = 0
    used = set()
    for i, (end, t) in enumerate(zip(g["offsets"], g["types"])):
        pts = g["conn"][start:end]
        check(len(pts) == {VTK_LINE: 2, VTK_VERTEX: 1}.get(t, -1),
              "%s: cell %d of type %d has %d points" % (name, i, t, len(pts)))
        check(all(0 <= p < n for p in pts), "%s: cell %d names a missing point" % (name, i))
        used.update(pts)
        start = end
    check(len(used) == n, "%s: %d points in no cell" % (name, n - len(used)))
    kind = g["cell"]["kind"][1]
    beams = [i for i in range(c) if kind[i] == 0]
    check(len(beams) == fe["elements"], "%s: %d beam cells, point --json says %d elements"
          % (name, len(beams), fe["elements"]))
    check(all(g["types"][i] == VTK_LINE for i in beams), name + ": beam cells are VTK_LINE")
    check(all(p[2] == 0 for p in g["xyz"]), name + ": z = 0")
    for arr, comps in (("displacement", 3), ("rotation", 3), ("member", 1), ("link", 1)):
        check(arr in g["point"] and g["point"][arr][0] == comps and
              len(g["point"][arr][1]) == comps * n, "%s: point array %s" % (name, arr))
    member, link = g["cell"]["member"][1], g["cell"]["link"][1]
    check(all(0 <= member[i] <= 9 and 1 <= link[i] <= 8 for i in range(c)),
          name + ": member 0..9 and link 1..8 in every cell")


def node_vector(g, arr, i):
    return g["point"][arr][1][3 * i:3 * i + 3]


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    binary, scratch = sys.argv[1], sys.argv[2]
    out = os.path.join(scratch, "vtu")
    shutil.rmtree(scratch, ignore_errors=True)
    os.makedirs(scratch)

    # Bad input: exit 2, the option named, nothing written.
    a_file = os.path.join(scratch, "a_file")
    with open(a_file, "w") as f:
        f.write("x")
    r = run(binary, "point", "120", "600", "--vtu", a_file)
    check(r.returncode == 2 and "--vtu" in r.stderr and r.stdout == "",
          "--vtu naming a file: exit %d, stderr %r" % (r.returncode, r.stderr))
    r = run(binary, "point", "120", "600", "--variant", "both,sideways", "--vtu", out)
    check(r.returncode == 2 and "--variant" in r.stderr and not os.path.exists(out),
          "--variant sideways: exit %d, stderr %r" % (r.returncode, r.stderr))
    r = run(binary, "point", "0", "9000", "--vtu", out)
    check(r.returncode == 3 and not os.path.exists(out), "an unreachable pose writes nothing")
    os.makedirs(out)

    # A stale mode file of an earlier run with more modes is removed.
    with open(os.path.join(out, "passive_mode_99.vtu"), "w") as f:
        f.write("stale")
    r = run(binary, "point", "120", "600", "--json", "--vtu", out)
    check(r.returncode == 0, "point --json --vtu: exit %d, %s" % (r.returncode, r.stderr))
    doc = json.loads(r.stdout)  # stdout stays one JSON document
    check("ParaView collection" in r.stderr, "the files written are named on stderr")
    check(not os.path.exists(os.path.join(out, "passive_mode_99.vtu")), "stale mode file kept")
    bx, by = doc["pose"]["x_m"], doc["pose"]["y_m"]

    for variant in ("passive", "no_passive"):
        fe = doc["fe"][variant]
        k = len(fe["frequencies_hz"])
        pvd = ET.parse(os.path.join(out, variant + ".pvd")).getroot()
        check(pvd.get("type") == "Collection", variant + ".pvd: a Collection")
        sets = pvd.findall("Collection/DataSet")
        check(len(sets) == 2 + k, "%s.pvd: %d datasets for %d modes" % (variant, len(sets), k))
        steps = [float(s.get("timestep")) for s in sets]
        check(steps == sorted(steps) and len(set(steps)) == len(steps),
              variant + ".pvd: one dataset a time step")
        grids = {}
        for s in sets:
            check(s.get("name"), variant + ".pvd: every dataset has a name")
            grids[s.get("file")] = read_vtu(os.path.join(out, s.get("file")))
        rest = grids[variant + "_rest.vtu"]
        for name, g in grids.items():
            check_grid(g, fe, name)
            check(g["xyz"] == rest["xyz"] and g["conn"] == rest["conn"],
                  name + ": the rest geometry and connectivity")
        members = set(rest["cell"]["member"][1])
        cranks = {4, 5, 6, 7}  # mesh::Member Crank7, Crank8, Coupler7, Coupler8
        check(cranks <= members if variant == "passive" else not (cranks & members),
              variant + ": the passive chain's members present only with the chain")
        check(all(v == 0 for v in rest["point"]["displacement"][1]), "rest: zero displacement")

        at_b = [i for i, p in enumerate(rest["xyz"]) if math.hypot(p[0] - bx, p[1] - by) < 1e-12]
        check(len(at_b) == 1, "%s: one node at B, found %d" % (variant, len(at_b)))
        b = at_b[0]

        load = grids[variant + "_load.vtu"]
        u, rz = node_vector(load, "displacement", b), node_vector(load, "rotation", b)[2]
        d = fe["deflection"]
        scale = math.hypot(d["x_m"], d["y_m"])
        check(near(u[0], d["x_m"], scale) and near(u[1], d["y_m"], scale) and u[2] == 0,
              "%s: displacement at B %s, point --json %s" % (variant, u, d))
        if "theta_rad" in d:
            check(near(rz, d["theta_rad"], abs(d["theta_rad"])), variant + ": rotation at B")

        for j in range(k):
            g = grids["%s_mode_%d.vtu" % (variant, j + 1)]
            f = g["field"]["frequency_hz"][1][0]
            check(near(f, fe["frequencies_hz"][j], f, 1e-14),
                  "%s mode %d: %r Hz, point --json %r" % (variant, j + 1, f, fe["frequencies_hz"][j]))
            check(g["field"]["mode"][1] == [j + 1], "%s mode %d: field mode" % (variant, j + 1))
            disp = g["point"]["displacement"][1]
            top = max(abs(v) for v in disp)
            phi = fe["modes_at_B"][j]
            ub, rb = node_vector(g, "displacement", b), node_vector(g, "rotation", b)
            check(top > 0 and near(ub[0], phi[0], top) and near(ub[1], phi[1], top),
                  "%s mode %d at B: %s, point --json %s" % (variant, j + 1, ub[:2], phi[:2]))
            if len(phi) == 3:
                check(near(rb[2], phi[2], max(abs(v) for v in g["point"]["rotation"][1])),
                      "%s mode %d: rotation at B" % (variant, j + 1))

    # --variant restricts the files to one variant.
    one = os.path.join(scratch, "one")
    r = run(binary, "point", "120", "600", "--variant", "no_passive", "--vtu", one)
    check(r.returncode == 0 and sorted(f for f in os.listdir(one) if f.endswith(".pvd")) ==
          ["no_passive.pvd"], "--variant no_passive: only no_passive.pvd")
    check("ParaView collection: " in r.stdout, "the text report names the collection")

    print("OK: %d checks on %s" % (checks, out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
