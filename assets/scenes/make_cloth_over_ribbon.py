#!/usr/bin/env python3
"""Writes cloth_over_ribbon.cloth.4off: the cloth of cloth_over_ribbon.json, a sheet in
the plane y = -0.93, w = 0, x in [-0.3, 0.3], z in [-1, 1], resting inside the bottom of
the ribbon object's default loop (radius 1) without touching it (the loop is at
|x| >= 0.37 at that height). Grid 6 by 20 steps, u (x) fastest, two triangles a cell."""
NU, NV = 6, 20
X0, X1, Z0, Z1, Y = -0.3, 0.3, -1.0, 1.0, -0.93


def num(v):
    return repr(round(v, 12) + 0.0)


verts = [(X0 + (X1 - X0) * i / NU, Y, Z0 + (Z1 - Z0) * j / NV, 0.0) for j in range(NV + 1) for i in range(NU + 1)]
faces = []
for j in range(NV):
    for i in range(NU):
        a = j * (NU + 1) + i
        b, c, d = a + 1, a + NU + 1, a + NU + 2
        faces += [(a, b, d), (a, d, c)]
with open("cloth_over_ribbon.cloth.4off", "w") as f:
    f.write("4OFF\n%d %d 0\n" % (len(verts), len(faces)))
    for v in verts:
        f.write(" ".join(num(x) for x in v) + "\n")
    for t in faces:
        f.write("3 %d %d %d\n" % t)
