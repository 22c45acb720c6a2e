#!/usr/bin/env python3
"""Write a flat solid slab on an FCC lattice, (111) face up, as a pfsph particle CSV.

The slab has the cubic lattice's number density 1/dx^3 (so every particle keeps the mass
rho0 dx^3 and the wall's summation density stays that of a cubic-lattice wall), its top
layer's centres at y = top (default -dx/2, where the top layer of a cubic slab whose cells end
at y = 0 sits), and `layers` close-packed layers, a/sqrt(3) = 0.916 dx apart, below it.

Used in docs/validation.md ("Contact-angle hysteresis") to test whether the pinning of the
contact line comes from the cubic wall lattice: read the file with

    [[body]]
    name = "slab"
    shape = "file"
    file = "fcc111.csv"
    kind = "solid"
    material = "substrate"
    overlap = "keep"        # off the cubic lattice: several particles may share a cell

Usage: fcc_wall.py OUT.csv [--dx 5e-5] [--half-width 2e-3] [--layers 6] [--top Y]
                           [--material substrate]
"""
import argparse
import math


def fcc111_slab(dx, half_width, layers, top):
    a = 4.0 ** (1.0 / 3.0) * dx          # cubic FCC cell with 4 particles: density 1/dx^3
    nn = a / math.sqrt(2.0)              # nearest-neighbour distance in a (111) layer
    spacing = a / math.sqrt(3.0)         # distance between (111) layers
    a1 = (nn, 0.0)
    a2 = (nn / 2.0, nn * math.sqrt(3.0) / 2.0)
    shifts = [(0.0, 0.0), ((a1[0] + a2[0]) / 3, (a1[1] + a2[1]) / 3),
              (2 * (a1[0] + a2[0]) / 3, 2 * (a1[1] + a2[1]) / 3)]   # A, B, C stacking
    n = int(2 * half_width / nn) + 4
    out = []
    for layer in range(layers):
        y = top - layer * spacing
        sx, sz = shifts[layer % 3]
        for i in range(-2 * n, 2 * n):
            for k in range(-n, n):
                x = i * a1[0] + k * a2[0] + sx
                z = i * a1[1] + k * a2[1] + sz
                if -half_width <= x < half_width and -half_width <= z < half_width:
                    out.append((x, y, z))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out")
    ap.add_argument("--dx", type=float, default=5e-5)
    ap.add_argument("--half-width", type=float, default=2e-3)
    ap.add_argument("--layers", type=int, default=6)
    ap.add_argument("--top", type=float, default=None, help="y of the top layer (default -dx/2)")
    ap.add_argument("--material", default="substrate")
    args = ap.parse_args()
    if args.dx <= 0 or args.half_width <= 0 or args.layers < 1:
        ap.error("dx and half-width must be > 0 and layers >= 1")
    top = -0.5 * args.dx if args.top is None else args.top
    pts = fcc111_slab(args.dx, args.half_width, args.layers, top)
    with open(args.out, "w") as f:
        f.write("x,y,z,type\n")
        for x, y, z in pts:
            f.write(f"{x!r},{y!r},{z!r},{args.material}\n")
    depth = (args.layers - 1) * 4.0 ** (1.0 / 3.0) / math.sqrt(3.0) + 0.5
    print(f"{args.out}: {len(pts)} particles in {args.layers} layers, "
          f"{depth:.2f} dx from the bottom layer's centres to y = top + dx/2")


if __name__ == "__main__":
    main()
