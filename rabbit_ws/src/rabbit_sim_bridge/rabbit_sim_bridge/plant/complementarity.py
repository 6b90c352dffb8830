"""The contact-mode problem of rigid ground with Coulomb friction, solved by enumeration.

Each foot on the ground is, at one instant, in one of the modes of :mod:`.contact`:
``STICK``, ``SLIDE`` (direction s = +1 forward / -1 backward) or ``FREE``. With the
Delassus operator A = E D^-1 E^T (4 x 4, rows (x, z) of the left then the right foot)
the feet's accelerations are affine in the ground forces F (rows (F_T, F_N) per foot):

    a = c + A F,        c = E D^-1 (Gamma - C qd - G) + Edot qd.

A mode is *consistent* (the acceleration-level complementarity problem, seed
"Seven-DOF Model": F_N >= 0, |F_T| <= mu F_N, "dynamic friction" when the cone is
violated) when, solving its equalities,

* STICK:           a = 0,            F_N >= 0 and |F_T| <= mu F_N;
* SLIDE s, moving:  a_z = 0, F_T = -mu s F_N,   F_N >= 0 (the foot moves in direction s);
* SLIDE s, at rest: the same and s a_x >= 0 (slip onset: the foot starts moving the way
  friction opposes);
* FREE (released):  F = 0,            a_z >= 0.

A foot at rest (sticking, or a sliding foot whose velocity has reached zero) may take
any of the four; a foot that slides with velocity sign s only SLIDE s or FREE.

With Coulomb friction the problem may have several consistent modes or none
(Painleve's paradoxes; the effective normal mass E_z D^-1 (E_z - mu s E_x)^T of a sliding
foot can be negative). The plant resolves them by documented rules:

* Several (:func:`choose`): the mode asked for (the current one, or the one an event
  points to) if it is consistent; otherwise the consistent mode that changes the fewest
  feet, then the one with the most contact (stick before slide before free, left foot
  first). Rigid-body theory does not single one out; this rule keeps contact as it is
  for as long as the complementarity conditions allow it and never lifts or slips a
  foot spontaneously.
* None: a *tangential impact* (Genot & Brogliato 1999, "New results on Painleve
  paradoxes"; Stewart 2000): the sliding feet's motion is stopped by an impulse, found
  from the velocity-level complementarity problem (:func:`velocity_modes`: the same
  modes on the foot velocities u+ = u- + A P, with impulses P) -- the solution that
  dissipates most. Every solution of that problem dissipates: the change of kinetic
  energy is u+ . P - 1/2 P^T A P <= 0. For a single sliding foot in Painleve's jam the
  sticking impulse -A^-1 u- is the one with P != 0 and it lies inside the cone exactly
  when the paradox holds (mu s A_xz > A_zz), so the jam always ends there.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

from rabbit_description.linalg import solve
from rabbit_sim_bridge.plant.contact import ContactMode, FootMode

# The choices of a foot: (mode, slide direction).
_AT_REST = ((FootMode.STICK, 0), (FootMode.SLIDE, 1), (FootMode.SLIDE, -1), (FootMode.FREE, 0))
_CONTACT_RANK = {FootMode.STICK: 0, FootMode.SLIDE: 1, FootMode.FREE: 2}


@dataclass(frozen=True)
class Tolerances:
    """Slack of the consistency checks (the located events leave forces and accelerations
    a hair off zero)."""

    force_n: float = 1e-3          # on F_N >= 0 and |F_T| <= mu F_N [N]
    impulse_ns: float = 1e-9       # the same on impulses P [N s] (velocity level)
    accel_mps2: float = 1e-4       # on a_z >= 0 (released) and s a_x >= 0 (slip onset) [m/s^2]
    velocity_mps: float = 1e-6     # a sliding foot slower than this is at rest [m/s]
    # A foot at the ground that leaves an impact (or arrives) slower than this rests on it: it joins the
    # contact set of the acceleration-level problem instead of flying off (this ends the Zeno sequences of
    # ever smaller impacts a plastic double support can produce) [m/s].
    rest_mps: float = 1e-4


@dataclass(frozen=True)
class Candidate:
    """One mode's solution: forces (2, 2) rows (F_T, F_N) (impulses at velocity level), the feet's
    accelerations (velocities) (2, 2) rows (x, z), and what, if anything, makes it inconsistent."""

    mode: ContactMode
    forces: np.ndarray
    motion: np.ndarray
    violations: tuple[str, ...]

    @property
    def consistent(self) -> bool:
        return not self.violations


_OPTIONS: dict = {}   # foot_options' answers: a few dozen keys at most (2 feet, 4 modes, 3 slide signs)


def foot_options(grounded: Iterable[int], moving: Sequence[int], current: ContactMode) -> tuple[ContactMode, ...]:
    """Every mode the feet ``grounded`` may take; ``moving[leg]`` is the sign of a sliding foot's
    velocity (0 at rest). Feet not grounded stay as in ``current`` (FREE, in the air).

    The same arguments give the same (frozen, shared) modes: built once, then looked up (building
    the 16 of two feet at rest took ~45 us, at every touchdown and contact change)."""
    grounded = tuple(grounded)
    key = (grounded, tuple(moving), current.feet, current.slide_dir)
    got = _OPTIONS.get(key)
    if got is None:
        got = _OPTIONS[key] = _foot_options(grounded, moving, current)
    return got


def _foot_options(grounded: tuple, moving: Sequence[int], current: ContactMode) -> tuple[ContactMode, ...]:
    per_foot = []
    for leg in (0, 1):
        if leg not in grounded:
            per_foot.append(((current.feet[leg], current.slide_dir[leg]),))
        elif moving[leg]:
            per_foot.append(((FootMode.SLIDE, moving[leg]), (FootMode.FREE, 0)))
        else:
            per_foot.append(_AT_REST)
    return tuple(ContactMode((a[0], b[0]), (a[1], b[1])) for a, b in itertools.product(*per_foot))


def _solve(A: np.ndarray, c: np.ndarray, mode: ContactMode, grounded: Sequence[int], mu: float
           ) -> tuple[np.ndarray, np.ndarray] | None:
    """F (4,) and a = c + A F (4,) of ``mode``'s equalities; None if they are singular."""
    cols, rows = [], []
    for leg in grounded:
        foot = mode.feet[leg]
        ix, iz = 2 * leg, 2 * leg + 1
        if foot is FootMode.STICK:
            for k in (ix, iz):
                g = np.zeros(4)
                g[k] = 1.0
                cols.append(g)
            rows += [ix, iz]
        elif foot is FootMode.SLIDE:
            g = np.zeros(4)
            g[iz], g[ix] = 1.0, -mu * mode.slide_dir[leg]
            cols.append(g)
            rows.append(iz)
    F = np.zeros(4)
    if cols:
        G = np.array(cols).T                     # (4, n): unknowns -> forces
        K = A[rows] @ G
        try:
            x = solve(K, -c[rows])
        except np.linalg.LinAlgError:
            return None
        if not np.all(np.isfinite(x)):
            return None
        F = G @ x
    return F, c + A @ F


