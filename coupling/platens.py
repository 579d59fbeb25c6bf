"""Platens as seen by the coupled loop: FE bodies (explicit or quasi-static) or rigid bodies.

All platens of a scene form one system of nodes with arrays shaped (3, nn) like the
particles' (rows x, y and an unused, fixed rotation), so dem's leapfrog update serves
them too. An FE platen contributes its mesh nodes (lumped mass, stiffness K); a rigid
platen contributes one node (the body: mass rho W h t, x fixed, y free or driven).
A face is the polyline facing the specimen; each face node is owned by a system node
(itself for FE, the body for rigid) and sits at X0 + (q - q0)[owner].
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from brittle import checks
from brittle.dem.layout import DIAG_SIZE, LEDGER_SIZE
from brittle.fem.platen import STEEL_E, STEEL_NU, STEEL_RHO, STEEL_THICKNESS, build_platen

MODELS = ("fe-dynamic", "fe-static", "rigid")
SIDES = ("bottom", "top")


# the platen's parameters a user may give (SI), the same for the Python API and scene files
RANGES = {"thickness": (1e-5, 10.0, "m"), "E": (1e6, 1e15, "Pa"), "nu": (-0.99, 0.499, ""),
          "rho": (1.0, 1e6, "kg/m^3"), "elements_along_width": (2, 100_000, "")}
FE_ONLY = ("E", "nu", "elements_along_width")  # a rigid platen has no elasticity and no mesh


@dataclass(frozen=True)
class PlatenSpec:
    """Steel platen defaults (docs/theory.md, 'Conventions'): as wide as the specimen, 2 cm thick. Models:
    'fe-dynamic' (explicit, lumped mass: the ledger closes), 'fe-static' (equilibrium by a
    Newton step after each particle step: cheaper per step for stiff platens, its ledger
    carries a loading-rate error), 'rigid' (a body of mass rho x thickness x width: it takes
    no E, nu or mesh, which stay None). Static solves use K whatever the model."""

    model: str = "fe-dynamic"
    thickness: float = STEEL_THICKNESS
    E: float | None = None      # FE platens: default steel STEEL_E
    nu: float | None = None     # FE platens: default STEEL_NU
    rho: float = STEEL_RHO
    elements_along_width: int | None = None  # FE mesh; None: about one element per 2 particle diameters

    def __post_init__(self):
        checks.choice("platen model", self.model, MODELS)
        if self.model == "rigid":
            given = [k for k in FE_ONLY if getattr(self, k) is not None]
            if given:
                raise checks.InputError(f"platen {', '.join(f'{k}={getattr(self, k)!r}' for k in given)}: not used "
                                        "by a rigid platen (a body of mass rho x thickness x width, no mesh); "
                                        "remove them")
        else:
            object.__setattr__(self, "E", STEEL_E if self.E is None else self.E)
            object.__setattr__(self, "nu", STEEL_NU if self.nu is None else self.nu)
        for k, (lo, hi, unit) in RANGES.items():
            v = getattr(self, k)
            if v is None:
                continue
            if k == "elements_along_width":
                checks.positive_int(k, v, minimum=lo)
            v = checks.finite(f"platen {k}", v)
            if not lo <= v <= hi:
                raise checks.InputError(f"platen {k}={v!r} is outside the allowed range [{lo:g}, {hi:g}] {unit}"
                                        .rstrip() + (" (values are SI)" if unit else ""))


@dataclass
class PlatenSystem:
    """Nodes of every platen (arrays (3, nn)), faces, loads and the FE stiffness."""

    model: str
    q0: np.ndarray
    m: np.ndarray
    fixed: np.ndarray
    fext0: np.ndarray                 # full applied nodal load (ramped by dem.kernels.integrate)
    K: sp.csr_matrix                  # 2 nn x 2 nn, DOF 2a + c (zero for rigid bodies)
    face_start: np.ndarray
    face_sign: np.ndarray
    fX0: np.ndarray                   # (2, nf) reference positions of the face nodes
    fowner: np.ndarray
    names: list = field(default_factory=list)
    node_slices: list = field(default_factory=list)
    top_face_nodes: np.ndarray = None  # nodes whose y carries the top load or velocity
    triangles: np.ndarray = None       # FE platens' elements (node ids of this system)

    def __post_init__(self):
        nn = self.q0.shape[1]
        self.q = self.q0.copy()
        self.v = np.zeros((3, nn))
        self.f = np.zeros((3, nn))
        self.fr = np.zeros((3, nn))
        self.vpres = np.zeros((3, nn))
        self.fb_prev = np.zeros((3, nn))
        self.dx_prev = np.zeros((3, nn))
        self.ledger = np.zeros(LEDGER_SIZE)
        self.diag = np.zeros(DIAG_SIZE)
        Kc = self.K.tocsr()
        self.K_arrays = (Kc.indptr.astype(np.int64), Kc.indices.astype(np.int64), Kc.data)

    @property
    def n(self) -> int:
        return self.q0.shape[1]

    @property
    def dynamic(self) -> bool:
        return self.model != "fe-static"

    @property
    def displacement(self) -> np.ndarray:
        return self.q - self.q0

    def faces(self):
        """(X (2, m), sign) per face in the current configuration (for contact search)."""
        X = self.fX0 + (self.q - self.q0)[:2, self.fowner]
        return [(X[:, a:b], s) for a, b, s in zip(self.face_start[:-1], self.face_start[1:], self.face_sign)]

    def strain_energy(self) -> float:
        u = self.displacement[:2].T.ravel()
        return 0.5 * float(u @ (self.K @ u))

    def total_face_force(self, name: str) -> np.ndarray:
        """Sum of the interface forces on a platen's nodes (x, y) at the last step."""
        sl = self.node_slices[self.names.index(name)]
        return self.f[:2, sl].sum(axis=1)


