"""The DEM integrated exactly between contact events: no time step (law A, Walton-Braun).

Between events every contact is on a fixed branch of law A (``tapcore.contact``): open
(``OPEN``), loading on the ``K1`` line (``LOAD``), on the ``K2`` line from ``a_res``
(``UNLOAD``), or inside the residual overlap with no force (``FREE_H``).  The column then obeys
``m xi'' = -K xi + b - m g + k_0 y0(t) e_1`` (eq. 2) in the displacements ``xi_i = y_i - (r + i d)``
from the touching lattice, with ``K`` tridiagonal.  Spheres joined by force-carrying contacts form
*clusters* that move independently until an event at one of their contacts:

- a cluster on the floor: modes of its ``K`` (``tapcore.tridiag``), its static sag under gravity,
  and during a pulse the particular response ``P sin(omega u)`` to the floor (eq. 1);
- a free cluster: its mass centre falls as a parabola and its internal modes oscillate about
  the configuration in which every contact sits at its offset (no internal stress in free fall).

So every overlap is a quadratic plus sinusoids in the time since the last event, and its next
event is the first root of one of these closed forms (``tapcore.roots``, which never skips a
crossing deeper than its tolerance).  The events of a contact (those of ``reduced_exact``):

- ``OPEN``: the overlap reaching zero from below (onset);
- ``LOAD``: the overlap rate reaching zero (the turn, where ``a_max`` is set and the loss
  ``(1 - K1/K2) K1 (a_max^2 - a_start^2)/2`` booked), the penalty's onset ``PENALTY_ONSET L``
  (``L`` the centre distance at which the spheres meet; with the penalty off, ``L`` itself), and
  a guard at ``a_start`` (the overlap where the loading began) for a turn within round-off;
- ``UNLOAD``: reaching ``a_max`` again (reload) or ``a_res`` (the force vanishes);
- ``FREE_H``: reaching ``a_res`` again, or zero (the contact opens and forgets ``a_max``);
- the floor's velocity jumps are segment ends, as in the Verlet DEM.

Of each pair of opposite switches one sits ``3 tol`` beyond its nominal threshold on the far side
(``tol`` the event function's round-off tolerance): a piece then starts clearly on the near side
of the threshold that ends it, so round-off cannot bounce an event back and forth, and a contact
that turns back at once is caught after a ``3 tol`` excursion.  The onset and the end of the force
stay at their nominal thresholds, where law A's force is continuous; the bands sit at reload,
resumption and the guard, where the force jumps by ``K 3 tol`` (a relative ~1e-15 of the
contact's force, below what the tangent dynamics resolve; they take law A's continuous force).
The penalty has no closed form: reaching its onset raises ``SimulationError`` (use the Verlet
integrator there).

Only what an event touches is recomputed: the clusters of the two spheres of its contact are
evaluated at the event, re-formed and re-projected, and the predictions of their contacts and of
the two bounding contacts are searched again, each only up to the earliest event already known
among the contacts that share its clusters (a search that reaches that bound leaves a
``CHECK`` there, resumed if nothing earlier happens).  Decompositions are cached per branch
pattern.  A resting column whose contacts stay on their branches is one oscillator whose events
are proved impossible at once (``roots.out_of_range``): its rest window costs no events.

Tangent dynamics ride on the same closed forms: columns ``1..`` of the state arrays are
perturbations ``(dxi, dv)`` with ``da_max`` per contact.  Law A's force is continuous across every
branch switch, so the vector field is continuous and the jump (saltation) matrix of every event
is the identity; the perturbation of the flow comes from the branches' different Jacobians and
from ``a_max``: set at a turn, ``da_max = dalpha`` there (``alpha' = 0``, so the event time's shift
does not enter), and on the ``K2`` line ``a_res = a_max (1 - K1/K2)`` shifts the static
configuration by ``(1 - K1/K2) da_max``.  Opening forgets it (``da_max = 0``).

Energy: ``E = sum m (v^2/2 + g xi) + recoverable elastic energy``, the loss booked at turns, the
floor's work ``int F_0 v_0 dt`` integrated in closed form (products of sinusoids), so the residual
``E - E_0 + D - W`` checks the closed forms independently.

Bounds: ``MAX_EVENTS_PER_SEGMENT`` events (then ``SimulationError`` names the contact with the most
events and the time), each search within ``roots``' bounds, each decomposition within
``tridiag.MAX_ITER`` sweeps per eigenvalue.

This module is one numba kernel over ~800 lines: the event loop, the clusters' closed forms, the
cache and the floor work share the kernel's array layout and are compiled together.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import roots
from .contact import LAW_WB, elastic_energy
from .tridiag import tql2

OPEN, LOAD, UNLOAD, FREE_H = 0, 1, 2, 3
BRANCH_NAMES = ("open", "load", "unload", "free-residual")

#: Event codes stored per contact besides the event's index: resume the search / none left.
CHECK, IDLE = -1, -2

#: Events allowed in one segment (pulse or rest) before the run is declared a storm.
MAX_EVENTS_PER_SEGMENT = 5_000_000

#: Weight of the terms that cancelled in forming an event function (relative to the function's
#: own terms) in its tolerance: their round-off is ~1e-16 of them, ``roots.TOL * ROUND_OFF``
#: leaves a margin of ten.
ROUND_OFF = 0.01

#: Events processed per kernel call: the granularity of NaN checks and impact flushes.
CHUNK_EVENTS = 200_000

#: 0 and 1 as int64 arguments: numba compiles a callee once more for each literal int it is
#: passed, so the kernel passes these instead.
ZERO, ONE = np.int64(0), np.int64(1)

# Layout of the constants vector.
(C_M, C_G, C_K1, C_K2F, C_K2P, C_A, C_OM, C_XLIMF, C_XLIMP, C_R, C_D, C_HALF,
 C_VTOL) = range(13)
N_CONST = 13

# Statuses of the kernel calls.
ST_DONE, ST_CHUNK, ST_FULL, ST_LIMIT, ST_STORM, ST_STALLED, ST_RESONANT, ST_EIGEN = range(8)

# Layout of the accumulators.
(A_WORK, A_WORK_ABS, A_DISS, A_MAXA, A_EVENTS, A_CHECKS, A_HITS, A_MISSES) = range(8)
N_ACC = 8


# ----------------------------------------------------------------------------- contact laws
@njit(cache=True, nogil=True)
def _k2(c, cst):
    return cst[C_K2F] if c == 0 else cst[C_K2P]


@njit(cache=True, nogil=True)
def _stiffness(c, b, cst):
    if b == LOAD:
        return cst[C_K1]
    if b == UNLOAD:
        return _k2(c, cst)
    return 0.0


@njit(cache=True, nogil=True)
def _ares(c, amax_c, cst):
    return amax_c * (1.0 - cst[C_K1] / _k2(c, cst))


@njit(cache=True, nogil=True)
def _offset(c, b, amax_c, cst):
    return _ares(c, amax_c, cst) if b == UNLOAD else 0.0


@njit(cache=True, nogil=True)
def _forceful(b):
    return b == LOAD or b == UNLOAD


# ----------------------------------------------------------------------------- decompositions
@njit(cache=True, nogil=True)
def _slot(lo, hi, att, br, CA, cst, WK):
    """The cache slot holding the modes of cluster ``[lo, hi]`` (computed on a miss).

    Returns ``(slot, status)``; the key is the pattern of branches, not the position, so equal
    free clusters anywhere in the column share it."""
    kkey, kw, kphi, kpf, ksum, kres = CA
    S = kkey.shape[0]
    n = hi - lo + 1
    first = lo if att else lo + 1
    h = (2 * n + att) % 1_000_003
    for c in range(first, hi + 1):
        h = (h * 131 + br[c]) % 1_000_003
    slot = h % S
    if kkey[slot, 0] == 2 * n + att:
        same = True
        for j in range(hi + 1 - first):
            if kkey[slot, 1 + j] != br[first + j]:
                same = False
                break
        if same:
            return slot, ST_DONE, True
    D, E, V = WK[6], WK[7], WK[8]
    m = cst[C_M]
    for j in range(n):
        i = lo + j
        dj = 0.0
        if j > 0 or att:
            dj += _stiffness(i, br[i], cst)
        if j < n - 1:
            kc = _stiffness(i + 1, br[i + 1], cst)
            dj += kc
            E[j] = -kc / m
        D[j] = dj / m
    if not tql2(n, D, E, V):
        kkey[slot, 0] = -1
        return slot, ST_EIGEN, False
    k0 = 0 if att else 1
    nm = n - k0
    for k in range(nm):
        wsq = D[k + k0]
        if wsq <= 0.0:
            kkey[slot, 0] = -1
            return slot, ST_EIGEN, False
        kw[slot, k] = math.sqrt(wsq)
        s = 0.0
        for j in range(n):
            kphi[slot, j, k] = V[j, k + k0]
            s += V[j, k + k0]
        ksum[slot, k] = s
    kres[slot] = 0
    for j in range(n):
        kpf[slot, j] = 0.0
    if att:
        om2 = cst[C_OM] * cst[C_OM]
        drive = _stiffness(ZERO, br[0], cst) * cst[C_A] / m
        for k in range(nm):
            wsq = kw[slot, k] * kw[slot, k]
            den = wsq - om2
            if abs(den) <= 1e-9 * wsq:
                kres[slot] = 1
                continue
            coef = kphi[slot, 0, k] * drive / den
            for j in range(n):
                kpf[slot, j] += kphi[slot, j, k] * coef
    kkey[slot, 0] = 2 * n + att
    for j in range(hi + 1 - first):
        kkey[slot, 1 + j] = br[first + j]
    return slot, ST_DONE, False


# ----------------------------------------------------------------------------- clusters
@njit(cache=True, nogil=True)
def _build(lo, hi, t, pulse, XS, VS, ST, CL, CA, cst, WK, acc):
    """Make ``[lo, hi]`` a cluster whose closed form starts at ``t`` from the spheres' states
    ``XS``, ``VS`` (all columns); returns a status."""
    br, amax, tam = ST[0], ST[1], ST[3]
    head, chi, catt, ct0, cnm, cw, camp, cbmp, csum, crp0, crp1, phi, ys, pf = CL
    _kkey, kw, kphi, kpf, ksum, kres = CA
    att = 1 if (lo == 0 and _forceful(br[0])) else 0
    n = hi - lo + 1
    slot, status, hit = _slot(lo, hi, att, br, CA, cst, WK)
    if status != ST_DONE:
        return status
    acc[A_HITS if hit else A_MISSES] += 1.0
    if att and pulse and kres[slot]:
        return ST_RESONANT
    nm = n if att else n - 1
    ncol = XS.shape[1]
    for i in range(lo, hi + 1):
        head[i] = lo
        pf[i] = kpf[slot, i - lo] if (att and pulse) else 0.0
        for k in range(nm):
            phi[i, k] = kphi[slot, i - lo, k]
    chi[lo], catt[lo], ct0[lo], cnm[lo] = hi, att, t, nm
    for k in range(nm):
        cw[lo, k] = kw[slot, k]
        csum[lo, k] = ksum[slot, k]
    m, g = cst[C_M], cst[C_G]
    z, zd = WK[9], WK[10]
    fs, fc = math.sin(cst[C_OM] * t), cst[C_OM] * math.cos(cst[C_OM] * t)
    for col in range(ncol):
        # static configuration: each contact at its offset plus the weight it carries
        x = 0.0
        first = 0 if att else lo + 1
        if not att:
            ys[lo, col] = 0.0
        for c in range(first, hi + 1):
            b = br[c]
            if col == 0:
                al = _offset(c, b, amax[c], cst)
                if att:
                    al += (hi - c + 1) * m * g / _stiffness(c, b, cst)
            else:
                al = (1.0 - cst[C_K1] / _k2(c, cst)) * tam[c, col] if b == UNLOAD else 0.0
            x -= al
            ys[c, col] = x
        if not att:
            mean = 0.0
            for i in range(lo, hi + 1):
                mean += ys[i, col]
            mean /= n
            for i in range(lo, hi + 1):
                ys[i, col] -= mean
        for j in range(n):
            i = lo + j
            z[j] = XS[i, col] - ys[i, col]
            zd[j] = VS[i, col]
            if col == 0 and pf[i] != 0.0:
                z[j] -= pf[i] * fs
                zd[j] -= pf[i] * fc
        if not att:
            p0 = 0.0
            p1 = 0.0
            for j in range(n):
                p0 += z[j]
                p1 += zd[j]
            p0 /= n
            p1 /= n
            for j in range(n):
                z[j] -= p0
                zd[j] -= p1
            crp0[lo, col], crp1[lo, col] = p0, p1
        for k in range(nm):
            qa = 0.0
            qb = 0.0
            for j in range(n):
                qa += phi[lo + j, k] * z[j]
                qb += phi[lo + j, k] * zd[j]
            camp[lo, k, col] = qa
            cbmp[lo, k, col] = qb / cw[lo, k]
    return ST_DONE


@njit(cache=True, nogil=True)
def _evaluate(lo, t, ncol, XS, VS, CL, cst, WK):
    """Write the states of the spheres of cluster ``lo`` at ``t`` (columns ``< ncol``)."""
    _head, chi, catt, ct0, cnm, cw, camp, cbmp, _csum, crp0, crp1, phi, ys, pf = CL
    hi, nm = chi[lo], cnm[lo]
    tau = t - ct0[lo]
    cs, sn = WK[11], WK[12]
    for k in range(nm):
        cs[k] = math.cos(cw[lo, k] * tau)
        sn[k] = math.sin(cw[lo, k] * tau)
    om = cst[C_OM]
    fs, fc = math.sin(om * t), om * math.cos(om * t)
    free = catt[lo] == 0
    for col in range(ncol):
        g0 = cst[C_G] if col == 0 else 0.0
        for i in range(lo, hi + 1):
            x = ys[i, col]
            v = 0.0
            for k in range(nm):
                a, b = camp[lo, k, col], cbmp[lo, k, col]
                x += phi[i, k] * (a * cs[k] + b * sn[k])
                v += phi[i, k] * cw[lo, k] * (b * cs[k] - a * sn[k])
            if free:
                x += crp0[lo, col] + tau * (crp1[lo, col] - 0.5 * g0 * tau)
                v += crp1[lo, col] - g0 * tau
            if col == 0 and pf[i] != 0.0:
                x += pf[i] * fs
                v += pf[i] * fc
            XS[i, col] = x
            VS[i, col] = v


@njit(cache=True, nogil=True)
def _cluster_sum(lo, t, CL, cst):
    """``sum xi_i`` over cluster ``lo`` at ``t`` (the state column)."""
    _head, chi, catt, ct0, cnm, cw, camp, cbmp, csum, crp0, crp1, _phi, ys, pf = CL
    hi, nm = chi[lo], cnm[lo]
    tau = t - ct0[lo]
    s = 0.0
    spf = 0.0
    for i in range(lo, hi + 1):
        s += ys[i, 0]
        spf += pf[i]
    for k in range(nm):
        w = cw[lo, k]
        s += csum[lo, k] * (camp[lo, k, 0] * math.cos(w * tau) + cbmp[lo, k, 0] * math.sin(w * tau))
    if catt[lo] == 0:
        s += (hi - lo + 1) * (crp0[lo, 0] + tau * (crp1[lo, 0] - 0.5 * cst[C_G] * tau))
    if spf != 0.0:
        s += spf * math.sin(cst[C_OM] * t)
    return s


# ----------------------------------------------------------------------------- event search
@njit(cache=True, nogil=True)
def _add_sphere(j, sg, t, CL, cst, poly, freq, ca, sb, nt, extra):
    """Add ``sg xi_j`` (from ``t``) to the layout; returns the new term count.
    ``extra`` accumulates the forcing term (0, 1) and the cancelled magnitudes (2, 3)."""
    head, _chi, catt, ct0, cnm, cw, camp, cbmp, _csum, crp0, crp1, phi, ys, pf = CL
    lo = head[j]
    dl = t - ct0[lo]
    poly[0] += sg * ys[j, 0]
    # a state handed over as positions y = lattice + xi carries the lattice's round-off
    extra[2] += abs(ys[j, 0]) + cst[C_R] + j * cst[C_D]
    if catt[lo] == 0:
        g = cst[C_G]
        r0 = crp0[lo, 0] + dl * (crp1[lo, 0] - 0.5 * g * dl)
        r1 = crp1[lo, 0] - g * dl
        poly[0] += sg * r0
        poly[1] += sg * r1
        poly[2] -= sg * 0.5 * g
        extra[2] += abs(r0)
        extra[3] += abs(r1)
    if pf[j] != 0.0:
        om = cst[C_OM]
        extra[0] += sg * pf[j] * math.sin(om * t)
        extra[1] += sg * pf[j] * math.cos(om * t)
        extra[2] += abs(pf[j])
        extra[3] += abs(pf[j]) * om
    for k in range(cnm[lo]):
        w = cw[lo, k]
        c, s = (math.cos(w * dl), math.sin(w * dl)) if dl != 0.0 else (1.0, 0.0)
        a, b = camp[lo, k, 0], cbmp[lo, k, 0]
        freq[nt] = w
        ca[nt] = sg * phi[j, k] * (a * c + b * s)
        sb[nt] = sg * phi[j, k] * (b * c - a * s)
        nt += 1
    return nt


@njit(cache=True, nogil=True)
def _layout(c, t, pulse, CL, cst, poly, freq, ca, sb, extra):
    """The overlap of contact ``c`` from ``t`` in ``roots``' layout; returns
    ``(terms, magnitude, rate magnitude, fastest frequency)``."""
    head = CL[0]
    poly[0] = poly[1] = poly[2] = 0.0
    extra[0] = extra[1] = extra[2] = extra[3] = 0.0
    nt = ZERO
    om = cst[C_OM]
    if c == 0:
        if pulse:
            extra[0] += cst[C_A] * math.sin(om * t)
            extra[1] += cst[C_A] * math.cos(om * t)
            extra[2] += cst[C_A]
            extra[3] += cst[C_A] * om
        nt = _add_sphere(ZERO, -1.0, t, CL, cst, poly, freq, ca, sb, nt, extra)
    elif head[c - 1] == head[c]:
        nt = _pair_in_cluster(c, t, CL, cst, poly, freq, ca, sb, extra)
    else:
        nt = _add_sphere(c - 1, 1.0, t, CL, cst, poly, freq, ca, sb, nt, extra)
        nt = _add_sphere(c, -1.0, t, CL, cst, poly, freq, ca, sb, nt, extra)
    if extra[0] != 0.0 or extra[1] != 0.0:
        freq[nt], ca[nt], sb[nt] = om, extra[0], extra[1]
        nt += 1
    fast = 0.0
    for k in range(nt):
        fast = max(fast, freq[k])
    return nt, extra[2], extra[3], fast


@njit(cache=True, nogil=True)
def _pair_in_cluster(c, t, CL, cst, poly, freq, ca, sb, extra):
    """``xi_{c-1} - xi_c`` within one cluster: rigid motion cancels, modes combine.  The
    magnitudes in ``extra`` are those of the spheres' own terms: two spheres moving together
    have a small difference whose round-off is that of their large terms."""
    head, _chi, catt, ct0, cnm, cw, camp, cbmp, _csum, crp0, crp1, phi, ys, pf = CL
    i, j = c - 1, c
    lo = head[i]
    dl = t - ct0[lo]
    poly[0] += ys[i, 0] - ys[j, 0]
    extra[2] += abs(ys[i, 0]) + abs(ys[j, 0]) + 2.0 * cst[C_R] + (i + j) * cst[C_D]
    if catt[lo] == 0:  # the rigid motion cancels, its round-off in the states does not
        g = cst[C_G]
        extra[2] += 2.0 * abs(crp0[lo, 0] + dl * (crp1[lo, 0] - 0.5 * g * dl))
        extra[3] += 2.0 * abs(crp1[lo, 0] - g * dl)
    dpf = pf[i] - pf[j]
    om = cst[C_OM]
    if dpf != 0.0:
        extra[0] += dpf * math.sin(om * t)
        extra[1] += dpf * math.cos(om * t)
    extra[2] += abs(pf[i]) + abs(pf[j])
    extra[3] += (abs(pf[i]) + abs(pf[j])) * om
    nt = 0
    for k in range(cnm[lo]):
        w = cw[lo, k]
        cc, s = (math.cos(w * dl), math.sin(w * dl)) if dl != 0.0 else (1.0, 0.0)
        a, b = camp[lo, k, 0], cbmp[lo, k, 0]
        dp = phi[i, k] - phi[j, k]
        freq[nt] = w
        ca[nt] = dp * (a * cc + b * s)
        sb[nt] = dp * (b * cc - a * s)
        # the spheres' own terms, whose round-off survives their difference
        big = (abs(phi[i, k]) + abs(phi[j, k])) * math.hypot(a, b)
        extra[2] += big
        extra[3] += big * w
        nt += 1
    return nt


@njit(cache=True, nogil=True)
def _event_spec(c, e, ST, cst):
    """``(kind, target, s, shifted)`` of event ``e`` of contact ``c``'s branch (kind 0: the
    overlap, 1: its rate; kind -1 past the last one).

    A pair of opposite switches needs a band between them (else round-off bounces between
    them): one of the pair is met ``3 tol`` beyond its nominal threshold (``shifted``).  The
    force is continuous at the nominal thresholds of law A, so the onset and the end of the
    force stay nominal and the bands sit at reload, resumption and the guard, inside clusters
    where ``tol`` is smallest."""
    br, amax, astart = ST[0], ST[1], ST[2]
    b = br[c]
    if b == OPEN:
        if e == 0:
            return 0, 0.0, 1.0, False
    elif b == LOAD:
        if e == 0:
            return 1, 0.0, -1.0, True
        if e == 1:
            return 0, cst[C_XLIMF] if c == 0 else cst[C_XLIMP], 1.0, False
        if e == 2:
            return 0, astart[c], -1.0, True
    elif b == UNLOAD:
        if e == 0:
            return 0, amax[c], 1.0, True
        if e == 1:
            a_res = _ares(c, amax[c], cst)
            return 0, max(0.0, a_res), -1.0, a_res <= 0.0
    elif b == FREE_H:
        if e == 0:
            return 0, _ares(c, amax[c], cst), 1.0, True
        if e == 1:
            return 0, 0.0, -1.0, True
    return -1, 0.0, 0.0, False


@njit(cache=True, nogil=True)
def _base_scale(P, A, n, chunk):
    """``roots.scale`` without the target, from the precomputed amplitudes ``A``."""
    S = abs(P[0]) + abs(P[1]) * chunk + abs(P[2]) * chunk * chunk
    for k in range(n):
        S += A[k]
    return S


@njit(cache=True, nogil=True)
def _store(c, t, u_end, pulse, ST, CL, LS, cst, WK):
    """Build and keep contact ``c``'s layout from ``t`` (and its rate's, if loading), with
    its amplitudes and the magnitude of its terms for the tolerances."""
    LP, LF, LA, LB, LDP, LDA, LDB, LI, LR, LAMP, LDAMP = LS
    extra = WK[13]
    nt, mag, magv, fast = _layout(c, t, pulse, CL, cst, LP[c], LF[c], LA[c], LB[c], extra)
    LI[c, 0] = nt
    chunk = 1.0 / fast if fast > 0.0 else u_end - t
    LR[c, 0], LR[c, 1], LR[c, 2], LR[c, 3] = t, ROUND_OFF * mag, ROUND_OFF * magv, chunk
    roots.amplitudes(LA[c], LB[c], nt, LAMP[c])
    LR[c, 4] = _base_scale(LP[c], LAMP[c], nt, chunk) + LR[c, 1]
    if ST[0][c] == LOAD:
        roots.derivative(LP[c], LF[c], LA[c], LB[c], nt, LDP[c], LDA[c], LDB[c])
        for k in range(nt):
            LDAMP[c, k] = LF[c, k] * LAMP[c, k]
        LR[c, 5] = _base_scale(LDP[c], LDAMP[c], nt, chunk) + LR[c, 2]


@njit(cache=True, nogil=True)
def _search(c, t_to, ST, EV, LS, cst, WK):
    """Search contact ``c``'s events on ``(ev_from[c], t_to]``; a found event is stored, else
    ``ev_from[c] = t_to``.  Returns a status.

    Every search is armed: a function found at or past its threshold fires at once.  The piece
    that an event began starts at least ``3 tol`` short of its opposite threshold
    (``_event_spec``), so this cannot bounce; and a crossing shallower than ``tol`` when a search
    stopped, found past the threshold when the contact is searched again, is an event then."""
    ev_t, ev_k, ev_from = EV[0], EV[1], EV[4]
    LP, LF, LA, LB, LDP, LDA, LDB, LI, LR, LAMP, LDAMP = LS
    t0, chunk = LR[c, 0], LR[c, 3]
    nt = LI[c, 0]
    tau_from = ev_from[c] - t0
    best = t_to
    which = -1
    d = WK[17]
    prof = WK[18]
    for e in range(3):
        kind, target, s, shifted = _event_spec(c, e, ST, cst)
        if kind < 0:
            break
        tau_max = best - t0
        if tau_max <= tau_from:
            break
        if kind == 1:
            P, A, B, amp, base = LDP[c], LDA[c], LDB[c], LDAMP[c], LR[c, 5]
        else:
            P, A, B, amp, base = LP[c], LA[c], LB[c], LAMP[c], LR[c, 4]
        tol = roots.TOL * (base + abs(target))
        if shifted:
            target += 3.0 * s * tol
        tau, evals = roots.crossing_after(P, LF[c], A, B, amp, nt, target, s, tau_from, tau_max,
                                          chunk, t0, tol, d)
        prof[0] += 1.0
        prof[1] += evals
        if tau == roots.STALLED:
            return ST_STALLED
        if tau >= 0.0:
            best = t0 + tau
            which = e
    if which >= 0:
        ev_t[c], ev_k[c] = best, which
    ev_from[c] = best
    return ST_DONE


@njit(cache=True, nogil=True)
def _cap(c, u_end, CL, EV, N):
    """The earliest known event among the contacts sharing a cluster with ``c``'s spheres
    (their checkpoints are not events: two of them capping each other would never advance)."""
    head, chi = CL[0], CL[1]
    ev_t, ev_k = EV[0], EV[1]
    lo = head[c - 1] if c >= 1 else 0
    hi = min(N - 1, chi[head[c]] + 1)
    cap = u_end
    for k in range(lo, hi + 1):
        if k != c and ev_k[k] >= 0 and ev_t[k] < cap:
            cap = ev_t[k]
    return cap


@njit(cache=True, nogil=True)
def _settle(k, u_end, EV):
    """A contact searched to ``ev_from`` with no event: a checkpoint there, or idle."""
    ev_t, ev_k, ev_from = EV[0], EV[1], EV[4]
    if ev_k[k] < 0:
        if ev_from[k] >= u_end:
            ev_t[k], ev_k[k] = np.inf, IDLE
        else:
            ev_t[k], ev_k[k] = ev_from[k], CHECK


@njit(cache=True, nogil=True)
def _predict_range(lo, hi, first, t, u_end, pulse, ST, CL, EV, LS, cst, WK):
    """Search again the contacts ``lo..hi`` from ``t``, by rounds over a horizon growing 4x
    (so that one contact whose next event is far is not scanned that far before another one's
    near event caps it), ``first`` first in each round."""
    ev_t, ev_k, ev_from = EV[0], EV[1], EV[4]
    LR = LS[8]
    N = ev_t.shape[0]
    H = u_end - t
    for k in range(lo, hi + 1):
        ev_t[k], ev_k[k], ev_from[k] = np.inf, IDLE, t
        _store(k, t, u_end, pulse, ST, CL, LS, cst, WK)
        H = min(H, 8.0 * LR[k, 3])
    for _ in range(64):
        left = False
        horizon = min(u_end, t + H)
        for i in range(lo - 1, hi + 1):
            k = first if i == lo - 1 else i
            if (i == lo - 1 and not lo <= first <= hi) or (i >= lo and k == first):
                continue
            if ev_k[k] >= 0:
                continue
            cap = _cap(k, u_end, CL, EV, N)
            lim = min(horizon, cap)
            if ev_from[k] < lim:
                st = _search(k, lim, ST, EV, LS, cst, WK)
                if st != ST_DONE:
                    return st
            if ev_k[k] < 0 and ev_from[k] < cap:
                left = True
        if not left:
            break
        H *= 4.0
    for k in range(lo, hi + 1):
        _settle(k, u_end, EV)
    return ST_DONE


@njit(cache=True, nogil=True)
def _resume(c, u_end, CL, ST, EV, LS, cst, WK):
    """A checkpoint: search on from it up to the earliest event of the contact's group."""
    N = EV[0].shape[0]
    EV[1][c] = IDLE
    st = _search(c, _cap(c, u_end, CL, EV, N), ST, EV, LS, cst, WK)
    _settle(c, u_end, EV)
    return st


