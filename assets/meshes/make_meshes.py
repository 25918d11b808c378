#!/usr/bin/env python3
"""Writes the small test meshes of assets/meshes/ (tests/engine/test_mesh_occluder.cpp):

  cube.obj        the unit cube [0, 1]^3 as 8 vertices and 6 quads (OpenMesh splits them)
  cube_open.obj   the same without its top face (z = 1): a mesh with a hole
  icosphere.off   the unit sphere as an icosahedron subdivided 3 times (1280 triangles)

All outward-facing (counter-clockwise seen from outside). Run from anywhere; deterministic.
"""
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))

CUBE_V = [(x, y, z) for z in (0, 1) for y in (0, 1) for x in (0, 1)]  # index = x + 2y + 4z
CUBE_F = {
    "bottom": (0, 2, 3, 1),  # z = 0, normal -z
    "top": (4, 5, 7, 6),     # z = 1, normal +z
    "front": (0, 1, 5, 4),   # y = 0, normal -y
    "back": (2, 6, 7, 3),    # y = 1, normal +y
    "left": (0, 4, 6, 2),    # x = 0, normal -x
    "right": (1, 3, 7, 5),   # x = 1, normal +x
}


def write_obj(path, faces, comment):
    with open(path, "w") as f:
        f.write(f"# {comment}\n")
        for v in CUBE_V:
            f.write("v %g %g %g\n" % v)
        for q in faces:
            f.write("f " + " ".join(str(i + 1) for i in q) + "\n")


def icosphere(levels):
    t = (1 + 5 ** 0.5) / 2
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
         (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    v = [tuple(c / math.sqrt(sum(x * x for x in p)) for c in p) for p in v]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
         (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
         (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(levels):
        cache = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                p = [(x + y) / 2 for x, y in zip(v[a], v[b])]
                n = math.sqrt(sum(x * x for x in p))
                v.append(tuple(x / n for x in p))
                cache[key] = len(v) - 1
            return cache[key]

        g = []
        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            g += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = g
    return v, f


def main():
    write_obj(os.path.join(HERE, "cube.obj"), CUBE_F.values(), "unit cube [0,1]^3, outward quads")
    write_obj(os.path.join(HERE, "cube_open.obj"), [q for k, q in CUBE_F.items() if k != "top"],
              "unit cube [0,1]^3 without its top face (a hole)")
    v, f = icosphere(3)
    with open(os.path.join(HERE, "icosphere.off"), "w") as out:
        out.write("OFF\n%d %d 0\n" % (len(v), len(f)))
        for p in v:
            out.write("%.17g %.17g %.17g\n" % p)
        for t in f:
            out.write("3 %d %d %d\n" % t)


if __name__ == "__main__":
    main()
