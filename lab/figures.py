"""Fracture figures: the fracture map (paper Fig. 6), the rose diagram of micro-crack
normals, and stress–strain with the fracture degree (paper Fig. 5).

Figures are built on matplotlib.figure.Figure (no pyplot, no screen, the Agg canvas)
and written through brittle.atomic.save_figure; each function returns the Path written.
"""
from __future__ import annotations

import numpy as np
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure

from brittle import atomic, checks
from brittle.atomic import save_figure
from brittle.dem import indices
from brittle.dem.bonds import BROKEN_SHEAR, BROKEN_TENSILE

TENSILE_COLOUR, SHEAR_COLOUR = "red", "black"


def _arrays(**named):
    """Float arrays of one length (the first one's); InputError naming the odd one out."""
    out = [np.asarray(v, dtype=float).ravel() for v in named.values()]
    first = next(iter(named))
    for name, a in zip(named, out):
        if len(a) != len(out[0]):
            raise checks.InputError(f"{name} has length {len(a)}, allowed: the length of {first} ({len(out[0])})")
    return out


def fracture_map(path, px, py, r, x, y, mode, *, i=None, j=None, box=None, title=None,
                 dpi=200):
    """Particles as light-grey discs, breaks tensile red and shear black.

    With the particles (i, j) of each broken bond, a break is drawn as its crack face:
    a segment of the bond's width 2 r_s through (x, y), perpendicular to the bond
    normal; without them, as a marker at (x, y).
    """
    pxa, pya, ra = _arrays(px=px, py=py, r=r)
    xs, ys, m = _arrays(x=x, y=y, mode=mode)
    b = indices.box_of(box if box is not None else
                       (np.min(pxa - ra), np.min(pya - ra), np.max(pxa + ra), np.max(pya + ra)))
    aspect = (b[3] - b[1]) / (b[2] - b[0])
    fig = Figure(figsize=(5.5 / aspect + 1.5, 6.0) if aspect >= 1 else (6.0, 4.5 * aspect + 1.5))
    ax = fig.add_subplot()
    d = 2.0 * ra
    ax.add_collection(EllipseCollection(d, d, np.zeros_like(d), units="xy", offsets=np.column_stack((pxa, pya)),
                                        offset_transform=ax.transData, facecolors="0.85",
                                        edgecolors="0.7", linewidths=0.2))
    colours = np.where(m == BROKEN_TENSILE, TENSILE_COLOUR, SHEAR_COLOUR)
    if i is not None and j is not None:
        ii, jj = np.asarray(i, dtype=np.int64), np.asarray(j, dtype=np.int64)
        _arrays(x=xs, i=ii, j=jj)
        nx, ny = indices.bond_normals(ii, jj, pxa, pya)
        half = np.minimum(ra[ii], ra[jj])
        tx, ty = -ny * half, nx * half
        seg = np.stack((np.column_stack((xs - tx, ys - ty)), np.column_stack((xs + tx, ys + ty))), axis=1)
        ax.add_collection(LineCollection(seg, colors=colours, linewidths=1.0))
    else:
        ax.scatter(xs, ys, s=4.0, c=colours, linewidths=0)
    ax.set_xlim(b[0], b[2])
    ax.set_ylim(b[1], b[3])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    nt, ns = int(np.sum(m == BROKEN_TENSILE)), int(np.sum(m == BROKEN_SHEAR))
    ax.set_title(title or f"{nt} tensile (red), {ns} shear (black)", fontsize=9)
    fig.tight_layout()
    return atomic.save_figure(fig, path, dpi=dpi)


def rose_diagram(path, edges_deg, values, *, title=None, dpi=150):
    """Polar bar chart of a rose histogram over [0°, 180°) (dem.indices.rose), mirrored
    to 180–360° since n and −n are one orientation."""
    e, v = np.asarray(edges_deg, dtype=float), np.asarray(values, dtype=float)
    if len(e) < 2 or np.any(np.diff(e) <= 0) or len(v) != len(e) - 1:
        raise checks.InputError(f"edges_deg has {len(e)} entries for {len(v)} values, allowed: "
                                "ascending edges, one more than values")
    left = np.radians(np.concatenate((e[:-1], e[:-1] + 180.0)))
    width = np.radians(np.tile(np.diff(e), 2))
    fig = Figure(figsize=(4.0, 4.0))
    ax = fig.add_subplot(projection="polar")
    ax.bar(left, np.tile(v, 2), width=width, align="edge", color="tab:blue", edgecolor="k", linewidth=0.4)
    ax.set_yticklabels([])
    ax.set_title(title or "micro-crack normals", fontsize=9)
    fig.tight_layout()
    return atomic.save_figure(fig, path, dpi=dpi)


def stress_strain_degree(path, strain, stress, degree, *, tensile=None, shear=None,
                         title=None, dpi=150):
    """Axial stress [MPa] against axial strain [µε], with the fracture degree D [%] (and
    its tensile/shear parts if given) on a twin axis. Arrays in SI, one entry per sample."""
    e, s, d = _arrays(strain=strain, stress=stress, degree=degree)
    fig = Figure(figsize=(6.0, 4.0))
    ax = fig.add_subplot()
    ax.plot(e * 1e6, s / 1e6, "k-", label="stress")
    ax.set_xlabel("axial strain [µε]")
    ax.set_ylabel("axial stress [MPa]")
    ax2 = ax.twinx()
    ax2.plot(e * 1e6, d * 100, "b-", label="D")
    for name, part, style in (("tensile", tensile, "r--"), ("shear", shear, "k--")):
        if part is not None:
            ax2.plot(e * 1e6, _arrays(strain=e, **{name: part})[1] * 100, style, lw=0.8,
                     label=f"D {name}")
    ax2.set_ylabel("fracture degree D [%]")
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [ln.get_label() for ln in lines], loc="upper left", fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return atomic.save_figure(fig, path, dpi=dpi)


def finish(fig, axes, path, dpi=150):
    """Legend (small type) and grid on every axis of `axes`, tight layout, atomic write
    (brittle.atomic.save_figure); returns the Path written."""
    for ax in axes:
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path, dpi=dpi)