# ----------------------------------------------------------------------------- floor work
@njit(cache=True, nogil=True)
def _icos(dw, L, psi):
    """``int_0^L cos(dw tau + psi) dtau``, stable as ``dw -> 0``."""
    x = 0.5 * dw * L
    sinc = math.sin(x) / x if x != 0.0 else 1.0
    return L * sinc * math.cos(psi + x)


@njit(cache=True, nogil=True)
def _isin(dw, L, psi):
    x = 0.5 * dw * L
    sinc = math.sin(x) / x if x != 0.0 else 1.0
    return L * sinc * math.sin(psi + x)


@njit(cache=True, nogil=True)
def _work_piece(t_a, t_b, ST, CL, cst):
    """``int F_0 v_0 dt`` over ``[t_a, t_b]`` for the cluster on the floor (pulse)."""
    _head, _chi, _catt, ct0, cnm, cw, camp, cbmp, _csum, _crp0, _crp1, phi, ys, pf = CL
    br, amax = ST[0], ST[1]
    om, a = cst[C_OM], cst[C_A]
    k0 = _stiffness(ZERO, br[0], cst)
    o0 = _offset(ZERO, br[0], amax[0], cst)
    L = t_b - t_a
    tau0 = t_a - ct0[0]
    ph = om * t_a
    # F_0 = k0 (-xi_0 + a sin(om u) - o0); v0 = a om cos(om u), u = t_a + s
    const = -ys[0, 0] - o0
    W = const * _icos(om, L, ph)
    # (a - pf) sin(ph + om s) cos(ph + om s) = (a - pf) sin(2 ph + 2 om s)/2
    W += (a - pf[0]) * 0.5 * _isin(2.0 * om, L, 2.0 * ph)
    for k in range(cnm[0]):
        w = cw[0, k]
        A, B = camp[0, k, 0], cbmp[0, k, 0]
        # mode phase at s: w (tau0 + s); cos(w tau0 + w s) cos(ph + om s)
        p = w * tau0
        icc = 0.5 * (_icos(w - om, L, p - ph) + _icos(w + om, L, p + ph))
        isc = 0.5 * (_isin(w - om, L, p - ph) + _isin(w + om, L, p + ph))
        W -= phi[0, k] * (A * icc + B * isc)
    return k0 * a * om * W


