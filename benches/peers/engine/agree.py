#!/usr/bin/env python3
"""Face-by-face agreement of voronet with voro++ on the same points (issue 13).

Usage: agree.py VORO_CELLS VORONET_CELLS_CSV VORONET_FACES_CSV LABEL

VORO_CELLS is the output of voro_cells.cc ("id volume n j1 a1 j2 a2 ..."); the two CSV files
are voronet tessellate's --cells and --faces outputs for the same points and box. For every
cell: the multiset of neighbours (seed ids; walls -1..-6 in both programs) must be equal, each
face area and the volume must agree to the relative tolerance below (voro++ computes in
floating point with its own tolerances; voronet's cells are exact up to the float rounding of
the vertex coordinates, 2^-36 of the distance from the seed at worst, docs/exactness.md).
A face found by one program only is reported with its area; it is tolerated only if that area
is below TINY x the cell's area (a face so small that voro++'s tolerance may drop or keep it).
Prints one line of figures; exit status 1 if some cell disagrees beyond the tolerances.
"""
import sys
from collections import defaultdict

REL_VOLUME = 1e-10 # |V_voro++ - V_voronet| <= REL_VOLUME x V_voronet
REL_AREA = 1e-10   # |A_voro++ - A_voronet| <= REL_AREA x (area of the cell) per face
TINY = 1e-9        # a face of one program only is tolerated below TINY x (area of the cell)


def read_voro(path):
    cells = {}
    for line in open(path):
        t = line.split()
        i, vol, n = int(t[0]), float(t[1]), int(t[2])
        faces = defaultdict(list)
        for k in range(n):
            faces[int(t[3 + 2 * k])].append(float(t[4 + 2 * k]))
        cells[i] = (vol, faces)
    return cells


def read_voronet(cells_csv, faces_csv):
    vol, area = {}, {}
    header = None
    for line in open(cells_csv):
        if line.startswith("#"):
            continue
        t = line.rstrip("\n").split(",")
        if header is None:
            header = t
            iv, ia = header.index("volume"), header.index("area")
            continue
        vol[int(t[0])] = float(t[iv])
        area[int(t[0])] = float(t[ia])
    faces = defaultdict(lambda: defaultdict(list))
    header = None
    for line in open(faces_csv):
        if line.startswith("#"):
            continue
        t = line.split(",", 8)
        if header is None:
            header = t
            io, ino, iar = header.index("owner"), header.index("neighbor"), header.index("area")
            continue
        o, nb, a = int(t[io]), int(t[ino]), float(t[iar])
        faces[o][nb].append(a)
        if nb >= 0:
            faces[nb][o].append(a)  # the neighbour's copy (also for a cell's own image)
    return vol, area, faces


def main():
    voro_path, cells_csv, faces_csv, label = sys.argv[1:5]
    voro = read_voro(voro_path)
    vol, area, faces = read_voronet(cells_csv, faces_csv)
    n = len(vol)
    bad = []
    worst_v = worst_a = 0.0
    one_sided = []  # (relative area, cell, neighbour, which program)
    nfaces = 0
    for i in range(n):
        if i not in voro:
            bad.append(f"cell {i}: not computed by voro++")
            continue
        vv, vf = voro[i]
        scale = area[i]
        rv = abs(vv - vol[i]) / vol[i]
        worst_v = max(worst_v, rv)
        if not rv <= REL_VOLUME:
            bad.append(f"cell {i}: volume {vol[i]!r} voronet, {vv!r} voro++ (rel {rv:.2e})")
        mine = faces[i]
        for j in set(mine) | set(vf):
            a, b = sorted(mine.get(j, [])), sorted(vf.get(j, []))
            for x, y in zip(a, b):
                nfaces += 1
                ra = abs(x - y) / scale
                worst_a = max(worst_a, ra)
                if not ra <= REL_AREA:
                    bad.append(f"cell {i}, neighbour {j}: area {x!r} voronet, {y!r} voro++")
            extra = [(x, "voronet") for x in a[len(b):]] + [(y, "voro++") for y in b[len(a):]]
            for x, who in extra:
                one_sided.append((x / scale, i, j, who))
                if not x / scale < TINY:
                    bad.append(f"cell {i}, neighbour {j}: face of area {x!r} in {who} only")
    tiny = [f for f in one_sided if f[0] < TINY]
    print(f"{label}: {n} cells, {nfaces} faces matched; neighbour lists identical in "
          f"{n - len({(c) for _, c, _, _ in one_sided})} cells; faces of one program only: "
          f"{len(one_sided)} ({len(tiny)} below {TINY:g} of the cell's area); max relative "
          f"volume difference {worst_v:.2e} (tolerance {REL_VOLUME:g}), max face area "
          f"difference {worst_a:.2e} of the cell's area (tolerance {REL_AREA:g}); "
          f"{'AGREE' if not bad else 'DISAGREE'}")
    for f in sorted(one_sided, reverse=True)[:5]:
        print(f"  one-sided face: cell {f[1]}, neighbour {f[2]}, {f[3]} only, area {f[0]:.2e} "
              "of the cell's")
    for b in bad[:20]:
        print("  " + b)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