def evaluate(A: np.ndarray, c: np.ndarray, mode: ContactMode, grounded: Sequence[int], moving: Sequence[int],
             mu: float, tol: Tolerances, *, velocity_level: bool = False) -> Candidate:
    """Solve ``mode`` and check its complementarity conditions.

    At acceleration level ``c`` is the feet's acceleration without ground forces and F are
    forces; at velocity level (``velocity_level``) ``c`` is the feet's velocity before an
    impulse P, and the checks are on P and the velocity after it (slide: s u+_x >= 0).
    """
    solved = _solve(A, c, mode, grounded, mu)
    if solved is None:
        return Candidate(mode, np.zeros((2, 2)), np.zeros((2, 2)), ("singular",))
    F, a = solved
    bad = []
    f_tol = tol.impulse_ns if velocity_level else tol.force_n
    a_tol = tol.velocity_mps if velocity_level else tol.accel_mps2
    for leg in grounded:
        f_t, f_n = F[2 * leg], F[2 * leg + 1]
        a_x, a_z = a[2 * leg], a[2 * leg + 1]
        foot = mode.feet[leg]
        name = ("left", "right")[leg]
        if foot is FootMode.FREE:
            if a_z < -a_tol:
                bad.append(f"{name} released but {'moving' if velocity_level else 'accelerating'} down")
            continue
        if f_n < -f_tol:
            bad.append(f"{name} pulled (F_N < 0)")
        if foot is FootMode.STICK and abs(f_t) > mu * f_n + f_tol:
            bad.append(f"{name} outside the friction cone")
        if foot is FootMode.SLIDE and (velocity_level or not moving[leg]) and mode.slide_dir[leg] * a_x < -a_tol:
            bad.append(f"{name} would slide against its friction")
    return Candidate(mode, F.reshape(2, 2), a.reshape(2, 2), tuple(bad))


