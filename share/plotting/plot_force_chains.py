#!/usr/bin/python3
"""Force chains of one snapshot, from the files `thicken export -format lammps` writes.

    /usr/bin/python3 share/plotting/plot_force_chains.py run.<k>.lammpstrj [out.png]

Draws the particles as discs in the sheared periodic cell and every contact as a line from
a particle to the nearest Lees-Edwards image of its partner, its width proportional to the
normal force (the thickest 2 % saturate); sliding contacts (at their Coulomb cap) in red.
Reads the LAMMPS dump and its .bonds dump-local file with the small parser below.
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection, PatchCollection  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402


def read_dump(path):
    """The box (xlo_bound, xhi_bound, xy, ylo, yhi) and the columns of one LAMMPS dump frame."""
    with open(path) as f:
        lines = f.read().splitlines()
    k = 0
    box, columns, rows = None, None, []
    while k < len(lines):
        if lines[k].startswith("ITEM: BOX BOUNDS"):
            x = [float(v) for v in lines[k + 1].split()]
            y = [float(v) for v in lines[k + 2].split()]
            box = (x[0], x[1], x[2], y[0], y[1])
            k += 4
        elif lines[k].startswith("ITEM: ATOMS") or lines[k].startswith("ITEM: ENTRIES"):
            columns = lines[k].split()[2:]
            rows = [line.split() for line in lines[k + 1:] if line.strip()]
            break
        else:
            k += 1
    data = np.array(rows, dtype=float).reshape(-1, len(columns))
    return box, {c: data[:, i] for i, c in enumerate(columns)}


def main(argv):
    dump = argv[1]
    out = argv[2] if len(argv) > 2 else dump.rsplit(".", 1)[0] + ".force_chains.png"
    box, atoms = read_dump(dump)
    _, bonds = read_dump(dump.rsplit(".", 1)[0] + ".bonds")
    xlo_b, xhi_b, xy, ylo, yhi = box
    lx = (xhi_b - max(0.0, xy)) - (xlo_b - min(0.0, xy))
    ly = yhi - ylo
    index = {int(i): k for k, i in enumerate(atoms["id"])}
    pos = np.column_stack([atoms["x"], atoms["y"]])
    segments, widths, colours = [], [], []
    fmax = np.quantile(bonds["fn"], 0.98) if len(bonds["fn"]) else 1.0
    for a, b, fn, sliding in zip(bonds["batom1"], bonds["batom2"], bonds["fn"], bonds["sliding"]):
        p, q = pos[index[int(a)]], pos[index[int(b)]].copy()
        dy = q[1] - p[1]
        shift = np.rint(dy / ly)
        q -= shift * np.array([xy, ly])  # Lees-Edwards image across y
        q[0] -= lx * np.rint((q[0] - p[0]) / lx)
        segments.append([p, q])
        widths.append(0.3 + 3.0 * min(fn / fmax, 1.0))
        colours.append("#c0392b" if sliding else "#1b2631")
    fig, ax = plt.subplots(figsize=(6, 6 * ly / lx + 0.3))
    discs = [Circle(tuple(c), r) for c, r in zip(pos, atoms["radius"])]
    ax.add_collection(PatchCollection(discs, facecolor="#d6eaf8", edgecolor="#85929e", linewidth=0.3))
    ax.add_collection(LineCollection(segments, linewidths=widths, colors=colours, capstyle="round"))
    ax.add_patch(Polygon([(0, 0), (lx, 0), (lx + xy, ly), (xy, ly)], closed=True, fill=False, linestyle="--",
                         edgecolor="0.4", linewidth=0.8))
    ax.set_xlim(min(0, xy) - 1, lx + max(0, xy) + 1)
    ax.set_ylim(-1, ly + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("x / a_s (flow)")
    ax.set_ylabel("y / a_s (gradient)")
    ax.set_title("contact network: line width ∝ normal force, red: sliding")
    fig.tight_layout()
    fig.savefig(out, dpi=150)
    print(f"{len(segments)} contacts -> {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