def _rigid(side, width, y_face, spec, t):
    """One body node at the platen's centroid; face: the straight edge facing the specimen."""
    h = spec.thickness
    yc = y_face - 0.5 * h if side == "bottom" else y_face + 0.5 * h
    mass = spec.rho * width * h * t
    q0 = np.array([[0.5 * width], [yc], [0.0]])
    m = np.array([[mass], [mass], [mass * (width ** 2 + h ** 2) / 12.0]])
    fixed = np.array([[True], [side == "bottom"], [True]])
    face = np.array([[0.0, width], [y_face, y_face]])
    return q0, m, fixed, sp.csr_matrix((2, 2)), face, np.zeros(2, np.int64), np.zeros(0, np.int64), None


def _fe(side, width, y_face, spec, t, n_el):
    """FE platen body from fem.platen: mesh nodes, lumped mass, stiffness, faces."""
    body = build_platen(width, spec.thickness, y_face, side, spec.E, spec.nu, spec.rho, t, n_along=n_el)
    nn = body.nodes.shape[0]
    q0 = np.zeros((3, nn))
    q0[:2] = body.nodes.T
    mass = body.mass.reshape(nn, 2).T
    m = np.vstack([mass, np.ones((1, nn))])
    fixed = np.zeros((3, nn), dtype=bool)
    fixed[2] = True
    fd = np.asarray(body.fixed_dofs, dtype=np.int64)
    fixed[fd % 2, fd // 2] = True
    face_nodes = np.asarray(body.contact_nodes, dtype=np.int64)
    load_nodes = np.asarray(body.load_face_nodes, dtype=np.int64) if side == "top" else None
    return q0, m, fixed, body.K, body.nodes[face_nodes].T.copy(), face_nodes, load_nodes, body


def build_platens(spec: PlatenSpec, width, y_bottom, y_top, thickness_t, *, load=("pressure", 0.0),
                  n_el=None) -> PlatenSystem:
    """Bottom platen (fixed: its bottom face for FE, the body for rigid) with its face at
    y_bottom and top platen with its face at y_top, loaded by ('pressure', p [Pa]) on its top
    face or driven by ('velocity', v [m/s], negative = downward)."""
    kind, value = load
    checks.choice("load", kind, ("pressure", "velocity"))
    parts = []
    for side, y in (("bottom", y_bottom), ("top", y_top)):
        if spec.model == "rigid":
            parts.append(_rigid(side, width, y, spec, thickness_t))
        else:
            parts.append(_fe(side, width, y, spec, thickness_t, n_el))
    q0s, ms, fixeds, Ks, faces, owners, slices = [], [], [], [], [], [], []
    offset = 0
    top_nodes = None
    fext0 = []
    triangles = []
    for side, (q0, m, fixed, K, face, owner, load_nodes, body) in zip(SIDES, parts):
        nn = q0.shape[1]
        fx = np.zeros((3, nn))
        if body is not None:
            triangles.append(body.triangles + offset)
        if side == "top":
            if spec.model == "rigid":
                load_nodes = np.array([0])
            if kind == "velocity":
                fixed[1, load_nodes] = True
            elif spec.model == "rigid":
                fx[1, 0] = -value * width * thickness_t
            else:
                fx[:2] = body.pressure_forces(value).reshape(nn, 2).T
            if spec.model != "rigid":  # pin one top-face node in x: no sideways drift
                fixed[0, load_nodes[np.argmin(abs(q0[0, load_nodes] - 0.5 * width))]] = True
            top_nodes = load_nodes + offset
        q0s.append(q0)
        ms.append(m)
        fixeds.append(fixed)
        Ks.append(K)
        fext0.append(fx)
        faces.append(face)
        owners.append(owner + offset)
        slices.append(slice(offset, offset + nn))
        offset += nn
    sizes = np.cumsum([0] + [f.shape[1] for f in faces])
    system = PlatenSystem(model=spec.model, q0=np.hstack(q0s), m=np.hstack(ms), fixed=np.hstack(fixeds),
                          fext0=np.hstack(fext0), K=sp.block_diag(Ks, format="csr"),
                          face_start=sizes.astype(np.int64), face_sign=np.array([1.0, -1.0]),
                          fX0=np.hstack(faces), fowner=np.concatenate(owners).astype(np.int64),
                          names=list(SIDES), node_slices=slices, top_face_nodes=top_nodes,
                          triangles=np.vstack(triangles) if triangles else None)
    if kind == "velocity":
        system.vpres[1, top_nodes] = value
    return system
