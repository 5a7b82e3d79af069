"""The compiled DEM step: the only place where the mechanical effects are combined.

`make_step(effects)` returns a compiled `run_chunk` with the switches of `effects`
(`Effects.MECHANICAL`: gravity, rolling friction) bound as constants, so that numba drops the
code of what is off (one disk-cache entry per combination). All coefficients come at run time
in the float array `p` (layout `dem.params.K_*`), so sweeps never recompile.

One step (LIGGGHTS `nve/sphere`, velocity Verlet):

    v += dt/2 F/m,  omega += dt/2 T/I,  x += dt v           (kick, drift)
    rebuild the Verlet list if a bead moved more than skin/2 (histories carried over)
    forces: each bead-bead contact first, into per-pair arrays; then one pass per bead that
            adds its pairs, its wall contacts (cylinder, end cap) and gravity
    v += dt/2 F/m,  omega += dt/2 T/I                       (kick)

A contact's force is the Hertz normal force (dem.contact.normal_hertz) plus the Mindlin
tangential force with history (dem.contact.tangential_mindlin) on the relative velocity of the
contact points, v_c = v_i - v_j - (c_i omega_i + c_j omega_j) x n (the wall's velocity
Omega z x r_c instead of v_j for a wall), with the lever arms c = R - delta/2 of LIGGGHTS
(contact point in the middle of the overlap: a pair's torques then balance the moment of its
forces exactly); torques -c n x F_t plus the CDT rolling torque (dem.contact.rolling_cdt)
when rolling friction is on (rolling radius R_i R_j/(R_i + R_j) for a pair, c on a wall).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit, prange

from dem.contact.geometry import cylinder_radius
from dem.contact.normal_hertz import SQRT_5_6, hertz_normal
from dem.contact.rolling_cdt import cdt_rolling_torque
from dem.contact.tangential_mindlin import mindlin_tangential
from dem.effects import Effects
from dem.neighbors import build_pairs, build_pairs_threaded, index_pairs, transfer_history
from dem.params import (K_BETA, K_CYL_CONCAVE, K_DT, K_G, K_G_BB, K_G_BW, K_HALF_L, K_MU,
                        K_MU_R, K_OMEGA, K_OMEGA_ROLL, K_R_DRUM, K_SKIN, K_Y_BB, K_Y_BW,
                        K_FACETS, K_T0, K_STEP0)
from reduced.compiled import closure_as_globals, compiled_variant


@njit(cache=True, error_model="numpy")
def contact_force(delta, n, vc, Y_eff, G_eff, R_eff, m_eff, beta, mu, xi, dt):
    """Normal + tangential force on this bead for one contact.

    vc : (3,) tuple, velocity of this bead's contact point minus the other body's [m/s];
    n : (3,) tuple, unit normal from the other body to this bead; xi : (3,) tuple, tangential
    history. dt = 0 evaluates the force without advancing the history (set-up of a run).

    Returns (Fx, Fy, Fz, Ft1, Ft2, Ft3, F_el, xi1, xi2, xi3)."""
    n1, n2, n3 = n
    vc1, vc2, vc3 = vc
    xi1, xi2, xi3 = xi
    v_n = vc1 * n1 + vc2 * n2 + vc3 * n3
    F_n, F_el, sqrt_Rd, gamma_n = hertz_normal(delta, v_n, Y_eff, R_eff, m_eff, beta)
    vt1 = vc1 - v_n * n1
    vt2 = vc2 - v_n * n2
    vt3 = vc3 - v_n * n3
    k_t = 8.0 * G_eff * sqrt_Rd
    gamma_t = -2.0 * SQRT_5_6 * beta * math.sqrt(k_t * m_eff)
    Ft1, Ft2, Ft3, xi1, xi2, xi3 = mindlin_tangential(xi1, xi2, xi3, vt1, vt2, vt3, n1, n2, n3,
                                                      k_t, gamma_t, mu, F_n, dt)
    return (F_n * n1 + Ft1, F_n * n2 + Ft2, F_n * n3 + Ft3, Ft1, Ft2, Ft3, F_el, xi1, xi2, xi3)


@njit(cache=True, error_model="numpy")
def pair_effective(pair_i, pair_j, radius, mass):
    """R* = R_i R_j / (R_i + R_j) and m* = m_i m_j / (m_i + m_j) of every listed pair, once per
    list (the masses change only between calls): two divisions a contact need not repeat each
    step. Returns (R_eff, m_eff)."""
    P = pair_i.shape[0]
    R_eff = np.empty(P)
    m_eff = np.empty(P)
    for k in range(P):
        Ri = radius[pair_i[k]]
        Rj = radius[pair_j[k]]
        R_eff[k] = Ri * Rj / (Ri + Rj)
        m_eff[k] = mass[pair_i[k]] * mass[pair_j[k]] / (mass[pair_i[k]] + mass[pair_j[k]])
    return R_eff, m_eff


@njit(cache=True, error_model="numpy")
def kick_drift_bead(b, state, inv, x_ref, dt, half_dt, half_skin_sq):
    """Half-kick and drift of bead b (`state = (x, v, omega, F, T)`, `inv = (1/m, 1/I)`);
    1 when it has moved more than half the skin since the list was built, else 0."""
    x, v, w, F, T = state
    inv_m, inv_I = inv
    for d in range(3):
        v[b, d] += half_dt * F[b, d] * inv_m[b]
        w[b, d] += half_dt * T[b, d] * inv_I[b]
        x[b, d] += dt * v[b, d]
    d0 = x[b, 0] - x_ref[b, 0]
    d1 = x[b, 1] - x_ref[b, 1]
    d2 = x[b, 2] - x_ref[b, 2]
    return 1 if d0 * d0 + d1 * d1 + d2 * d2 > half_skin_sq else 0


def make_step(effects: Effects, parallel: bool = False):
    """The compiled chunk runner for these effects (memoised on `effects.mechanical_key`).

    Returns `run_chunk(n_steps, beads, pairs, walls, x_ref, p, builds)` with the plain tuples
    `beads = (x, v, omega, F, T, radius, mass, inertia)`, `pairs = (pair_i, pair_j, pair_xi,
    pair_F_n, pair_delta)` and `walls = (wall_xi, wall_F_n, wall_delta)` (numba types plain
    tuples as fast as separate arguments) -> `(pair_i, pair_j, pair_xi, pair_F_n, pair_delta,
    builds)`. Bead and wall arrays are updated in place; the pair arrays are returned (new ones
    after a rebuild). `n_steps = 0`
    is the set-up: build the list if `x_ref` is stale and evaluate the forces at the current
    positions without advancing any history.
    """
    return _make_step(effects.mechanical_key, bool(parallel))


@lru_cache(maxsize=None)
def _make_step(key, parallel):
    GRAVITY, ROLLING = key

    # Each loop over beads or pairs is its own kernel, called by the serial driver below. The
    # driver reassigns the pair arrays when it rebuilds the list; inside one function with the
    # prange loops, numba's parfors handed the loops stale arrays after the first rebuild of an
    # empty list (heap corruption, "free(): invalid pointer", from ~200 beads on any thread
    # count). As separate kernels, every loop gets the driver's current arrays as arguments.
    def kick_drift(state, inv, x_ref, dt, half_dt, half_skin_sq):
        """First half-kick and drift of every bead; the number of beads that moved more than
        half the skin since the list was built."""
        n = state[0].shape[0]
        n_far = 0  # a count, not a flag: a reduction the parallel loop can share
        for b in prange(n):
            n_far += kick_drift_bead(b, state, inv, x_ref, dt, half_dt, half_skin_sq)
        return n_far

    def pair_forces(pairs, pair_F_n, pair_delta, beads, work, p, hist_dt):
        """The force and torques of every listed pair, into the per-pair arrays of `work`;
        the elastic normal force and overlap into `pair_F_n` and `pair_delta`. (These two are
        separate arguments: unpacked from the `pairs` tuple, the threaded loop's writes to
        them were lost, numba 0.68, while those to the 2-D `pair_xi` beside them landed.)"""
        pair_i, pair_j, pair_xi = pairs
        x, v, w, radius = beads
        pF, pTi, pTj, R_eff, m_eff = work
        Y_bb = p[K_Y_BB]
        G_bb = p[K_G_BB]
        beta = p[K_BETA]
        mu = p[K_MU]
        mu_r = p[K_MU_R]
        P = pair_i.shape[0]
        for k in prange(P):
            i = pair_i[k]
            j = pair_j[k]
            d0 = x[i, 0] - x[j, 0]
            d1 = x[i, 1] - x[j, 1]
            d2 = x[i, 2] - x[j, 2]
            Ri = radius[i]
            Rj = radius[j]
            r_sum = Ri + Rj
            rsq = d0 * d0 + d1 * d1 + d2 * d2
            if rsq >= r_sum * r_sum:
                pair_xi[k, 0] = 0.0
                pair_xi[k, 1] = 0.0
                pair_xi[k, 2] = 0.0
                pair_F_n[k] = 0.0
                pair_delta[k] = 0.0
                for d in range(3):
                    pF[k, d] = 0.0
                    pTi[k, d] = 0.0
                    pTj[k, d] = 0.0
            else:
                r = math.sqrt(rsq)
                n1 = d0 / r
                n2 = d1 / r
                n3 = d2 / r
                delta = r_sum - r
                # contact point in the middle of the overlap: lever arms R - delta/2 (as
                # LIGGGHTS), which sum to r, so each pair conserves angular momentum exactly
                cri = Ri - 0.5 * delta
                crj = Rj - 0.5 * delta
                c1 = cri * w[i, 0] + crj * w[j, 0]
                c2 = cri * w[i, 1] + crj * w[j, 1]
                c3 = cri * w[i, 2] + crj * w[j, 2]
                vc1 = v[i, 0] - v[j, 0] - (c2 * n3 - c3 * n2)
                vc2 = v[i, 1] - v[j, 1] - (c3 * n1 - c1 * n3)
                vc3 = v[i, 2] - v[j, 2] - (c1 * n2 - c2 * n1)
                Fx, Fy, Fz, Ft1, Ft2, Ft3, F_el, xi1, xi2, xi3 = contact_force(
                    delta, (n1, n2, n3), (vc1, vc2, vc3), Y_bb, G_bb, R_eff[k], m_eff[k],
                    beta, mu,
                    (pair_xi[k, 0], pair_xi[k, 1], pair_xi[k, 2]), hist_dt)
                pair_xi[k, 0] = xi1
                pair_xi[k, 1] = xi2
                pair_xi[k, 2] = xi3
                pair_F_n[k] = F_el
                pair_delta[k] = delta
                pF[k, 0] = Fx
                pF[k, 1] = Fy
                pF[k, 2] = Fz
                # n x F_t; the lever arms are -cri n (bead i) and +crj n (bead j)
                q1 = n2 * Ft3 - n3 * Ft2
                q2 = n3 * Ft1 - n1 * Ft3
                q3 = n1 * Ft2 - n2 * Ft1
                ti1 = -cri * q1
                ti2 = -cri * q2
                ti3 = -cri * q3
                tj1 = -crj * q1
                tj2 = -crj * q2
                tj3 = -crj * q3
                if ROLLING:
                    tr1, tr2, tr3 = cdt_rolling_torque(
                        w[i, 0] - w[j, 0], w[i, 1] - w[j, 1], w[i, 2] - w[j, 2],
                        n1, n2, n3, mu_r, F_el, R_eff[k])
                    ti1 += tr1
                    ti2 += tr2
                    ti3 += tr3
                    tj1 -= tr1
                    tj2 -= tr2
                    tj3 -= tr3
                pTi[k, 0] = ti1
                pTi[k, 1] = ti2
                pTi[k, 2] = ti3
                pTj[k, 0] = tj1
                pTj[k, 1] = tj2
                pTj[k, 2] = tj3


    def bead_forces(n_steps, step, beads, index, work, walls, R_cyl, p, x_ref):
        """Per bead: its pairs, its wall contacts (cylinder, end cap) and gravity; the second
        half-kick when the chunk advances and, unless this is the chunk's last step, the next
        step's half-kick and drift (`kick_drift`'s operations, bead by bead in its order: one
        parallel loop fewer per step). Returns the number of beads that drifted more than half
        the skin (0 when none drifted)."""
        x, v, w, F, T, radius, mass, inertia, inv_m, inv_I = beads
        istart, jstart, jlist = index
        pF, pTi, pTj = work
        wall_xi, wall_F_n, wall_delta = walls
        n = x.shape[0]
        dt = p[K_DT]
        half_dt = 0.5 * dt
        g = p[K_G]
        Y_bw = p[K_Y_BW]
        G_bw = p[K_G_BW]
        beta = p[K_BETA]
        mu = p[K_MU]
        mu_r = p[K_MU_R]
        R_drum = p[K_R_DRUM]
        Omega = p[K_OMEGA]
        Omega_roll = p[K_OMEGA_ROLL]
        half_L = p[K_HALF_L]
        n_facets = int(p[K_FACETS])
        d_phi = 2.0 * math.pi / max(n_facets, 1)
        apothem = R_drum * math.cos(0.5 * d_phi)
        hist_dt = dt if n_steps > 0 else 0.0
        skin = p[K_SKIN]
        half_skin_sq = 0.25 * skin * skin
        drift_next = step + 1 < n_steps
        n_far = 0  # a count, not a flag: a reduction the parallel loop can share
        for b in prange(n):
            fx = 0.0
            fy = 0.0
            fz = 0.0
            tx = 0.0
            ty = 0.0
            tz = 0.0
            for k in range(istart[b], istart[b + 1]):
                fx += pF[k, 0]
                fy += pF[k, 1]
                fz += pF[k, 2]
                tx += pTi[k, 0]
                ty += pTi[k, 1]
                tz += pTi[k, 2]
            for q in range(jstart[b], jstart[b + 1]):
                k = jlist[q]
                fx -= pF[k, 0]
                fy -= pF[k, 1]
                fz -= pF[k, 2]
                tx += pTj[k, 0]
                ty += pTj[k, 1]
                tz += pTj[k, 2]
            if GRAVITY:
                fy -= mass[b] * g
            R = radius[b]
            xb = x[b, 0]
            yb = x[b, 1]
            zb = x[b, 2]
            # cylinder: smooth, or the deepest of n flat facets turning with the drum
            touching = False
            delta = 0.0
            n1 = 0.0
            n2 = 0.0
            R_c = R_cyl[b]
            if n_facets == 0:
                rho_sq = xb * xb + yb * yb
                lim = R_drum - R
                if rho_sq > lim * lim:
                    rho = math.sqrt(rho_sq)
                    delta = rho + R - R_drum
                    n1 = -xb / rho
                    n2 = -yb / rho
                    touching = True
            else:
                # positions are those of step step0 + step + 1 (after the drift)
                t_now = p[K_T0] + (p[K_STEP0] + step + (1 if n_steps > 0 else 0)) * dt
                theta = Omega * t_now
                k_f = math.floor((math.atan2(yb, xb) - theta) / d_phi)
                phi_k = theta + (k_f + 0.5) * d_phi
                e1 = math.cos(phi_k)
                e2 = math.sin(phi_k)
                delta = R - (apothem - (xb * e1 + yb * e2))
                if delta > 0.0:
                    n1 = -e1
                    n2 = -e2
                    R_c = R
                    touching = True
            if touching:
                cr = R - 0.5 * delta  # lever arm, as for a pair
                # wall velocity Omega z x r_c at the same contact point r_c = x - cr n,
                # so that solid-body rotation with the drum has no slip
                u1 = -Omega * (yb - cr * n2)
                u2 = Omega * (xb - cr * n1)
                # omega x n (n3 = 0)
                c1 = -w[b, 2] * n2
                c2 = w[b, 2] * n1
                c3 = w[b, 0] * n2 - w[b, 1] * n1
                vc1 = v[b, 0] - cr * c1 - u1
                vc2 = v[b, 1] - cr * c2 - u2
                vc3 = v[b, 2] - cr * c3
                Fx, Fy, Fz, Ft1, Ft2, Ft3, F_el, xi1, xi2, xi3 = contact_force(
                    delta, (n1, n2, 0.0), (vc1, vc2, vc3), Y_bw, G_bw, R_c, mass[b], beta,
                    mu, (wall_xi[b, 0, 0], wall_xi[b, 0, 1], wall_xi[b, 0, 2]), hist_dt)
                wall_xi[b, 0, 0] = xi1
                wall_xi[b, 0, 1] = xi2
                wall_xi[b, 0, 2] = xi3
                wall_F_n[b, 0] = F_el
                wall_delta[b, 0] = delta
                fx += Fx
                fy += Fy
                fz += Fz
                tx -= cr * (n2 * Ft3)
                ty -= cr * (-n1 * Ft3)
                tz -= cr * (n1 * Ft2 - n2 * Ft1)
                if ROLLING:
                    tr1, tr2, tr3 = cdt_rolling_torque(w[b, 0], w[b, 1], w[b, 2] - Omega_roll,
                                                       n1, n2, 0.0, mu_r, F_el, cr)
                    tx += tr1
                    ty += tr2
                    tz += tr3
            else:
                wall_xi[b, 0, 0] = 0.0
                wall_xi[b, 0, 1] = 0.0
                wall_xi[b, 0, 2] = 0.0
                wall_F_n[b, 0] = 0.0
                wall_delta[b, 0] = 0.0
            # end cap (the nearer one)
            if zb < 0.0:
                delta = R - (zb + half_L)
                n3 = 1.0
            else:
                delta = zb + R - half_L
                n3 = -1.0
            if delta > 0.0:
                u1 = -Omega * yb
                u2 = Omega * xb
                # omega x n with n = (0, 0, n3)
                c1 = w[b, 1] * n3
                c2 = -w[b, 0] * n3
                cr = R - 0.5 * delta
                vc1 = v[b, 0] - cr * c1 - u1
                vc2 = v[b, 1] - cr * c2 - u2
                vc3 = v[b, 2]
                Fx, Fy, Fz, Ft1, Ft2, Ft3, F_el, xi1, xi2, xi3 = contact_force(
                    delta, (0.0, 0.0, n3), (vc1, vc2, vc3), Y_bw, G_bw, R, mass[b], beta, mu,
                    (wall_xi[b, 1, 0], wall_xi[b, 1, 1], wall_xi[b, 1, 2]), hist_dt)
                wall_xi[b, 1, 0] = xi1
                wall_xi[b, 1, 1] = xi2
                wall_xi[b, 1, 2] = xi3
                wall_F_n[b, 1] = F_el
                wall_delta[b, 1] = delta
                fx += Fx
                fy += Fy
                fz += Fz
                tx -= cr * (-n3 * Ft2)
                ty -= cr * (n3 * Ft1)
                if ROLLING:
                    tr1, tr2, tr3 = cdt_rolling_torque(w[b, 0], w[b, 1], w[b, 2] - Omega_roll,
                                                       0.0, 0.0, n3, mu_r, F_el, cr)
                    tx += tr1
                    ty += tr2
                    tz += tr3
            else:
                wall_xi[b, 1, 0] = 0.0
                wall_xi[b, 1, 1] = 0.0
                wall_xi[b, 1, 2] = 0.0
                wall_F_n[b, 1] = 0.0
                wall_delta[b, 1] = 0.0
            F[b, 0] = fx
            F[b, 1] = fy
            F[b, 2] = fz
            T[b, 0] = tx
            T[b, 1] = ty
            T[b, 2] = tz
            if n_steps > 0:
                v[b, 0] += half_dt * fx * inv_m[b]
                v[b, 1] += half_dt * fy * inv_m[b]
                v[b, 2] += half_dt * fz * inv_m[b]
                w[b, 0] += half_dt * tx * inv_I[b]
                w[b, 1] += half_dt * ty * inv_I[b]
                w[b, 2] += half_dt * tz * inv_I[b]
            if drift_next:
                n_far += kick_drift_bead(b, (x, v, w, F, T), (inv_m, inv_I), x_ref, dt,
                                         half_dt, half_skin_sq)
        return n_far

    flags = (*zip(("g", "r"), key), ("p", parallel))
    list_pairs = build_pairs_threaded if parallel else build_pairs
    kick_drift = compiled_variant(kick_drift, "kick_drift", flags, error_model="numpy",
                                  parallel=parallel)
    pair_forces = compiled_variant(pair_forces, "pair_forces", flags, error_model="numpy",
                                   parallel=parallel)
    bead_forces = compiled_variant(bead_forces, "bead_forces", flags, error_model="numpy",
                                   parallel=parallel)

    def run_chunk(n_steps, beads, pairs, walls, x_ref, p, builds):
        x, v, w, F, T, radius, mass, inertia = beads
        pair_i, pair_j, pair_xi, pair_F_n, pair_delta = pairs
        n = x.shape[0]
        dt = p[K_DT]
        half_dt = 0.5 * dt
        R_drum = p[K_R_DRUM]
        half_L = p[K_HALF_L]
        skin = p[K_SKIN]
        half_skin_sq = 0.25 * skin * skin
        lo = np.array([-R_drum, -R_drum, -half_L])
        hi = np.array([R_drum, R_drum, half_L])
        inv_m = 1.0 / mass
        inv_I = 1.0 / inertia
        R_cyl = radius.copy()  # effective radius of the cylinder contact
        if p[K_CYL_CONCAVE] != 0.0:
            for b in range(n):
                R_cyl[b] = cylinder_radius(radius[b], R_drum)
        istart, jstart, jlist = index_pairs(pair_i, pair_j, n)
        P = pair_i.shape[0]
        R_eff, m_eff = pair_effective(pair_i, pair_j, radius, mass)
        pF = np.empty((P, 3))
        pTi = np.empty((P, 3))
        pTj = np.empty((P, 3))
        # set-up: a list that was never built (NaN x_ref) or is stale
        rebuild = False
        for b in range(n):
            d0 = x[b, 0] - x_ref[b, 0]
            d1 = x[b, 1] - x_ref[b, 1]
            d2 = x[b, 2] - x_ref[b, 2]
            if not (d0 * d0 + d1 * d1 + d2 * d2 <= half_skin_sq):
                rebuild = True
        hist_dt = dt if n_steps > 0 else 0.0
        if n_steps > 0:  # the first step's kick and drift; bead_forces does the others'
            if kick_drift((x, v, w, F, T), (inv_m, inv_I), x_ref, dt, half_dt,
                          half_skin_sq) > 0:
                rebuild = True
        for step in range(max(n_steps, 1)):
            if rebuild:
                new_i, new_j = list_pairs(x, radius, skin, lo, hi)
                pair_xi = transfer_history(pair_i, pair_j, pair_xi, new_i, new_j)
                pair_i = new_i
                pair_j = new_j
                P = pair_i.shape[0]
                pair_F_n = np.zeros(P)
                pair_delta = np.zeros(P)
                pF = np.empty((P, 3))
                pTi = np.empty((P, 3))
                pTj = np.empty((P, 3))
                istart, jstart, jlist = index_pairs(pair_i, pair_j, n)
                R_eff, m_eff = pair_effective(pair_i, pair_j, radius, mass)
                x_ref[:, :] = x
                builds += 1
                rebuild = False
            pair_forces((pair_i, pair_j, pair_xi), pair_F_n, pair_delta, (x, v, w, radius),
                        (pF, pTi, pTj, R_eff, m_eff), p, hist_dt)
            if bead_forces(n_steps, step, (x, v, w, F, T, radius, mass, inertia, inv_m, inv_I),
                           (istart, jstart, jlist), (pF, pTi, pTj), walls, R_cyl, p,
                           x_ref) > 0:
                rebuild = True
        return pair_i, pair_j, pair_xi, pair_F_n, pair_delta, builds

    # its callees as globals, not closure cells: else numba's disk cache never hits
    # (reduced.compiled.closure_as_globals) and every DEM process compiles the loop again
    return compiled_variant(closure_as_globals(run_chunk), "run_chunk", flags,
                            error_model="numpy")