@njit(cache=True, nogil=True)
def _floor_work(t_b, ST, CL, cst, acc):
    """Book the floor's work from the floor cluster's start to ``t_b`` (split at the pulse's
    middle, where ``v_0`` changes sign: ``F_0 >= 0``, so each part's ``|W|`` is ``int |F v_0|``)."""
    t_a = CL[3][0]
    mid = cst[C_HALF]
    if t_a < mid < t_b:
        w1 = _work_piece(t_a, mid, ST, CL, cst)
        w2 = _work_piece(mid, t_b, ST, CL, cst)
        acc[A_WORK] += w1 + w2
        acc[A_WORK_ABS] += abs(w1) + abs(w2)
    elif t_b > t_a:
        w = _work_piece(t_a, t_b, ST, CL, cst)
        acc[A_WORK] += w
        acc[A_WORK_ABS] += abs(w)


# ----------------------------------------------------------------------------- samples
@njit(cache=True, nogil=True)
def _emit(t, CL, cst, WK, rec_u, rec_y, rec_pos, jr, XS, VS):
    """Record the samples at ``rec_u[jr:] <= t``; returns the new ``jr``."""
    chi = CL[1]
    N = chi.shape[0]
    lattice = cst[C_R] + 0.5 * cst[C_D] * (N - 1)
    while jr < rec_u.shape[0] and rec_u[jr] <= t:
        u = rec_u[jr]
        s = 0.0
        i = ZERO
        while i < N:
            s += _cluster_sum(i, u, CL, cst)
            i = chi[i] + 1
        rec_y[jr] = lattice + s / N
        if rec_pos.shape[0] > 0:
            i = ZERO
            while i < N:
                _evaluate(i, u, ONE, XS, VS, CL, cst, WK)
                i = chi[i] + 1
            for i in range(N):
                rec_pos[jr, i] = cst[C_R] + i * cst[C_D] + XS[i, 0]
        jr += 1
    return jr