def solve_and_choose(A: np.ndarray, c: np.ndarray, grounded: Sequence[int], moving: Sequence[int],
                     current: ContactMode, reference: ContactMode, mu: float, tol: Tolerances, *,
                     velocity_level: bool = False) -> tuple[Candidate | None, list[Candidate]]:
    """The rule's pick (:func:`choose`) among the modes of ``foot_options(grounded, moving, current)``,
    and the candidates solved for it. :func:`choose` takes ``reference`` whenever it is consistent,
    whatever the others give, so it is solved first and alone; only when it is not are the others
    solved (then every mode, in enumeration order: what a caller reports or falls back on). At a
    touchdown that is 1 of 16 problems instead of all of them (~1.3 ms of a ~2 ms impact step)."""
    modes = foot_options(grounded, moving, current)
    first = None
    if reference in modes:
        first = evaluate(A, c, reference, grounded, moving, mu, tol, velocity_level=velocity_level)
        if first.consistent:
            return first, [first]
    candidates = [first if first is not None and m == reference
                  else evaluate(A, c, m, grounded, moving, mu, tol, velocity_level=velocity_level) for m in modes]
    return choose(candidates, reference), candidates


def changed_feet(a: ContactMode, b: ContactMode) -> int:
    return sum(1 for leg in (0, 1) if (a.feet[leg], a.slide_dir[leg]) != (b.feet[leg], b.slide_dir[leg]))


def choose(candidates: Sequence[Candidate], reference: ContactMode) -> Candidate | None:
    """The consistent candidate the rule picks: ``reference`` itself if consistent, else the fewest feet
    changed from it, then the most contact; None if none is consistent."""
    ok = [c for c in candidates if c.consistent]
    if not ok:
        return None
    for c in ok:
        if c.mode == reference:
            return c

    def key(c: Candidate) -> tuple:
        return (changed_feet(c.mode, reference), sum(_CONTACT_RANK[f] for f in c.mode.feet),
                tuple(_CONTACT_RANK[f] for f in c.mode.feet))
    return min(ok, key=key)  # min keeps the first of equals: enumeration order (stick, slide +, slide -, free)


def velocity_modes(A: np.ndarray, u_minus: np.ndarray, grounded: Sequence[int], current: ContactMode, mu: float,
                   tol: Tolerances) -> list[Candidate]:
    """Consistent solutions of the velocity-level problem (a plastic impact with Coulomb friction) of the
    feet ``grounded`` moving at ``u_minus`` (4,), each with its impulses (2, 2) and velocities after."""
    out = []
    for mode in foot_options(grounded, (0, 0), current):
        cand = evaluate(A, u_minus, mode, grounded, (0, 0), mu, tol, velocity_level=True)
        if cand.consistent:
            out.append(cand)
    return out


def dissipation_j(candidate: Candidate, A: np.ndarray) -> float:
    """Kinetic energy an impulse removes [J]: 1/2 P^T A P - u+ . P (>= 0 for a consistent one)."""
    P = candidate.forces.reshape(4)
    return float(0.5 * P @ A @ P - candidate.motion.reshape(4) @ P)
