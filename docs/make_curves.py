"""Writes docs/curves.json, the batch README's picture draws (`hermite render
docs/curves.json -o docs/curves.png --size 800x450 --line-width 2`): a grid of closed
periodic loops, each a star of random radii, and waves under them. Deterministic."""

import json
import math
import random

random.seed(12)
splines = []
for row in range(3):
    for col in range(8):
        cx, cy = 1.2 + 2.2 * col, 5.6 - 2.0 * row
        n = random.randint(5, 11)
        lobes = random.randint(2, 5)
        points = []
        for i in range(n):
            a = 2 * math.pi * i / n
            r = 0.55 + 0.35 * math.cos(lobes * a + random.uniform(0, 0.6))
            points.append([round(cx + r * math.cos(a), 4), round(cy + r * math.sin(a), 4)])
        splines.append({"points": points, "end": "periodic",
                        "knots": "centripetal" if (row + col) % 2 else "chordal"})
for k in range(10):
    xs = [0.2 + 0.9 * i for i in range(20)]
    points = [[round(x, 4), round(-0.3 - 0.08 * k + 0.45 * math.sin(0.7 * x + 0.5 * k), 4)]
              for x in xs]
    splines.append({"points": points, "end": ["natural", "not-a-knot", "pchip"][k % 3]})
with open("docs/curves.json", "w") as f:
    json.dump({"splines": splines}, f, separators=(",", ":"))
    f.write("\n")