# ----------------------------------------------------------------------------- segments
@njit(cache=True, nogil=True)
def _overlap(c, XS, col, t, pulse, cst):
    """Overlap of contact ``c`` from the sphere states (column ``col``; the floor moves only
    in the state column)."""
    if c == 0:
        y0 = cst[C_A] * math.sin(cst[C_OM] * t) if (pulse and col == 0) else 0.0
        return y0 - XS[0, col]
    return XS[c - 1, col] - XS[c, col]


@njit(cache=True, nogil=True)
def _rate(c, VS, t, pulse, cst):
    if c == 0:
        v0 = cst[C_A] * cst[C_OM] * math.cos(cst[C_OM] * t) if pulse else 0.0
        return v0 - VS[0, 0]
    return VS[c - 1, 0] - VS[c, 0]


@njit(cache=True, nogil=True)
def _book_load(c, alpha, XS, t, pulse, ST, cst, acc):
    """A loading contact's loss from ``a_start`` to ``alpha``; ``a_max = a_start = alpha``."""
    amax, astart, tam = ST[1], ST[2], ST[3]
    K1 = cst[C_K1]
    a0 = astart[c]
    acc[A_DISS] += 0.5 * (1.0 - K1 / _k2(c, cst)) * K1 * (alpha * alpha - a0 * a0)
    amax[c] = alpha
    astart[c] = alpha
    for col in range(1, XS.shape[1]):
        tam[c, col] = _overlap(c, XS, col, t, pulse, cst)


