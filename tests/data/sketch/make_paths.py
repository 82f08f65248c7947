#!/usr/bin/env python3
"""Writes the sketch mode's scripted path files (device metres, t_s,x_m,y_m,z_m) and prints
for each the alternating over/under choices in the order the pen meets its crossings.

  trefoil.csv:     x = sin t + 2 sin 2t, y = cos t - 2 cos 2t (3 crossings)
  figure_eight.csv: x = (2 + cos 2t) cos 3t, y = (2 + cos 2t) sin 3t (4 crossings)

Each path hovers above the sketch plane (z = +1 cm), goes down to 5 mm below it (the
contact force holds the hand on it), draws the shadow once round, back to its start (the
stroke closes there) and lifts.
"""
import math

SCALE = 0.025  # m per curve unit
DRAW_S = 8.0


def shadow(kind, t):
    if kind == "trefoil":
        return math.sin(t) + 2 * math.sin(2 * t), math.cos(t) - 2 * math.cos(2 * t)
    r = 2 + math.cos(2 * t)
    return r * math.cos(3 * t), r * math.sin(3 * t)


def crossings_in_pen_order(kind, n=4000):
    pts = [shadow(kind, 2 * math.pi * i / n) for i in range(n)]
    events = []  # (position along the curve of the later passage, crossing id)
    def inter(a, b, c, d):
        den = (b[0] - a[0]) * (d[1] - c[1]) - (b[1] - a[1]) * (d[0] - c[0])
        if abs(den) < 1e-15:
            return False
        s = ((c[0] - a[0]) * (d[1] - c[1]) - (c[1] - a[1]) * (d[0] - c[0])) / den
        u = ((c[0] - a[0]) * (b[1] - a[1]) - (c[1] - a[1]) * (b[0] - a[0])) / den
        return 0 <= s < 1 and 0 <= u < 1
    found = []
    for i in range(n):
        for j in range(i + 2, n):
            if i == 0 and j == n - 1:
                continue
            if inter(pts[i], pts[(i + 1) % n], pts[j], pts[(j + 1) % n]):
                found.append((i, j))
    # passages along the curve; the choice is made at the later passage (j)
    passages = sorted([(i, k, 0) for k, (i, j) in enumerate(found)] + [(j, k, 1) for k, (i, j) in enumerate(found)])
    # alternating: passage number p along the curve is over when p is even
    over = {}
    for p, (_, k, later) in enumerate(passages):
        over[(k, later)] = p % 2 == 0
    later_order = sorted(found, key=lambda ij: ij[1])
    return "".join("o" if over[(found.index(ij), 1)] else "u" for ij in later_order)


def write(kind):
    lines = ["# t_s,x_m,y_m,z_m: the %s's shadow on the sketch plane (tests/data/sketch/make_paths.py)" % kind]
    x0, y0 = shadow(kind, 0)
    lines.append("0.0,%.6f,%.6f,0.010" % (SCALE * x0, SCALE * y0))
    lines.append("0.3,%.6f,%.6f,-0.005" % (SCALE * x0, SCALE * y0))
    steps = 800
    for i in range(1, steps + 1):
        t = 2 * math.pi * i / steps
        x, y = shadow(kind, t)
        lines.append("%.4f,%.6f,%.6f,-0.005" % (0.5 + DRAW_S * i / steps, SCALE * x, SCALE * y))
    lines.append("%.4f,%.6f,%.6f,-0.005" % (0.8 + DRAW_S, SCALE * x0, SCALE * y0))
    lines.append("%.4f,%.6f,%.6f,0.010" % (1.1 + DRAW_S, SCALE * x0, SCALE * y0))
    with open(kind + ".csv", "w") as f:
        f.write("\n".join(lines) + "\n")
    print(kind, "alternating choices:", crossings_in_pen_order(kind))


write("trefoil")
write("figure_eight")