@njit(cache=True, nogil=True)
def _reform(lo, hi, t, pulse, XS, VS, ST, CL, CA, cst, WK, acc):
    """Split ``[lo, hi]`` into clusters at its non-force contacts and build each at ``t``."""
    br = ST[0]
    a = lo
    for i in range(lo + 1, hi + 2):
        if i == hi + 1 or not _forceful(br[i]):
            st = _build(a, i - 1, t, pulse, XS, VS, ST, CL, CA, cst, WK, acc)
            if st != ST_DONE:
                return st
            a = i
    return ST_DONE


@njit(cache=True, nogil=True)
def start_segment(pulse, u_a, u_b, xi, vel, ST, CL, CA, EV, LS, cst, WK, acc, err):
    """Classify every contact from the state at ``u_a`` (law A: a contact at or above
    ``a_max`` loads if it approaches faster than ``C_VTOL``, else it unloads from there), build
    the clusters and search every contact's first event.  Returns a status."""
    br, amax, astart, tam = ST
    N = xi.shape[0]
    for c in range(N):
        al = _overlap(c, xi, ZERO, u_a, pulse, cst)
        ad = _rate(c, vel, u_a, pulse, cst)
        acc[A_MAXA] = max(acc[A_MAXA], al)
        if al <= 0.0:
            br[c] = OPEN
            amax[c] = 0.0
            for col in range(1, xi.shape[1]):
                tam[c, col] = 0.0
        elif al < _ares(c, amax[c], cst):
            br[c] = FREE_H
        elif al < amax[c]:
            br[c] = UNLOAD
        elif ad > cst[C_VTOL]:  # round-off at rest is no approach (a reload would catch it)
            br[c] = LOAD
            astart[c] = amax[c]
        else:
            br[c] = UNLOAD
            amax[c] = al
            for col in range(1, xi.shape[1]):
                tam[c, col] = _overlap(c, xi, col, u_a, pulse, cst)
    st = _reform(ZERO, N - 1, u_a, pulse, xi, vel, ST, CL, CA, cst, WK, acc)
    if st != ST_DONE:
        err[0], err[1], err[2] = st, 0, u_a
        return st
    st = _predict_range(ZERO, N - 1, ZERO, u_a, u_b, pulse, ST, CL, EV, LS, cst, WK)
    if st != ST_DONE:
        err[0], err[1], err[2] = st, 0, u_a
    return st


@njit(cache=True, nogil=True)
def finish_segment(pulse, u_b, xi, vel, ST, CL, cst, WK, acc, rec_u, rec_y, rec_pos, jr):
    """The state at ``u_b`` into ``xi``, ``vel``; the floor's work and the loading contacts'
    losses booked to ``u_b``; the remaining samples.  Returns ``jr``."""
    br = ST[0]
    chi, catt = CL[1], CL[2]
    N = xi.shape[0]
    ncol = xi.shape[1]
    jr = _emit(u_b, CL, cst, WK, rec_u, rec_y, rec_pos, jr, WK[15], WK[16])
    if pulse and catt[0]:
        _floor_work(u_b, ST, CL, cst, acc)
    i = ZERO
    while i < N:
        _evaluate(i, u_b, ncol, xi, vel, CL, cst, WK)
        i = chi[i] + 1
    for c in range(N):
        al = _overlap(c, xi, ZERO, u_b, pulse, cst)
        acc[A_MAXA] = max(acc[A_MAXA], al)
        if br[c] == LOAD:
            _book_load(c, al, xi, u_b, pulse, ST, cst, acc)
    return jr


@njit(cache=True, nogil=True)
def run_events(pulse, u_b, t_base, ST, CL, CA, EV, LS, cst, WK, acc, rec_u, rec_y, rec_pos, jr,
               imp, nimp, err, seg_events, chunk, max_events):
    """Process events up to ``u_b`` (at most ``chunk`` per call, ``CHUNK_EVENTS`` in runs; more
    than ``max_events`` in the segment, ``MAX_EVENTS_PER_SEGMENT`` in runs, is a storm).

    Returns ``(status, jr, nimp, seg_events)``: ``ST_DONE`` when no event is left before
    ``u_b``, ``ST_CHUNK`` / ``ST_FULL`` (impact buffer full) to be called again, otherwise an
    error with ``err = (status, contact, time, detail)``.
    """
    br, amax, astart, tam = ST
    head, chi, catt = CL[0], CL[1], CL[2]
    ev_t, ev_k, cnt, kinds = EV[0], EV[1], EV[2], EV[3]
    N = ev_t.shape[0]
    XS, VS = WK[15], WK[16]
    ncol = XS.shape[1]
    for _ in range(chunk):
        c = ZERO
        for k in range(1, N):
            if ev_t[k] < ev_t[c] or (ev_t[k] == ev_t[c] and ev_k[c] == CHECK and ev_k[k] >= 0):
                c = k
        t = ev_t[c]
        if not t < u_b:
            return ST_DONE, jr, nimp, seg_events
        jr = _emit(t, CL, cst, WK, rec_u, rec_y, rec_pos, jr, XS, VS)
        e = ev_k[c]
        if e == CHECK:
            acc[A_CHECKS] += 1.0
            st = _resume(c, u_b, CL, ST, EV, LS, cst, WK)
            if st != ST_DONE:
                err[0], err[1], err[2] = st, c, t
                return st, jr, nimp, seg_events
            continue
        seg_events += 1
        cnt[c] += 1
        acc[A_EVENTS] += 1.0
        if seg_events > max_events:
            worst = 0
            for k in range(N):
                if cnt[k] > cnt[worst]:
                    worst = k
            err[0], err[1], err[2], err[3] = ST_STORM, worst, t, cnt[worst]
            return ST_STORM, jr, nimp, seg_events
        b = br[c]
        kinds[b, e] += 1
        if b == FREE_H and e == 1:
            # the contact opens: no force changes, only its own prediction
            br[c] = OPEN
            amax[c] = 0.0
            for col in range(1, ncol):
                tam[c, col] = 0.0
            if c == 0:
                _evaluate(head[0], t, ONE, XS, VS, CL, cst, WK)
                imp[nimp, 0], imp[nimp, 1], imp[nimp, 2] = t_base + t, cst[C_OM] * t, VS[0, 0]
                nimp += 1
            st = _predict_range(c, c, c, t, u_b, pulse, ST, CL, EV, LS, cst, WK)
            if st != ST_DONE:
                err[0], err[1], err[2] = st, c, t
                return st, jr, nimp, seg_events
            if nimp == imp.shape[0]:
                return ST_FULL, jr, nimp, seg_events
            continue
        lo = head[c - 1] if c >= 1 else 0
        hi = chi[head[c]]
        i = lo
        while i <= hi:
            _evaluate(i, t, ncol, XS, VS, CL, cst, WK)
            i = chi[i] + 1
        if pulse and lo == 0 and catt[0]:
            _floor_work(t, ST, CL, cst, acc)
        al = _overlap(c, XS, ZERO, t, pulse, cst)
        acc[A_MAXA] = max(acc[A_MAXA], al)
        opened = False
        if b == OPEN:
            br[c] = LOAD
            astart[c] = 0.0
            amax[c] = 0.0
        elif b == LOAD:
            if e == 1:
                err[0], err[1], err[2], err[3] = ST_LIMIT, c, t, al
                return ST_LIMIT, jr, nimp, seg_events
            if e == 0:
                _book_load(c, al, XS, t, pulse, ST, cst, acc)
                br[c] = UNLOAD
            else:  # guard: the turn happened within round-off of a_start
                amax[c] = astart[c]
                br[c] = UNLOAD if amax[c] > 0.0 else OPEN
                opened = br[c] == OPEN
        elif b == UNLOAD:
            if e == 0:
                astart[c] = amax[c]
                br[c] = LOAD
            elif _ares(c, amax[c], cst) > 0.0:
                br[c] = FREE_H
            else:  # e = 1: no residual overlap
                br[c] = OPEN
                opened = True
        else:  # FREE_H, e = 0
            br[c] = UNLOAD
        if opened:
            amax[c] = 0.0
            for col in range(1, ncol):
                tam[c, col] = 0.0
            if c == 0:
                imp[nimp, 0], imp[nimp, 1], imp[nimp, 2] = t_base + t, cst[C_OM] * t, VS[0, 0]
                nimp += 1
        st = _reform(lo, hi, t, pulse, XS, VS, ST, CL, CA, cst, WK, acc)
        if st == ST_DONE:
            st = _predict_range(lo, min(hi + 1, N - 1), c, t, u_b, pulse, ST, CL, EV, LS, cst,
                                WK)
        if st != ST_DONE:
            err[0], err[1], err[2] = st, c, t
            return st, jr, nimp, seg_events
        if nimp == imp.shape[0]:
            return ST_FULL, jr, nimp, seg_events
    return ST_CHUNK, jr, nimp, seg_events


@njit(cache=True, nogil=True)
def energy(xi, vel, amax, pulse, t, cst):
    """``sum m (v^2/2 + g xi) +`` law A's recoverable elastic energy (state column)."""
    N = xi.shape[0]
    m, g = cst[C_M], cst[C_G]
    E = 0.0
    for i in range(N):
        E += m * (0.5 * vel[i, 0] * vel[i, 0] + g * xi[i, 0])
    for c in range(N):
        a = _overlap(c, xi, ZERO, t, pulse, cst)
        K2 = _k2(c, cst)
        E += elastic_energy(a, amax[c], np.int64(LAW_WB), cst[C_K1], K2, 0.0, 0.0)
    return E
