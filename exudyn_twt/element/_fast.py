"""Fast path of the track segment: one compiled call per warm solve, one per commit.

`solve_kernel` does, for a `TrackSegment` with a compiled soil law (`soils.BekkerSoil`,
`soils.ReeceSoil`, with or without soil memory; or no ground), everything
`TrackSegment.solve` does in Python: tangent geometry and context, the first-order
predictor, Newton with the backtracking line search (and its Levenberg-Marquardt
retries), the element laws, the factorisation, and at convergence the condensed forces,
Jacobian and damping matrix (implicit function theorem) with the ground samples and the
sensitivities du/dq, du/dqdot for the next predictor. It returns a status instead of
raising: anything it cannot do exactly as the reference path (a pivot it would need to
exchange, a Newton that does not converge, a bad geometry) is left to the reference path
in `exudyn_twt.element.core` (`core/newton.py`, `core/laws.py`, `core/soil.py`, ...), which stays
the reference implementation (LAPACK band solve with pivoting, pseudo-time continuation,
error messages).

Layout of the work: the segment allocates, per node count, one float and one int work
array (`work_size`) and the output arrays (`out_layout`); the kernel carves them into
views and allocates nothing on a warm solve (a re-mesh of the predictor's base is the
exception). One evaluation (`_evaluate`) computes string, kink springs, inertia, wheel
contact and the soil quadrature (Bekker pressure and Janosi-Hanamoto shear inline) in one
pass into a slot of work arrays; Newton keeps two slots (current iterate and line-search
trial) and swaps them. The Newton matrix and the condensation use a 2x2 block banded LU
without pivoting (`_block_lu`, the scalar LU's pivot test). All q-derivatives of the
context (L, sigma_A, A, B, rim velocities) live in the six columns of the end wheels, so
the direct sensitivities are built in those columns only, and only the non-zero right-hand
sides of the condensation are solved (6 end columns, the X, Z columns of the contacted
middle wheels, 6 damping columns when dt > 0).

The arithmetic follows the reference path in `exudyn_twt.element.core` and `_kernels.py`; each
block is headed by the section of docs/theory.md (or the paper's equation) it implements.
SI units throughout.
No Exudyn import.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from exudyn_twt.element._law_modules import declare_law_modules

# the law modules the kernels below call: their source stamps join this file's in numba's cache
# index (exudyn_twt/element/_law_modules.py), so a changed law recompiles the kernels inlining it
_LAW_MODULES = ("exudyn_twt.element._element_laws", "exudyn_twt.terramechanics._soil_laws")
declare_law_modules(__file__, _LAW_MODULES)

from exudyn_twt.element._element_laws import (  # noqa: E402
    kink_moment, kink_stiffness, node_inertia, polygon_height, predicted_position, string_pull, wheel_contact_point)
from exudyn_twt.terramechanics._soil_laws import (  # noqa: E402
    end_work, janosi_hanamoto, onset_quadratic, ramped_max_sinkage, repeated_loading, repeated_loading_floor,
    resultant_shear, virgin_pressure, viscous_pressure, viscous_pressure_bdf2)


# The heavy kernels may contract a * b + c into one fused multiply-add (LLVM's "contract" flag
# only: no reassociation, no approximate functions, NaN and inf kept). Each contraction rounds
# once instead of twice; the results move by rounding only (about 1e-13 of the largest nodal
# force per evaluation, measured), far below the solver tolerance, and the fast path still
# agrees with the reference path as tests/test_fast_path.py checks. About 10 % per evaluation.
_CONTRACT = {"contract"}

# status codes of solve_kernel
OK = 0
FAIL_GEOMETRY = 1      # wheels too close for an external tangent
FAIL_LENGTH = 2        # L <= 0
FAIL_ELEMENT = 3       # an element of (near) zero unstretched length
FAIL_NEWTON = 4        # neither Newton nor the continuation converged (the reference path continues)
FAIL_PIVOT = 5         # the band LU without pivoting met a small pivot
FAIL_CONDENSE = 6      # the condensation's LU failed

# layout of the float constants vector ``cst``
C_EA, C_EPS, C_WIDTH_TR, C_WEIGHT, C_B, C_BETA_REF, C_LREF, C_SIGA_REF, C_TOL, C_MU, C_GRAV, \
    C_EI, C_PIN, C_SK, C_SN, C_SD0, C_COH, C_TANPHI, C_SK_SHEAR, C_SPACING, C_PHI1_REF, C_PHIN_REF, \
    C_MFIRST, C_MSP, C_LEADX, C_LEADS, C_RAMP, C_K0, C_AU, C_RDAMP = range(30)
N_CST = 30
# C_SK, C_SN, C_SD0: the pressure law's slab (`_soil_laws.P_K`, `P_N`, `P_D0`); soil memory
# (`soil_memory.SoilMemory`): C_MFIRST the grid index of the window's first cell, C_MSP the grid
# spacing [m], C_LEADX, C_LEADS, C_RAMP the leading wheel's tangent point X [m], direction (+-1)
# and switch-on ramp [m], C_K0, C_AU Wong's unloading stiffness k_0 [N/m^3], A_u [N/m^4];
# C_RDAMP the soil's vertical damping R [Pa s/m] (`_soil_laws.viscous_pressure`, Sec. 17)
# layout of the int constants vector ``icst``: quadrature orders (wheel, ground), terrain sizes;
# I_KIND the pressure law's kind (`_soil_laws.KIND_POWER`), I_MEM 1 with soil memory, I_NMEM the
# cells of its window (stored in ``terr`` after the terrain: z_max, then the settled z_max)
# I_NCONT the pseudo-time continuation's budget of linear solves (TrackSegment.continuation_steps);
# I_NC1 > 0: ``nodes_c`` holds the last commit's I_NC1 nodes and then the nodes of the commit before
# (the soil damping's second-order rate, `_soil_laws.viscous_pressure_bdf2`); 0: the last commit's only
I_MAXIT, I_BEND, I_PITCH, I_GROUND, I_KL, I_NGW, I_NGG, I_NB, I_NLEV, I_KIND, I_MEM, I_NMEM, I_NCONT, \
    I_NC1 = range(14)
N_ICST = 14


FAIL_WORK = 7          # the work arrays are too small for the ground points (grow and call again)
FAIL_MEMORY_WINDOW = 8  # (core/compiled.py) the solution left the soil memory's window the solve read

# Kernels only compiled code calls are declared with no_cpython_wrapper=True: numba then builds no
# Python entry for them (unboxing their many array arguments cost about 15 % of their compile
# time, 3 s of a first compilation); their machine code is the same. Call them from Python
# through a compiled function (tests/test_element_laws.py, benchmarks/bench_kernel_parts.py).

# Integer constants passed to compiled callees. A Python literal argument (0, 2, True) makes numba
# compile one specialisation of the callee per value (Literal[int](0), Literal[int](2), ...); numpy
# scalars type as plain int64 / bool, so each callee compiles once (a cold compile spends about
# 8 s less on the duplicates and on their copies linked into solve_kernel).
_I0, _I1, _I2, _I4, _I10, _I16, _I80 = (np.int64(v) for v in (0, 1, 2, 4, 10, 16, 80))


# per-slot ground point record gf[g, :]
G_XI, G_W, G_SLOPE, G_SINK, G_P, G_TAU, G_J, G_JSLOPE, G_DVT, G_FJ0, G_FJ1 = range(11)
# with lateral shear (``lat`` not empty; docs/theory.md "Lateral shear"), written only then: j_y [m],
# tau_y [Pa], the point's X [m], b dtau_x/dj_y (iv, sv) [N/m^2], dtau_y/dsinkage [Pa/m], dtau_y/dj_x,
# dtau_y/dj_y [Pa/m], dtau_y/dX at fixed sinkage through p [Pa/m], the committed j_y's slope in the
# label [-], dxi/d(X_a, Z_a, X_b, Z_b) of the point and dW/d(X_a, Z_a, X_b, Z_b) [m/m]
G_JY, G_TAUY, G_XP, G_FJY0, G_FJY1, G_TYS, G_TYJX, G_TYJY, G_TYX, G_JYS, G_DX0, G_DW0 = 11, 12, 13, 14, 15, 16, \
    17, 18, 19, 20, 21, 25
N_GF = 29
# context vector cx
X_A0, X_A1, X_B0, X_B1, X_N0, X_N1, X_T0, X_T1, X_VA0, X_VA1, X_VB0, X_VB1, X_L, X_SIGA = range(14)
N_CX = 14
# rows of the end-column context ce (6 columns: X, Z, phi of wheel 1, then of wheel N)
E_DN, E_DA, E_DB, E_DBETA, E_DL, E_DSIG, E_DVA, E_DVB, E_DVAD, E_DVBD = 0, 2, 4, 6, 7, 8, 9, 11, 13, 15
N_CE = 17


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _wrap_angle(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _ecol(j, nq):
    """Full q column of end column j (0-2: wheel 1, 3-5: wheel N)."""
    return j if j < 3 else nq - 6 + j


# ---------------------------------------------------------------- work array layout (one source)
@njit(cache=True, error_model="numpy")
def work_size(m, N, cap):
    """Sizes (floats, ints) of the work arrays of a segment with m nodes, N wheels and room
    for ``cap`` ground points (the carving in `_slot` and `solve_kernel`)."""
    n = m - 1
    nq = 3 * N
    cp = n * N
    slot = 23 * m + 21 * n + 12 * cp + 2 + N_GF * cap
    fl = 2 * slot + 106 * m + 42 * n + 20 + N_CE * 6 + 80 + 4 * nq + 4 * m * nq + 2 * nq + 2 * nq * nq
    it = 2 * (2 * cp + cap + 4) + 4 * nq + 1
    return fl, it


@njit(cache=True, error_model="numpy")
def out_layout(m, N, cap):
    """Offsets of the outputs in the float output array: F, J, Dm, Y, T, C, ground force,
    s, context (A, B, vA, vB, L, sigma_A), samples (8, cap: x, z, sinkage, p, tau, j, W and
    the element index), du/dq and du/dqdot of the free nodes (2 (m - 2), 3N) each; and the
    total. The segment allocates a fresh output array per solve: the solution owns it."""
    o = np.empty(13, np.int64)
    k = 0
    nf = 2 * max(m - 2, 0)
    sizes = (N * 3, 9 * N * N, 9 * N * N, m * 2, m - 1, N * 2, 2, m, 10, 8 * cap, 3 * N * nf, 3 * N * nf)
    for i in range(12):
        o[i] = k
        k += sizes[i]
    o[12] = k
    return o


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _take(w, o, n):
    return w[o:o + n], o + n


# ---------------------------------------------------------------- docs/theory.md Sec. 1-2 (context)

@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _lower_tangent(dx, dz, dr):
    """Normal n of the lower common external tangent of two circles (geometry.lower_tangent)
    for centre offset d = (dx, dz) and radius difference dr = r_first - r_last, with
    dn/dd as (dn00, dn01, dn10, dn11). ok False where the circles are too close (n is then
    that of a stand-off distance, only to keep the arithmetic finite)."""
    D = math.hypot(dx, dz)
    ok = D > abs(dr) * (1.0 + 1e-9) + 1e-12
    if not ok:
        D = abs(dr) + 1.0
    ex = dx / D
    ez = dz / D
    sg = dr / D
    cg = math.sqrt(1.0 - sg * sg)
    nx = sg * ex + cg * ez
    nz = sg * ez - cg * ex
    p00 = (1.0 - ex * ex) / D
    p01 = -ex * ez / D
    p11 = (1.0 - ez * ez) / D
    k = -dr / (D * D)
    kc = -(sg / cg) * k
    a0 = k * ex
    a1 = k * ez
    c0 = kc * ex
    c1 = kc * ez
    dn00 = ex * a0 + sg * p00 + ez * c0 + cg * p01
    dn01 = ex * a1 + sg * p01 + ez * c1 + cg * p11
    dn10 = ez * a0 + sg * p01 - ex * c0 - cg * p00
    dn11 = ez * a1 + sg * p11 - ex * c1 - cg * p01
    return ok, nx, nz, dn00, dn01, dn10, dn11


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _context(q, qdot, radii, cst, s0, ma, mb, cx, ce, s, d, dd):
    """Tangent points A, B and normal (geometry.lower_tangent), L, sigma_A, the node material
    coordinates s = s0 + a L + b sigma_A and the element lengths d, with their derivatives in
    the six end columns (the only q columns they depend on). Returns a status."""
    N = q.shape[0]
    m = s0.size
    r1 = radii[0]
    rN = radii[N - 1]
    x1 = q[0, 0]
    z1 = q[0, 1]
    dx = q[N - 1, 0] - x1
    dz = q[N - 1, 1] - z1
    dr = r1 - rN
    ok, nx, nz, dn00, dn01, dn10, dn11 = _lower_tangent(dx, dz, dr)
    status = 0 if ok else FAIL_GEOMETRY
    cx[X_A0] = x1 + r1 * nx
    cx[X_A1] = z1 + r1 * nz
    cx[X_B0] = x1 + dx + rN * nx
    cx[X_B1] = z1 + dz + rN * nz
    cx[X_N0] = nx
    cx[X_N1] = nz
    db0 = -nz * dn00 + nx * dn10
    db1 = -nz * dn01 + nx * dn11
    beta = math.atan2(nz, nx)
    for r in range(N_CE):
        for c in range(6):
            ce[r, c] = 0.0
    ce[E_DN, 0] = -dn00
    ce[E_DN, 1] = -dn01
    ce[E_DN + 1, 0] = -dn10
    ce[E_DN + 1, 1] = -dn11
    ce[E_DN, 3] = dn00
    ce[E_DN, 4] = dn01
    ce[E_DN + 1, 3] = dn10
    ce[E_DN + 1, 4] = dn11
    ce[E_DBETA, 0] = -db0
    ce[E_DBETA, 1] = -db1
    ce[E_DBETA, 3] = db0
    ce[E_DBETA, 4] = db1
    for r in range(2):
        for c in range(6):
            ce[E_DA + r, c] = r1 * ce[E_DN + r, c]
            ce[E_DB + r, c] = rN * ce[E_DN + r, c]
    ce[E_DA, 0] += 1.0
    ce[E_DA + 1, 1] += 1.0
    ce[E_DB, 3] += 1.0
    ce[E_DB + 1, 4] += 1.0
    dbeta = _wrap_angle(beta - cst[C_BETA_REF])
    dphi1 = q[0, 2] - cst[C_PHI1_REF]
    dphiN = q[N - 1, 2] - cst[C_PHIN_REF]
    L = cst[C_LREF] + r1 * (dphi1 - dbeta) - rN * (dphiN - dbeta)
    if status == 0 and not L > 0.0:
        status = FAIL_LENGTH
    sigA = cst[C_SIGA_REF] - r1 * (dphi1 - dbeta)
    for c in range(6):
        ce[E_DL, c] = (rN - r1) * ce[E_DBETA, c]
        ce[E_DSIG, c] = r1 * ce[E_DBETA, c]
    ce[E_DL, 2] += r1
    ce[E_DL, 5] -= rN
    ce[E_DSIG, 2] -= r1
    cx[X_L] = L
    cx[X_SIGA] = sigA
    for i in range(m):
        s[i] = s0[i] + ma[i] * L + mb[i] * sigA
    for e in range(m - 1):
        d[e] = s[e + 1] - s[e]
        if status == 0 and d[e] <= 1e-6 * L:
            status = FAIL_ELEMENT
        da = ma[e + 1] - ma[e]
        dbb = mb[e + 1] - mb[e]
        for c in range(6):
            dd[e, c] = da * ce[E_DL, c] + dbb * ce[E_DSIG, c]
    # rim tangent t = R90 n; rim velocities at A and B (Sec. 7)
    t0 = -nz
    t1 = nx
    cx[X_T0] = t0
    cx[X_T1] = t1
    wa = qdot[0, 2] * r1
    wb = qdot[N - 1, 2] * rN
    cx[X_VA0] = qdot[0, 0] + wa * t0
    cx[X_VA1] = qdot[0, 1] + wa * t1
    cx[X_VB0] = qdot[N - 1, 0] + wb * t0
    cx[X_VB1] = qdot[N - 1, 1] + wb * t1
    for c in range(6):
        ce[E_DVA, c] = wa * (-ce[E_DN + 1, c])
        ce[E_DVA + 1, c] = wa * ce[E_DN, c]
        ce[E_DVB, c] = wb * (-ce[E_DN + 1, c])
        ce[E_DVB + 1, c] = wb * ce[E_DN, c]
    ce[E_DVAD, 0] = 1.0
    ce[E_DVAD + 1, 1] = 1.0
    ce[E_DVAD, 2] = r1 * t0
    ce[E_DVAD + 1, 2] = r1 * t1
    ce[E_DVBD, 3] = 1.0
    ce[E_DVBD + 1, 4] = 1.0
    ce[E_DVBD, 5] = rN * t0
    ce[E_DVBD + 1, 5] = rN * t1
    return status


# ---------------------------------------------------------------- docs/theory.md Sec. 13, 15 (kink springs, inertia)
@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _node_lengths(d, dd, lbar, dlbar):
    """l_bar per node (half the end elements at A and B) and its end-column derivative."""
    m = d.size + 1
    lbar[0] = 0.5 * d[0]
    lbar[m - 1] = 0.5 * d[m - 2]
    for c in range(6):
        dlbar[0, c] = 0.5 * dd[0, c]
        dlbar[m - 1, c] = 0.5 * dd[m - 2, c]
    for i in range(1, m - 1):
        lbar[i] = 0.5 * (d[i - 1] + d[i])
        for c in range(6):
            dlbar[i, c] = 0.5 * (dd[i - 1, c] + dd[i, c])


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _kinks(lbar, dlbar, bend, is_pitch, EI, pin, kb, dkb):
    """Kink spring stiffness per node (`_element_laws.kink_stiffness`: the pin stiffness of a pitch
    track, EI / l_bar of a band; 0 without bending) and its end-column derivative."""
    for i in range(lbar.size):
        if not bend:
            kb[i] = 0.0
            f = 0.0
        else:
            kb[i], f = kink_stiffness(is_pitch, EI, pin, lbar[i])
        for c in range(6):
            dkb[i, c] = f * dlbar[i, c]


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _inertia(s, ma, mb, sigA, ce, lbar, dlbar, dt, mu, lab_c, nodes_c, vel_c, stiff, dstiff, yhat, dyhat):
    """Backward-Euler node stiffness m_i / dt^2 and predicted positions y_hat with their end-column
    derivatives (`_element_laws.node_inertia`, `_element_laws.predicted_position`)."""
    m = s.size
    for i in range(m):
        y0, y1, sl0, sl1 = predicted_position(sigA + s[i], lab_c, nodes_c, vel_c, dt)
        yhat[i, 0] = y0
        yhat[i, 1] = y1
        for col in range(6):
            dyhat[i, 0, col] = sl0 * (ma[i] * ce[E_DL, col] + (1.0 + mb[i]) * ce[E_DSIG, col])
        for col in range(6):
            dyhat[i, 1, col] = sl1 * (ma[i] * ce[E_DL, col] + (1.0 + mb[i]) * ce[E_DSIG, col])
        k, dk = node_inertia(mu, lbar[i], dt)
        stiff[i] = k
        for col in range(6):
            dstiff[i, col] = dk * dlbar[i, col]


# ---------------------------------------------------------------- docs/theory.md Sec. 3-7, 13 (one evaluation)
@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _kadd(B, idx, kk, ps, ar0, ar1, ac0, ac1, l00, l01, l10, l11):
    """B[idx] += -k (a_r a_c^T + psi loc) for one 2x2 block of a kink spring."""
    B[idx, 0, 0] += -kk * (ar0 * ac0 + ps * l00)
    B[idx, 0, 1] += -kk * (ar0 * ac1 + ps * l01)
    B[idx, 1, 0] += -kk * (ar1 * ac0 + ps * l10)
    B[idx, 1, 1] += -kk * (ar1 * ac1 + ps * l11)


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _theta_hessian(loc, o, h00, h01, h11):
    """Add d2(theta_e)/dz2 (scaled entries h) for the element whose first node is local block o / 2."""
    for bi in range(2):
        for bj in range(2):
            sgn = 1.0 if bi == bj else -1.0
            r0 = o + 2 * bi
            c0 = o + 2 * bj
            loc[r0, c0] += sgn * h00
            loc[r0, c0 + 1] += sgn * h01
            loc[r0 + 1, c0] += sgn * h01
            loc[r0 + 1, c0 + 1] += sgn * h11


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _clear_slot(P, D, U, Lo, U2, Lo2, kneg, psi, grad, E, gforce, isc):
    """Zero the sums of one evaluation slot (`_evaluate`) and its status record isc."""
    m = P.shape[0]
    n = m - 1
    for i in range(m):
        P[i, 0] = 0.0
        P[i, 1] = 0.0
        psi[i] = 0.0
        for r in range(2):
            for c in range(2):
                D[i, r, c] = 0.0
                U2[i, r, c] = 0.0
                Lo2[i, r, c] = 0.0
        for b3 in range(3):
            grad[i, b3, 0] = 0.0
            grad[i, b3, 1] = 0.0
    for e in range(n):
        for r in range(2):
            for c in range(2):
                U[e, r, c] = 0.0
                Lo[e, r, c] = 0.0
                kneg[e, r, c] = 0.0
        for c in range(4):
            E[e, c] = 0.0
    gforce[0] = 0.0
    gforce[1] = 0.0
    isc[0] = 0
    isc[1] = 0
    isc[2] = 0
    isc[3] = 0


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _string_and_contact(Y, d, q, radii, kwheel, cst, icst, gauss, P, D, U, Lo, T, Tp, lam, unit, kneg, pe, pw,
                        Fa, Fb, Ga, Gb, isc):
    """The string block of `_evaluate` (docs/theory.md Sec. 3-5): element pulls with their
    stiffness, self weight, and the radial wheel contact of every element-wheel pair (Gauss points
    on the chord inside the rim), added to P, D, U, Lo; the pairs' loads and stiffness sums in
    pe, pw, Fa, Fb, Ga, Gb (isc[1] their number, isc[3] = 1 if an element is in compression;
    isc[0] = e + 1 for an element e of zero length, the evaluation then stops)."""
    m = Y.shape[0]
    n = m - 1
    N = radii.size
    EA = cst[C_EA]
    eps = cst[C_EPS]
    wtr = cst[C_WIDTH_TR]
    weight = cst[C_WEIGHT]
    ngw = icst[I_NGW]
    npair = 0
    anyneg = False
    for e in range(n):
        dx = Y[e + 1, 0] - Y[e, 0]
        dz = Y[e + 1, 1] - Y[e, 1]
        ln, ex, ez, lm, t, tp, k00, k01, k11, kg00, kg01, kg11 = string_pull(dx, dz, d[e], EA, eps, wtr)
        if ln <= 0.0:
            isc[0] = e + 1
            return
        T[e] = t
        Tp[e] = tp
        lam[e] = lm
        unit[e, 0] = ex
        unit[e, 1] = ez
        P[e, 0] += t * ex
        P[e, 1] += t * ez
        P[e + 1, 0] -= t * ex
        P[e + 1, 1] -= t * ez
        D[e, 0, 0] -= k00
        D[e, 0, 1] -= k01
        D[e, 1, 0] -= k01
        D[e, 1, 1] -= k11
        D[e + 1, 0, 0] -= k00
        D[e + 1, 0, 1] -= k01
        D[e + 1, 1, 0] -= k01
        D[e + 1, 1, 1] -= k11
        U[e, 0, 0] += k00
        U[e, 0, 1] += k01
        U[e, 1, 0] += k01
        U[e, 1, 1] += k11
        Lo[e, 0, 0] += k00
        Lo[e, 0, 1] += k01
        Lo[e, 1, 0] += k01
        Lo[e, 1, 1] += k11
        if t < 0.0:
            anyneg = True
            kneg[e, 0, 0] = kg00
            kneg[e, 0, 1] = kg01
            kneg[e, 1, 0] = kg01
            kneg[e, 1, 1] = kg11
        if weight != 0.0:
            P[e, 1] -= 0.5 * weight * d[e]
            P[e + 1, 1] -= 0.5 * weight * d[e]
        # bounding boxes: a wheel whose box (radius + 1e-6 r) misses the element's cannot touch it
        if dx >= 0.0:
            bxl = Y[e, 0]
            bxh = Y[e + 1, 0]
        else:
            bxl = Y[e + 1, 0]
            bxh = Y[e, 0]
        if dz >= 0.0:
            bzl = Y[e, 1]
            bzh = Y[e + 1, 1]
        else:
            bzl = Y[e + 1, 1]
            bzh = Y[e, 1]
        for w in range(N):
            mg = radii[w] * (1.0 + 1e-6)
            qx = q[w, 0]
            qz = q[w, 1]
            if bxl > qx + mg or bxh < qx - mg or bzl > qz + mg or bzh < qz - mg:
                continue
            rax = Y[e, 0] - q[w, 0]
            raz = Y[e, 1] - q[w, 1]
            bq = 2.0 * (rax * dx + raz * dz)
            aq = ln * ln
            cq = rax * rax + raz * raz - radii[w] * radii[w]
            disc = bq * bq - 4.0 * aq * cq
            if disc <= 0.0:
                continue
            sq = math.sqrt(disc)
            x1 = max((-bq - sq) / (2.0 * aq), 0.0)
            x2 = min((-bq + sq) / (2.0 * aq), 1.0)
            if x2 <= x1:
                continue
            half = 0.5 * (x2 - x1)
            kw = kwheel[w]
            fs0 = fs1 = fa0 = fa1 = 0.0
            gs00 = gs01 = gs11 = 0.0
            gaa00 = gaa01 = gaa11 = 0.0
            gab00 = gab01 = gab11 = 0.0
            for k in range(ngw):
                xi = x1 + half * (1.0 + gauss[0, k])
                Wk = half * d[e] * gauss[1, k]
                f0, f1, g00, g01, g11 = wheel_contact_point(kw, radii[w], rax + xi * dx, raz + xi * dz, Wk)
                pa = 1.0 - xi
                fs0 += f0
                fs1 += f1
                fa0 += pa * f0
                fa1 += pa * f1
                gs00 += g00
                gs01 += g01
                gs11 += g11
                gaa00 += pa * pa * g00
                gaa01 += pa * pa * g01
                gaa11 += pa * pa * g11
                gab00 += pa * xi * g00
                gab01 += pa * xi * g01
                gab11 += pa * xi * g11
            ga00 = gaa00 + gab00
            ga01 = gaa01 + gab01
            ga11 = gaa11 + gab11
            gb00 = gs00 - ga00
            gb01 = gs01 - ga01
            gb11 = gs11 - ga11
            P[e, 0] += fa0
            P[e, 1] += fa1
            P[e + 1, 0] += fs0 - fa0
            P[e + 1, 1] += fs1 - fa1
            D[e, 0, 0] += gaa00
            D[e, 0, 1] += gaa01
            D[e, 1, 0] += gaa01
            D[e, 1, 1] += gaa11
            D[e + 1, 0, 0] += gb00 - gab00
            D[e + 1, 0, 1] += gb01 - gab01
            D[e + 1, 1, 0] += gb01 - gab01
            D[e + 1, 1, 1] += gb11 - gab11
            U[e, 0, 0] += gab00
            U[e, 0, 1] += gab01
            U[e, 1, 0] += gab01
            U[e, 1, 1] += gab11
            Lo[e, 0, 0] += gab00
            Lo[e, 0, 1] += gab01
            Lo[e, 1, 0] += gab01
            Lo[e, 1, 1] += gab11
            pe[npair] = e
            pw[npair] = w
            Fa[npair, 0] = fa0
            Fa[npair, 1] = fa1
            Fb[npair, 0] = fs0 - fa0
            Fb[npair, 1] = fs1 - fa1
            Ga[npair, 0, 0] = ga00
            Ga[npair, 0, 1] = ga01
            Ga[npair, 1, 0] = ga01
            Ga[npair, 1, 1] = ga11
            Gb[npair, 0, 0] = gb00
            Gb[npair, 0, 1] = gb01
            Gb[npair, 1, 0] = gb01
            Gb[npair, 1, 1] = gb11
            npair += 1
    isc[1] = npair
    isc[3] = 1 if anyneg else 0


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _kink_springs(Y, cx, kb, P, D, U, Lo, U2, Lo2, psi, grad, bscr, sm):
    """The kink springs' block of `_evaluate` (docs/theory.md Sec. 13): the kink angle psi and its
    gradient grad per node (the end nodes against the rim tangent), -k psi dpsi/dy added to P and
    its derivative to D, U, Lo and the second-neighbour blocks U2, Lo2 (bscr, sm: scratch)."""
    m = Y.shape[0]
    n = m - 1
    tx = cx[X_T0]
    tz = cx[X_T1]
    for e in range(n):
        dx = Y[e + 1, 0] - Y[e, 0]
        dz = Y[e + 1, 1] - Y[e, 1]
        l2 = dx * dx + dz * dz
        ln = math.sqrt(l2)
        bscr[e, 5] = dx / ln
        bscr[e, 6] = dz / ln
        bscr[e, 0] = -dz / l2
        bscr[e, 1] = dx / l2
        l4 = l2 * l2
        bscr[e, 2] = 2.0 * dx * dz / l4
        bscr[e, 3] = (dz * dz - dx * dx) / l4
        bscr[e, 4] = -2.0 * dx * dz / l4
    loc = sm[:36].reshape((6, 6))
    a = sm[36:42]
    for i in range(m):
        if kb[i] == 0.0:
            continue
        if 0 < i < m - 1:
            # interior node: the generic assembly below unrolled (same values, same order per entry)
            p = i - 1
            ps = math.atan2(bscr[p, 5] * bscr[i, 6] - bscr[p, 6] * bscr[i, 5],
                            bscr[p, 5] * bscr[i, 5] + bscr[p, 6] * bscr[i, 6])
            a0 = bscr[p, 0]
            a1 = bscr[p, 1]
            a2 = -bscr[p, 0] - bscr[i, 0]
            a3 = -bscr[p, 1] - bscr[i, 1]
            a4 = bscr[i, 0]
            a5 = bscr[i, 1]
            psi[i] = ps
            grad[i, 0, 0] = a0
            grad[i, 0, 1] = a1
            grad[i, 1, 0] = a2
            grad[i, 1, 1] = a3
            grad[i, 2, 0] = a4
            grad[i, 2, 1] = a5
            mo, kk = kink_moment(kb[i], ps)
            P[i - 1, 0] -= mo * a0
            P[i - 1, 1] -= mo * a1
            P[i, 0] -= mo * a2
            P[i, 1] -= mo * a3
            P[i + 1, 0] -= mo * a4
            P[i + 1, 1] -= mo * a5
            # local Hessian blocks: _theta_hessian(loc, 2, h_i) then _theta_hessian(loc, 0, -h_p)
            hi0 = bscr[i, 2]
            hi1 = bscr[i, 3]
            hi2 = bscr[i, 4]
            hp0 = -bscr[p, 2]
            hp1 = -bscr[p, 3]
            hp2 = -bscr[p, 4]
            # block (1, 1): both elements, the first added first
            m00 = (0.0 + 1.0 * hi0) + 1.0 * hp0
            m01 = (0.0 + 1.0 * hi1) + 1.0 * hp1
            m11 = (0.0 + 1.0 * hi2) + 1.0 * hp2
            _kadd(D, i - 1, kk, ps, a0, a1, a0, a1, 0.0 + 1.0 * hp0, 0.0 + 1.0 * hp1, 0.0 + 1.0 * hp1,
                  0.0 + 1.0 * hp2)
            _kadd(U, i - 1, kk, ps, a0, a1, a2, a3, 0.0 + -1.0 * hp0, 0.0 + -1.0 * hp1, 0.0 + -1.0 * hp1,
                  0.0 + -1.0 * hp2)
            _kadd(U2, i - 1, kk, ps, a0, a1, a4, a5, 0.0, 0.0, 0.0, 0.0)
            _kadd(Lo, i - 1, kk, ps, a2, a3, a0, a1, 0.0 + -1.0 * hp0, 0.0 + -1.0 * hp1, 0.0 + -1.0 * hp1,
                  0.0 + -1.0 * hp2)
            _kadd(D, i, kk, ps, a2, a3, a2, a3, m00, m01, m01, m11)
            _kadd(U, i, kk, ps, a2, a3, a4, a5, 0.0 + -1.0 * hi0, 0.0 + -1.0 * hi1, 0.0 + -1.0 * hi1,
                  0.0 + -1.0 * hi2)
            _kadd(Lo2, i - 1, kk, ps, a4, a5, a0, a1, 0.0, 0.0, 0.0, 0.0)
            _kadd(Lo, i, kk, ps, a4, a5, a2, a3, 0.0 + -1.0 * hi0, 0.0 + -1.0 * hi1, 0.0 + -1.0 * hi1,
                  0.0 + -1.0 * hi2)
            _kadd(D, i + 1, kk, ps, a4, a5, a4, a5, 0.0 + 1.0 * hi0, 0.0 + 1.0 * hi1, 0.0 + 1.0 * hi1,
                  0.0 + 1.0 * hi2)
            continue
        for r in range(6):
            a[r] = 0.0
            for c in range(6):
                loc[r, c] = 0.0
        if i == 0:
            ps = math.atan2(tx * bscr[0, 6] - tz * bscr[0, 5], tx * bscr[0, 5] + tz * bscr[0, 6])
            a[2] = -bscr[0, 0]
            a[3] = -bscr[0, 1]
            a[4] = bscr[0, 0]
            a[5] = bscr[0, 1]
            _theta_hessian(loc, _I2, bscr[0, 2], bscr[0, 3], bscr[0, 4])
        elif i == m - 1:
            e = n - 1
            ps = math.atan2(bscr[e, 5] * tz - bscr[e, 6] * tx, bscr[e, 5] * tx + bscr[e, 6] * tz)
            a[0] = bscr[e, 0]
            a[1] = bscr[e, 1]
            a[2] = -bscr[e, 0]
            a[3] = -bscr[e, 1]
            _theta_hessian(loc, _I0, -bscr[e, 2], -bscr[e, 3], -bscr[e, 4])
        else:
            p = i - 1
            ps = math.atan2(bscr[p, 5] * bscr[i, 6] - bscr[p, 6] * bscr[i, 5],
                            bscr[p, 5] * bscr[i, 5] + bscr[p, 6] * bscr[i, 6])
            a[0] = bscr[p, 0]
            a[1] = bscr[p, 1]
            a[2] = -bscr[p, 0] - bscr[i, 0]
            a[3] = -bscr[p, 1] - bscr[i, 1]
            a[4] = bscr[i, 0]
            a[5] = bscr[i, 1]
            _theta_hessian(loc, _I2, bscr[i, 2], bscr[i, 3], bscr[i, 4])
            _theta_hessian(loc, _I0, -bscr[p, 2], -bscr[p, 3], -bscr[p, 4])
        psi[i] = ps
        for b3 in range(3):
            grad[i, b3, 0] = a[2 * b3]
            grad[i, b3, 1] = a[2 * b3 + 1]
        mo, kk = kink_moment(kb[i], ps)
        for b3 in range(3):
            node = i - 1 + b3
            if node < 0 or node > n:
                continue
            P[node, 0] -= mo * a[2 * b3]
            P[node, 1] -= mo * a[2 * b3 + 1]
        # dP/dz = -k (a a^T + psi d2psi)
        for bi in range(3):
            ni = i - 1 + bi
            if ni < 0 or ni > n:
                continue
            for bj in range(3):
                nj = i - 1 + bj
                if nj < 0 or nj > n:
                    continue
                for r in range(2):
                    for c in range(2):
                        v = -kk * (a[2 * bi + r] * a[2 * bj + c] + ps * loc[2 * bi + r, 2 * bj + c])
                        if nj == ni:
                            D[ni, r, c] += v
                        elif nj == ni + 1:
                            U[ni, r, c] += v
                        elif nj == ni - 1:
                            Lo[nj, r, c] += v
                        elif nj == ni + 2:
                            U2[ni, r, c] += v
                        else:
                            Lo2[nj, r, c] += v


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _inertia_forces(Y, istiff, yhat, P, D):
    """The inertia block of `_evaluate` (docs/theory.md Sec. 15): -m_i / dt^2 (y_i - y_hat_i) on
    the free nodes, added to P and its derivative to D."""
    m = Y.shape[0]
    for i in range(1, m - 1):
        P[i, 0] -= istiff[i] * (Y[i, 0] - yhat[i, 0])
        P[i, 1] -= istiff[i] * (Y[i, 1] - yhat[i, 1])
        D[i, 0, 0] -= istiff[i]
        D[i, 1, 1] -= istiff[i]


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _evaluate(Y, ev, d, s, cx, dt, q, radii, kwheel, cst, icst, kb, inertia, istiff, yhat, terr, gauss,
              svals, sfirst, lat, bk, bscr, sm, nodes_c):
    """Nodal forces P with their 2x2 position-derivative blocks, written into the slot ``ev``
    (string and wheel contact, kink springs, inertia, soil quadrature: one compiled function
    each), plus the per-pair and per-point data the condensation needs.
    isc = (status, pairs, points, any T < 0)."""
    (P, D, U, Lo, U2, Lo2, T, Tp, lam, unit, kneg, psi, grad, pe, pw, Fa, Fb, Ga, Gb, E, gforce, gi, gf,
     isc) = ev
    _clear_slot(P, D, U, Lo, U2, Lo2, kneg, psi, grad, E, gforce, isc)
    # --- string (Sec. 3) and radial wheel contact (Sec. 4)
    _string_and_contact(Y, d, q, radii, kwheel, cst, icst, gauss, P, D, U, Lo, T, Tp, lam, unit, kneg, pe, pw,
                        Fa, Fb, Ga, Gb, isc)
    if isc[0] != 0:
        return
    # --- kink springs (Sec. 13)
    if icst[I_BEND]:
        _kink_springs(Y, cx, kb, P, D, U, Lo, U2, Lo2, psi, grad, bscr, sm)
    # --- track inertia (Sec. 15)
    if inertia:
        _inertia_forces(Y, istiff, yhat, P, D)
    if not icst[I_GROUND]:
        return
    # --- soil contact (Sec. 5-7)
    _soil_contact(Y, P, D, U, Lo, E, gforce, gi, gf, isc, Y.shape[0] - 1, d, s, cx, dt, cst, icst, terr, gauss,
                  svals, sfirst, bk, sm, nodes_c, q, lat)



@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _bracket(X, q, lat):
    """The wheels around X [m] (wheel centres q[:, 0] ascending) and the lateral velocity there:
    (a, t_v, t_f, v_y [m/s], dv_y/dX [1/s]). a is the first of the two wheels a, a + 1 (0 before the
    first wheel, N - 2 past the last); t_f = (X - X_a) / (X_b - X_a) the lever rule's weight of wheel
    b (extrapolated outside: the force and its moment about any vertical axis stay exact); v_y the
    linear interpolation of lat[:N] between them with weight t_v of wheel b, clamped to the end
    wheel's v_y outside (t_v 0 or 1, dv_y/dX = 0)."""
    N = q.shape[0]
    if X <= q[0, 0]:
        return 0, 0.0, (X - q[0, 0]) / (q[1, 0] - q[0, 0]), lat[0], 0.0
    if X >= q[N - 1, 0]:
        return N - 2, 1.0, (X - q[N - 2, 0]) / (q[N - 1, 0] - q[N - 2, 0]), lat[N - 1], 0.0
    a = 0
    while q[a + 1, 0] < X:
        a += 1
    h = q[a + 1, 0] - q[a, 0]
    t = (X - q[a, 0]) / h
    dv = lat[a + 1] - lat[a]
    return a, t, t, lat[a] + t * dv, dv / h


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT)
def _soil_contact(Y, P, D, U, Lo, E, gforce, gi, gf, isc, n, d, s, cx, dt, cst, icst, terr, gauss, svals, sfirst,
                  bk, sm, nodes_c, q, lat):
    """The soil block of `_evaluate` (docs/theory.md Sec. 5-7): the elements split into parts at the
    terrain breakpoints and the sinkage levels, Gauss points, Bekker pressure and Janosi-Hanamoto
    shear, their sums added to E, P, D, U, Lo and gforce, the points' records in gi, gf (isc[2] their
    number; isc[0] = -1 when gi has no room). A function of its own: numba compiles it apart from
    the string and contact blocks (on the second process of a first compilation).

    ``lat`` empty: the planar model (Janosi-Hanamoto on j_x). Otherwise lateral shear (docs/theory.md
    "Lateral shear"): lat = (v_y of the N wheel centres [m/s], the first grid index of the committed
    lateral field, its values j_y [m]); each point's j_y = j_y,c(label) + v_y(X) dt, v_y linear in X
    between the wheels around X (`_bracket`), and the shear is `resultant_shear` on (j_x, j_y): tau_x
    enters the loads with its exact derivatives (j_y moves with the label and, through v_y(X), with X)."""
    nb = icst[I_NB]
    nlev = icst[I_NLEV]
    txp = terr[:nb + 2]
    bp = terr[1:nb + 1]
    tslope = terr[nb + 2:2 * nb + 3]
    tinter = terr[2 * nb + 3:3 * nb + 4]
    levels = terr[3 * nb + 4:3 * nb + 4 + nlev]
    ngg = icst[I_NGG]
    ncut = 2 + nlev
    cv = sm[42:46]
    cs = sm[46:62].reshape((4, 4))
    cap = gi.size
    b = cst[C_B]
    sp = cst[C_SPACING]
    nv = svals.size
    L = cx[X_L]
    sigA = cx[X_SIGA]
    vA0 = cx[X_VA0]
    vA1 = cx[X_VA1]
    vB0 = cx[X_VB0]
    vB1 = cx[X_VB1]
    bk_d0 = bk[2]
    slab = bk[:5]
    kind = icst[I_KIND]
    mem = icst[I_MEM] != 0
    nmem = icst[I_NMEM]
    mo = 3 * nb + 4 + nlev
    mfull = terr[mo:mo + nmem]
    mold = terr[mo + nmem:mo + 2 * nmem]
    mfirst = cst[C_MFIRST]
    msp = cst[C_MSP]
    leadx = cst[C_LEADX]
    leads = cst[C_LEADS]
    ramp = cst[C_RAMP]
    k0 = cst[C_K0]
    Au = cst[C_AU]
    dpz = 0.0
    dzmx = 0.0
    rdamp = cst[C_RDAMP]
    # the soil's vertical damping needs a step and the committed track (Sec. 17); with the track of
    # the commit before it too (I_NC1), the second-order rate
    nc1 = icst[I_NC1] if icst[I_NC1] > 0 else nodes_c.shape[0]
    ncur = nodes_c[:nc1]
    nprev = nodes_c[nc1:]
    bdf2 = nprev.shape[0] >= 2
    damp = rdamp > 0.0 and dt > 0.0 and ncur.shape[0] >= 2
    idt = 1.0 / dt if damp else 0.0
    coh = cst[C_COH]
    tanphi = cst[C_TANPHI]
    iKsh = 1.0 / cst[C_SK_SHEAR]
    isp = 1.0 / sp
    iL = 1.0 / L
    lat_on = lat.size > 0
    NW = q.shape[0]
    nvy = lat.size - NW - 1 if lat_on else 0
    yfirst = lat[NW] if lat_on else 0.0
    npt = 0
    for e in range(n):
        Xa = Y[e, 0]
        Za = Y[e, 1]
        dX = Y[e + 1, 0] - Xa
        dZ = Y[e + 1, 1] - Za
        pa_ = np.searchsorted(bp, Xa, side="right")
        pb_ = np.searchsorted(bp, Y[e + 1, 0], side="right")
        kinked = pa_ != pb_ and abs(dX) > 1e-12
        if kinked:
            plo = min(pa_, pb_)
            cnt = abs(pb_ - pa_) + 1
        else:
            plo = pa_
            cnt = 1
        de = d[e]
        # this element's soil sums, kept in registers and added to E, P, D, U, Lo, gforce once at the end
        # (the arrays are views of one work buffer: stores into them cannot be kept in registers)
        se0 = se1 = se2 = se3 = 0.0
        sg0 = sg1 = 0.0
        da00 = da01 = da10 = da11 = 0.0
        db00 = db01 = db10 = db11 = 0.0
        u00 = u01 = u10 = u11 = 0.0
        lo00 = lo01 = lo10 = lo11 = 0.0
        for jj in range(cnt):
            piece = plo + jj
            for c in range(ncut):
                for qq in range(4):
                    cs[c, qq] = 0.0
            if kinked:
                t1 = (txp[piece] - Xa) / dX
                t2 = (txp[piece + 1] - Xa) / dX
                xl = max(min(t1, t2), 0.0)
                xr = min(max(t1, t2), 1.0)
                if xl > 0.0:
                    cs[0, 0] = (xl - 1.0) / dX
                    cs[0, 2] = -xl / dX
                if xr < 1.0:
                    cs[1, 0] = (xr - 1.0) / dX
                    cs[1, 2] = -xr / dX
            else:
                xl = 0.0
                xr = 1.0
            if xr <= xl:
                continue
            sl = tslope[piece]
            d0 = tinter[piece] + sl * Xa - Za
            kk = sl * dX - dZ
            cv[0] = xl
            cv[1] = xr
            for c in range(nlev):
                i = 2 + c
                if kk != 0.0:
                    xc = (levels[c] - d0) / kk
                else:
                    xc = -1.0
                if kk != 0.0 and xl < xc < xr:
                    cv[i] = xc
                    cs[i, 0] = -sl * (1.0 - xc) / kk
                    cs[i, 1] = (1.0 - xc) / kk
                    cs[i, 2] = -sl * xc / kk
                    cs[i, 3] = xc / kk
                elif xc <= xl:
                    cv[i] = xl
                    for qq in range(4):
                        cs[i, qq] = cs[0, qq]
                else:
                    cv[i] = xr
                    for qq in range(4):
                        cs[i, qq] = cs[1, qq]
            for a1 in range(1, ncut):          # insertion sort of the cuts with their sensitivities
                b1 = a1
                while b1 > 0 and cv[b1 - 1] > cv[b1]:
                    tmp = cv[b1 - 1]
                    cv[b1 - 1] = cv[b1]
                    cv[b1] = tmp
                    for qq in range(4):
                        tq = cs[b1 - 1, qq]
                        cs[b1 - 1, qq] = cs[b1, qq]
                        cs[b1, qq] = tq
                    b1 -= 1
            iv = 1.0 / math.sqrt(1.0 + sl * sl)
            sv = sl * iv
            vAt = vA0 * iv + vA1 * sv
            dvt = (vB0 - vA0) * iv + (vB1 - vA1) * sv
            for c in range(ncut - 1):
                x1 = cv[c]
                x2 = cv[c + 1]
                if not x2 > x1:
                    continue
                if not d0 + kk * 0.5 * (x1 + x2) > 0.0:
                    continue
                span = x2 - x1
                if npt + ngg > cap:
                    isc[0] = -1
                    isc[2] = npt + ngg
                    return
                clo0 = clo1 = clo2 = clo3 = 0.0
                chi0 = chi1 = chi2 = chi3 = 0.0
                for k in range(ngg):
                    tk = 0.5 * (1.0 + gauss[2, k])
                    x = x1 + span * tk
                    Wg = 0.5 * span * de * gauss[3, k]
                    sink = d0 + kk * x
                    # ShearField.sample: committed j at the label, linear in the grid
                    sg = s[e] + x * de
                    jc = 0.0
                    js = 0.0
                    if nv >= 2:
                        tq = (sigA + sg) / sp - sfirst
                        ins = tq >= 0.0 and tq <= nv - 1
                        ii = int(min(max(tq, 0.0), nv - 2))
                        v0 = svals[ii]
                        dv = svals[ii + 1] - v0
                        if ins:
                            jc = v0 + (tq - ii) * dv
                            js = dv * isp
                    ratio = sg * iL
                    jv = jc + (vAt + ratio * dvt) * dt
                    jy = 0.0
                    jys = 0.0
                    dvy = 0.0
                    Xp = 0.0
                    if lat_on:
                        # the committed lateral field at the label, as j_x's; v_y between the wheels
                        jyc = 0.0
                        if nvy >= 2:
                            ty_ = (sigA + sg) / sp - yfirst
                            iny = ty_ >= 0.0 and ty_ <= nvy - 1
                            iy = int(min(max(ty_, 0.0), nvy - 2))
                            y0 = lat[NW + 1 + iy]
                            dy_ = lat[NW + 2 + iy] - y0
                            if iny:
                                jyc = y0 + (ty_ - iy) * dy_
                                jys = dy_ * isp
                        Xp = Xa + x * dX
                        _ia, _tv, _tf, vy, dvy = _bracket(Xp, q, lat)
                        jy = jyc + vy * dt
                    # pressure (Sec. 5, 16) and Janosi-Hanamoto shear (Sec. 6): `_soil_laws`
                    px = 0.0
                    zfl = 0.0                          # the rut's floor (soil memory with damping)
                    dzfl = 0.0
                    if mem:
                        zmx, dzmx = ramped_max_sinkage(Xa + x * dX, mfull, mold, mfirst, msp, leadx, leads, ramp)
                        if damp:
                            p, dp, dpz, zfl, dzfl = repeated_loading_floor(kind, sink, zmx, slab, k0, Au)
                            dzfl *= dzmx
                        else:
                            p, dp, dpz = repeated_loading(kind, sink, zmx, slab, k0, Au)
                        px = dpz * dzmx
                    else:
                        p, dp = virgin_pressure(kind, sink, slab)
                    if damp:
                        # the soil's sinkage at this X at the last commit: h(X) - Z_c(X) = sink + Z - Z_c(X)
                        zcp, dzcp = polygon_height(Xa + x * dX, ncur)
                        if bdf2:
                            zpp, dzpp = polygon_height(Xa + x * dX, nprev)
                            p, dp, px = viscous_pressure_bdf2(p, dp, px, sink, sink + (Za + x * dZ) - zcp, sl - dzcp,
                                                              sink + (Za + x * dZ) - zpp, sl - dzpp, zfl, dzfl,
                                                              rdamp, idt)
                        else:
                            p, dp, px = viscous_pressure(p, dp, px, sink, sink + (Za + x * dZ) - zcp, sl - dzcp, zfl,
                                                         dzfl, rdamp, idt)
                    tauy = tyy_p = txjy = tyjx = tyjy = tyy_d = fjy0 = fjy1 = 0.0
                    if lat_on:
                        (tau, tauy, tau_p, tyy_p, tau_j, txjy, tyjx, tyjy, tau_d,
                         tyy_d) = resultant_shear(p, jv, jy, sink, coh, tanphi, iKsh, bk_d0)
                    else:
                        tau, tau_p, tau_j, tau_d = janosi_hanamoto(p, jv, sink, coh, tanphi, iKsh, bk_d0)
                    f0 = b * (-p * sv + tau * iv)
                    f1 = b * (p * iv + tau * sv)
                    td = tau_p * dp + tau_d
                    fd0 = b * (-dp * sv + td * iv)
                    fd1 = b * (dp * iv + td * sv)
                    btj = b * tau_j
                    fj0 = btj * iv
                    fj1 = btj * sv
                    djdxi = de * (js + dt * dvt * iL)
                    fxi0 = fd0 * kk + fj0 * djdxi
                    fxi1 = fd1 * kk + fj1 * djdxi
                    # gX: df/dX at fixed sinkage and j, on the X columns of the element's nodes
                    gX0 = 0.0
                    gX1 = 0.0
                    if px != 0.0:
                        # z_max(X) and the committed soil sinkage move with the point (core/soil.py)
                        gX0 = b * (-sv + tau_p * iv) * px
                        gX1 = b * (iv + tau_p * sv) * px
                        fxi0 += gX0 * dX
                        fxi1 += gX1 * dX
                    if lat_on:
                        # j_y(label, X): along the element with the label and with X (v_y(X) dt), and
                        # at fixed xi with the X of the element's nodes
                        fjy0 = b * txjy * iv
                        fjy1 = b * txjy * sv
                        djy = de * jys + dt * dvy * dX
                        fxi0 += fjy0 * djy
                        fxi1 += fjy1 * djy
                        gX0 += fjy0 * dt * dvy
                        gX1 += fjy1 * dt * dvy
                    if px != 0.0 or lat_on:
                        wa_ = Wg * (1.0 - x)
                        wb_ = Wg * x
                        da00 += wa_ * (1.0 - x) * gX0
                        da10 += wa_ * (1.0 - x) * gX1
                        db00 += wb_ * x * gX0
                        db10 += wb_ * x * gX1
                        u00 += wa_ * x * gX0
                        u10 += wa_ * x * gX1
                        lo00 += wb_ * (1.0 - x) * gX0
                        lo10 += wb_ * (1.0 - x) * gX1
                    # assembly (_kernels.ground_assemble)
                    pa = 1.0 - x
                    pb = x
                    w0 = Wg * f0
                    w1 = Wg * f1
                    sg0 += w0
                    sg1 += w1
                    se0 += pa * w0
                    se1 += pa * w1
                    se2 += pb * w0
                    se3 += pb * w1
                    g00 = Wg * fd0 * sl
                    g01 = -Wg * fd0
                    g10 = Wg * fd1 * sl
                    g11 = -Wg * fd1
                    aa = pa * pa
                    ab = pa * pb
                    bb = pb * pb
                    da00 += aa * g00
                    da01 += aa * g01
                    da10 += aa * g10
                    da11 += aa * g11
                    db00 += bb * g00
                    db01 += bb * g01
                    db10 += bb * g10
                    db11 += bb * g11
                    u00 += ab * g00
                    u01 += ab * g01
                    u10 += ab * g10
                    u11 += ab * g11
                    lo00 += ab * g00
                    lo01 += ab * g01
                    lo10 += ab * g10
                    lo11 += ab * g11
                    # moving end points of the part: d/dxi of phi_n f at this Gauss point
                    rr = Wg / span
                    A_ = Wg * (-f0 + pa * fxi0)
                    B_ = rr * (pa * f0)
                    clo0 += A_ * (1.0 - tk) - B_
                    chi0 += A_ * tk + B_
                    A_ = Wg * (-f1 + pa * fxi1)
                    B_ = rr * (pa * f1)
                    clo1 += A_ * (1.0 - tk) - B_
                    chi1 += A_ * tk + B_
                    A_ = Wg * (f0 + pb * fxi0)
                    B_ = rr * (pb * f0)
                    clo2 += A_ * (1.0 - tk) - B_
                    chi2 += A_ * tk + B_
                    A_ = Wg * (f1 + pb * fxi1)
                    B_ = rr * (pb * f1)
                    clo3 += A_ * (1.0 - tk) - B_
                    chi3 += A_ * tk + B_
                    gi[npt] = e
                    gf[npt, G_XI] = x
                    gf[npt, G_W] = Wg
                    gf[npt, G_SLOPE] = sl
                    gf[npt, G_SINK] = sink
                    gf[npt, G_P] = p
                    gf[npt, G_TAU] = tau
                    gf[npt, G_J] = jv
                    gf[npt, G_JSLOPE] = js
                    gf[npt, G_DVT] = dvt
                    gf[npt, G_FJ0] = fj0
                    gf[npt, G_FJ1] = fj1
                    if lat_on:
                        gf[npt, G_JY] = jy
                        gf[npt, G_TAUY] = tauy
                        gf[npt, G_XP] = Xp
                        gf[npt, G_FJY0] = fjy0
                        gf[npt, G_FJY1] = fjy1
                        gf[npt, G_TYS] = tyy_p * dp + tyy_d
                        gf[npt, G_TYJX] = tyjx
                        gf[npt, G_TYJY] = tyjy
                        gf[npt, G_TYX] = tyy_p * px
                        gf[npt, G_JYS] = jys
                        for qq in range(4):
                            gf[npt, G_DX0 + qq] = (1.0 - tk) * cs[c, qq] + tk * cs[c + 1, qq]
                            gf[npt, G_DW0 + qq] = rr * (cs[c + 1, qq] - cs[c, qq])
                    npt += 1
                # moving end points of the part
                ca0 = cs[c, 0]
                ca1 = cs[c, 1]
                ca2 = cs[c, 2]
                ca3 = cs[c, 3]
                cb0 = cs[c + 1, 0]
                cb1 = cs[c + 1, 1]
                cb2 = cs[c + 1, 2]
                cb3 = cs[c + 1, 3]
                da00 += clo0 * ca0 + chi0 * cb0
                da01 += clo0 * ca1 + chi0 * cb1
                u00 += clo0 * ca2 + chi0 * cb2
                u01 += clo0 * ca3 + chi0 * cb3
                da10 += clo1 * ca0 + chi1 * cb0
                da11 += clo1 * ca1 + chi1 * cb1
                u10 += clo1 * ca2 + chi1 * cb2
                u11 += clo1 * ca3 + chi1 * cb3
                lo00 += clo2 * ca0 + chi2 * cb0
                lo01 += clo2 * ca1 + chi2 * cb1
                db00 += clo2 * ca2 + chi2 * cb2
                db01 += clo2 * ca3 + chi2 * cb3
                lo10 += clo3 * ca0 + chi3 * cb0
                lo11 += clo3 * ca1 + chi3 * cb1
                db10 += clo3 * ca2 + chi3 * cb2
                db11 += clo3 * ca3 + chi3 * cb3
        gforce[0] += sg0
        gforce[1] += sg1
        E[e, 0] += se0
        E[e, 1] += se1
        E[e, 2] += se2
        E[e, 3] += se3
        P[e, 0] += se0
        P[e, 1] += se1
        P[e + 1, 0] += se2
        P[e + 1, 1] += se3
        D[e, 0, 0] += da00
        D[e, 0, 1] += da01
        D[e, 1, 0] += da10
        D[e, 1, 1] += da11
        D[e + 1, 0, 0] += db00
        D[e + 1, 0, 1] += db01
        D[e + 1, 1, 0] += db10
        D[e + 1, 1, 1] += db11
        U[e, 0, 0] += u00
        U[e, 0, 1] += u01
        U[e, 1, 0] += u10
        U[e, 1, 1] += u11
        Lo[e, 0, 0] += lo00
        Lo[e, 0, 1] += lo01
        Lo[e, 1, 0] += lo10
        Lo[e, 1, 1] += lo11
    isc[2] = npt


# ---------------------------------------------------------------- docs/theory.md Sec. 9 (convergence)
@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _residual_norm(P, T, Y, d, L, cst):
    m = P.shape[0]
    tmax = 0.0
    for e in range(T.size):
        tmax = max(tmax, abs(T[e]))
    scale = max(tmax, abs(P[0, 0]), abs(P[0, 1]), abs(P[m - 1, 0]), abs(P[m - 1, 1]),
                cst[C_MU] * max(abs(cst[C_GRAV]), 1e-9) * L, 1e-9)
    rmax = 0.0
    for i in range(1, m - 1):
        rmax = max(rmax, abs(P[i, 0]), abs(P[i, 1]))
    res = rmax / scale if m > 2 else 0.0
    ymax = 0.0
    for i in range(m):
        ymax = max(ymax, abs(Y[i, 0]), abs(Y[i, 1]))
    dmin = math.inf
    for e in range(d.size):
        dmin = min(dmin, d[e])
    floor = 64.0 * 2.220446049250313e-16 * cst[C_EA] * ymax / dmin
    return res, res <= max(cst[C_TOL], floor / scale)


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _free_norm(P):
    acc = 0.0
    for i in range(1, P.shape[0] - 1):
        acc += P[i, 0] * P[i, 0] + P[i, 1] * P[i, 1]
    return math.sqrt(acc)


# ---------------------------------------------------------------- docs/theory.md Sec. 4, 9 (2x2 block band, LU)
@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _kband(D, U, Lo, U2, Lo2, kneg, use_kneg, bend, K, nb):
    """K = -dR/du of the free nodes as 2x2 blocks, K[f, 2 + o] = block (f, f + o), |o| <= 2,
    written row by row in one pass (zeros outside the band). Returns the largest |entry|
    (the pivot scale of `_block_lu`)."""
    scale = 0.0
    for f in range(nb):
        k = f + 1
        for r in range(2):
            for c in range(2):
                v = D[k, r, c]
                if use_kneg:
                    v += kneg[k, r, c] + kneg[k - 1, r, c]
                K[f, 2, r, c] = -v
                if f >= 1:
                    lo = Lo[f, r, c]
                    if use_kneg:
                        lo -= kneg[f, r, c]
                    K[f, 1, r, c] = -lo
                else:
                    K[f, 1, r, c] = 0.0
                if f + 1 < nb:
                    u = U[k, r, c]
                    if use_kneg:
                        u -= kneg[k, r, c]
                    K[f, 3, r, c] = -u
                else:
                    K[f, 3, r, c] = 0.0
                K[f, 0, r, c] = -Lo2[f - 1, r, c] if (bend and f >= 2) else 0.0
                K[f, 4, r, c] = -U2[k, r, c] if (bend and f + 2 < nb) else 0.0
                for o in range(5):
                    scale = max(scale, abs(K[f, o, r, c]))
    return scale


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _symmetric_part(K, nb, bw):
    """(K + K^T) / 2 in place, for the 2x2 block band of `_kband` (block (f, f + o) in K[f, 2 + o])."""
    for f in range(nb):
        a = 0.5 * (K[f, 2, 0, 1] + K[f, 2, 1, 0])
        K[f, 2, 0, 1] = a
        K[f, 2, 1, 0] = a
        for o in range(1, bw + 1):
            g = f + o
            if g >= nb:
                break
            for r in range(2):
                for c in range(2):
                    v = 0.5 * (K[f, 2 + o, r, c] + K[g, 2 - o, c, r])
                    K[f, 2 + o, r, c] = v
                    K[g, 2 - o, c, r] = v


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _block_lu(K, nb, bw, scale, positive=False):
    """In-place block LU without pivoting (the diagonal blocks are replaced by their inverses,
    the sub-diagonal ones by the multipliers). The pivots checked are those of the scalar LU
    without pivoting; False if one is small (the reference path pivots), or with ``positive``
    if one is not positive (for a symmetric K: K is not positive definite, Sylvester's
    criterion, as LAPACK's Cholesky dpbtrf decides). ``scale``: the largest |entry| of K
    (`_kband`'s), negative to compute it here."""
    if scale < 0.0:
        scale = 0.0
        for f in range(nb):
            for o in range(5):
                for r in range(2):
                    for c in range(2):
                        scale = max(scale, abs(K[f, o, r, c]))
    if not (scale > 0.0 and scale < math.inf):
        return False
    tiny = 1e-12 * scale
    for k in range(nb):
        a = K[k, 2, 0, 0]
        b = K[k, 2, 0, 1]
        c = K[k, 2, 1, 0]
        dd = K[k, 2, 1, 1]
        if not abs(a) > tiny or (positive and not a > 0.0):
            return False
        u = dd - (c / a) * b
        if not abs(u) > tiny or (positive and not u > 0.0):
            return False
        det = a * u
        i00 = dd / det
        i01 = -b / det
        i10 = -c / det
        i11 = a / det
        K[k, 2, 0, 0] = i00
        K[k, 2, 0, 1] = i01
        K[k, 2, 1, 0] = i10
        K[k, 2, 1, 1] = i11
        for ii in range(1, bw + 1):
            i = k + ii
            if i >= nb:
                break
            x00 = K[i, 2 - ii, 0, 0]
            x01 = K[i, 2 - ii, 0, 1]
            x10 = K[i, 2 - ii, 1, 0]
            x11 = K[i, 2 - ii, 1, 1]
            l00 = x00 * i00 + x01 * i10
            l01 = x00 * i01 + x01 * i11
            l10 = x10 * i00 + x11 * i10
            l11 = x10 * i01 + x11 * i11
            K[i, 2 - ii, 0, 0] = l00
            K[i, 2 - ii, 0, 1] = l01
            K[i, 2 - ii, 1, 0] = l10
            K[i, 2 - ii, 1, 1] = l11
            for jj in range(1, bw + 1):
                if k + jj >= nb:
                    break
                u00 = K[k, 2 + jj, 0, 0]
                u01 = K[k, 2 + jj, 0, 1]
                u10 = K[k, 2 + jj, 1, 0]
                u11 = K[k, 2 + jj, 1, 1]
                o = 2 + jj - ii
                K[i, o, 0, 0] -= l00 * u00 + l01 * u10
                K[i, o, 0, 1] -= l00 * u01 + l01 * u11
                K[i, o, 1, 0] -= l10 * u00 + l11 * u10
                K[i, o, 1, 1] -= l10 * u01 + l11 * u11
    return True


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _block_solve(K, nb, bw, R, nc):
    """Solve with the factors of `_block_lu`; R (2 nb, >= nc) overwritten in its first nc columns.
    One pass over the columns per block row (forward: both multipliers; backward: both upper
    blocks and the inverse diagonal block), in the same order of operations as one pass per block."""
    for i in range(nb):
        nn = min(bw, i)
        if nn == 0:
            continue
        a00 = K[i, 1, 0, 0]
        a01 = K[i, 1, 0, 1]
        a10 = K[i, 1, 1, 0]
        a11 = K[i, 1, 1, 1]
        k1 = 2 * (i - 1)
        if nn == 1:
            for c in range(nc):
                r0 = R[k1, c]
                r1 = R[k1 + 1, c]
                R[2 * i, c] -= a00 * r0 + a01 * r1
                R[2 * i + 1, c] -= a10 * r0 + a11 * r1
        else:
            b00 = K[i, 0, 0, 0]
            b01 = K[i, 0, 0, 1]
            b10 = K[i, 0, 1, 0]
            b11 = K[i, 0, 1, 1]
            k2 = 2 * (i - 2)
            for c in range(nc):
                r0 = R[k1, c]
                r1 = R[k1 + 1, c]
                s0 = R[k2, c]
                s1 = R[k2 + 1, c]
                R[2 * i, c] = (R[2 * i, c] - (a00 * r0 + a01 * r1)) - (b00 * s0 + b01 * s1)
                R[2 * i + 1, c] = (R[2 * i + 1, c] - (a10 * r0 + a11 * r1)) - (b10 * s0 + b11 * s1)
    for i in range(nb - 1, -1, -1):
        nn = min(bw, nb - 1 - i)
        i00 = K[i, 2, 0, 0]
        i01 = K[i, 2, 0, 1]
        i10 = K[i, 2, 1, 0]
        i11 = K[i, 2, 1, 1]
        if nn == 0:
            for c in range(nc):
                x0 = R[2 * i, c]
                x1 = R[2 * i + 1, c]
                R[2 * i, c] = i00 * x0 + i01 * x1
                R[2 * i + 1, c] = i10 * x0 + i11 * x1
            continue
        u00 = K[i, 3, 0, 0]
        u01 = K[i, 3, 0, 1]
        u10 = K[i, 3, 1, 0]
        u11 = K[i, 3, 1, 1]
        j1 = 2 * (i + 1)
        if nn == 1:
            for c in range(nc):
                r0 = R[j1, c]
                r1 = R[j1 + 1, c]
                x0 = R[2 * i, c] - (u00 * r0 + u01 * r1)
                x1 = R[2 * i + 1, c] - (u10 * r0 + u11 * r1)
                R[2 * i, c] = i00 * x0 + i01 * x1
                R[2 * i + 1, c] = i10 * x0 + i11 * x1
        else:
            v00 = K[i, 4, 0, 0]
            v01 = K[i, 4, 0, 1]
            v10 = K[i, 4, 1, 0]
            v11 = K[i, 4, 1, 1]
            j2 = 2 * (i + 2)
            for c in range(nc):
                r0 = R[j1, c]
                r1 = R[j1 + 1, c]
                s0 = R[j2, c]
                s1 = R[j2 + 1, c]
                x0 = (R[2 * i, c] - (u00 * r0 + u01 * r1)) - (v00 * s0 + v01 * s1)
                x1 = (R[2 * i + 1, c] - (u10 * r0 + u11 * r1)) - (v10 * s0 + v11 * s1)
                R[2 * i, c] = i00 * x0 + i01 * x1
                R[2 * i + 1, c] = i10 * x0 + i11 * x1


# ---------------------------------------------------------------- docs/theory.md Sec. 10 (condensation)
@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _block(D, U, Lo, U2, Lo2, bend, j, k):
    """dP_j/dy_k (2x2 entries) and whether it lies in the band."""
    if j == k:
        B = D[j]
    elif k == j + 1:
        B = U[j]
    elif k == j - 1:
        B = Lo[k]
    elif bend and k == j + 2:
        B = U2[j]
    elif bend and k == j - 2:
        B = Lo2[k]
    else:
        return 0.0, 0.0, 0.0, 0.0, False
    return B[0, 0], B[0, 1], B[1, 0], B[1, 1], True


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _axpy_fux(G, R, nact, jrow, node, c, val, m):
    """G[jrow] += val dy_(node, c)/d(q, qdot) (one entry of F_u X) over the non-zero columns of
    X only: R (2 m_free, nact) holds them (G is scattered into J and Dm once at the end)."""
    if node < 1 or node > m - 2 or val == 0.0:
        return
    row = 2 * (node - 1) + c
    for j in range(nact):
        G[jrow, j] += val * R[row, j]


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _wheel_forces(P, kb, psi, pw, Fa, Fb, npair, n0, n1, radii, bend, F, C):
    """Forces F (N, 3) on the wheels (`_condense`'s first stage): the radial contact C (N, 2) of the
    npair element-wheel pairs and, on the first and last wheel, the end-node loads P[0], P[m - 1]
    with their torque about the wheel centre (n: the tangent's normal) and the end kink springs'."""
    m = P.shape[0]
    N = radii.size
    r1 = radii[0]
    rN = radii[N - 1]
    for w in range(N):
        C[w, 0] = 0.0
        C[w, 1] = 0.0
    for k in range(npair):
        w = pw[k]
        C[w, 0] -= Fa[k, 0] + Fb[k, 0]
        C[w, 1] -= Fa[k, 1] + Fb[k, 1]
    for w in range(N):
        F[w, 0] = C[w, 0]
        F[w, 1] = C[w, 1]
        F[w, 2] = 0.0
    F[0, 0] += P[0, 0]
    F[0, 1] += P[0, 1]
    F[N - 1, 0] += P[m - 1, 0]
    F[N - 1, 1] += P[m - 1, 1]
    F[0, 2] = r1 * (n0 * P[0, 1] - n1 * P[0, 0])
    F[N - 1, 2] += rN * (n0 * P[m - 1, 1] - n1 * P[m - 1, 0])
    if bend:
        F[0, 2] += kb[0] * psi[0]
        F[N - 1, 2] += -kb[m - 1] * psi[m - 1]


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _direct_partials(Tp, lam, unit, d, dd, ce, cst, pe, pw, Fa, Fb, Ga, Gb, npair, E, dPdd, Pe, Pd, Pn, J, Dm):
    """The direct sensitivities at fixed node positions (core/laws.py, `_sensitivities`): J, Dm,
    Pe, Pd, Pn zeroed; dPdd (n, 2, 2) = dP of each element's two nodes / d(element length) of the
    string, self weight, wheel contact and soil; the wheel contact's dC/dq in J (its X, Z rows) and
    its dP/dq of the end wheels' columns in Pe (middle wheels' in Pn). Returns whether a middle
    wheel touches the track."""
    m = Pe.shape[0]
    n_el = m - 1
    nq = J.shape[0]
    N = nq // 3
    for r in range(3 * N):
        for col in range(nq):
            J[r, col] = 0.0
            Dm[r, col] = 0.0
    for i in range(m):
        for r in range(2):
            for c in range(6):
                Pe[i, r, c] = 0.0
                Pd[i, r, c] = 0.0
    for a in range(2):
        for r in range(2):
            for col in range(nq):
                Pn[a, r, col] = 0.0
    # --- direct sensitivities at fixed node positions (core/laws.py, `_sensitivities`);
    # Pe, Pd: dP/dq, dP/dqdot in the end columns; J rows 0-1 of each wheel: dC/dq
    W = cst[C_WEIGHT]
    for e in range(n_el):
        dTdd = -Tp[e] * lam[e] / d[e]
        for c in range(2):
            dPdd[e, 0, c] = dTdd * unit[e, c]
            dPdd[e, 1, c] = -dTdd * unit[e, c]
        dPdd[e, 0, 1] -= 0.5 * W
        dPdd[e, 1, 1] -= 0.5 * W
    has_mid = False
    for k in range(npair):
        e = pe[k]
        w = pw[k]
        de = d[e]
        endw = w == 0 or w == N - 1
        if not endw:
            has_mid = True
        jo = 0 if w == 0 else 3
        for r in range(2):
            dPdd[e, 0, r] += Fa[k, r] / de
            dPdd[e, 1, r] += Fb[k, r] / de
            for c in range(2):
                ga = Ga[k, r, c]
                gb = Gb[k, r, c]
                J[3 * w + r, 3 * w + c] += ga + gb
                if endw:
                    Pe[e, r, jo + c] -= ga
                    Pe[e + 1, r, jo + c] -= gb
                else:
                    if e == 0:
                        Pn[0, r, 3 * w + c] -= ga
                    if e + 1 == m - 1:
                        Pn[1, r, 3 * w + c] -= gb
                # dC/dy of the prescribed end nodes through dA/dq, dB/dq
                if e == 0:
                    for j in range(6):
                        J[3 * w + r, _ecol(j, nq)] -= ga * ce[E_DA + c, j]
                if e + 1 == m - 1:
                    for j in range(6):
                        J[3 * w + r, _ecol(j, nq)] -= gb * ce[E_DB + c, j]
            fs = (Fa[k, r] + Fb[k, r]) / de
            for j in range(6):
                J[3 * w + r, _ecol(j, nq)] -= fs * dd[e, j]
    # soil: element lengths and, through j, L, sigma_A and the rim velocities (Sec. 7, 10)
    for e in range(n_el):
        for r in range(2):
            dPdd[e, 0, r] += E[e, r] / d[e]
            dPdd[e, 1, r] += E[e, 2 + r] / d[e]
    return has_mid


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _soil_coefficients(gi, gf, npt, s, d, ma, mb, L, dt, ce, C4, Pe, Pd, lat_on):
    """The soil's share of dP/dq and dP/dqdot in the end columns (docs/theory.md Sec. 7, 10): per
    node, the coefficients of the six context rows of ce (L, sigma_A and the rim velocities through
    the shear displacement j) summed over the npt ground points (gi, gf), then multiplied out into
    Pe and (dt != 0) Pd. C4: scratch."""
    m = Pe.shape[0]
    n_el = m - 1
    # per node (not per element end): the soil's coefficients of the six context rows of ce
    Cn = C4.reshape(n_el * 24)[:12 * m].reshape((m, 2, 6))
    for i in range(m):
        for a in range(2):
            for c in range(6):
                Cn[i, a, c] = 0.0
    # the points come element by element: each element's sums are kept in registers (the
    # arrays are views of one work buffer) and added to its two nodes when the element ends
    ecur = -1           # element of the sums held in registers
    p00 = p01 = p02 = p03 = p04 = p05 = 0.0
    p10 = p11 = p12 = p13 = p14 = p15 = 0.0
    q00 = q01 = q02 = q03 = q04 = q05 = 0.0
    q10 = q11 = q12 = q13 = q14 = q15 = 0.0
    for g in range(npt):
        e = gi[g]
        if e != ecur:
            p00 = p01 = p02 = p03 = p04 = p05 = 0.0
            p10 = p11 = p12 = p13 = p14 = p15 = 0.0
            q00 = q01 = q02 = q03 = q04 = q05 = 0.0
            q10 = q11 = q12 = q13 = q14 = q15 = 0.0
            ecur = e
        x = gf[g, G_XI]
        sl = gf[g, G_SLOPE]
        iv = 1.0 / math.sqrt(1.0 + sl * sl)
        sv = sl * iv
        jsl = gf[g, G_JSLOPE]
        dvt = gf[g, G_DVT]
        alpha = (1.0 - x) * ma[e] + x * ma[e + 1]
        betac = (1.0 - x) * mb[e] + x * mb[e + 1]
        s_g = s[e] + x * d[e]
        ratio = s_g / L
        c0 = jsl * alpha + dt * dvt * (alpha / L - s_g / L ** 2)
        c1 = jsl * (1.0 + betac) + dt * dvt * betac / L
        wA = dt * (1.0 - ratio)
        wB = dt * ratio
        c2 = wA * iv
        c3 = wA * sv
        c4 = wB * iv
        c5 = wB * sv
        Wg = gf[g, G_W]
        w0 = Wg * gf[g, G_FJ0]
        w1 = Wg * gf[g, G_FJ1]
        wv = (1.0 - x) * w0
        p00 += wv * c0
        p01 += wv * c1
        p02 += wv * c2
        p03 += wv * c3
        p04 += wv * c4
        p05 += wv * c5
        wv = (1.0 - x) * w1
        p10 += wv * c0
        p11 += wv * c1
        p12 += wv * c2
        p13 += wv * c3
        p14 += wv * c4
        p15 += wv * c5
        wv = x * w0
        q00 += wv * c0
        q01 += wv * c1
        q02 += wv * c2
        q03 += wv * c3
        q04 += wv * c4
        q05 += wv * c5
        wv = x * w1
        q10 += wv * c0
        q11 += wv * c1
        q12 += wv * c2
        q13 += wv * c3
        q14 += wv * c4
        q15 += wv * c5
        if lat_on:
            # j_y moves with the label: tau_x's share (`_soil_contact`, lateral shear)
            jys = gf[g, G_JYS]
            ay = jys * alpha
            by = jys * (1.0 + betac)
            wy = Wg * gf[g, G_FJY0]
            p00 += (1.0 - x) * wy * ay
            p01 += (1.0 - x) * wy * by
            q00 += x * wy * ay
            q01 += x * wy * by
            wy = Wg * gf[g, G_FJY1]
            p10 += (1.0 - x) * wy * ay
            p11 += (1.0 - x) * wy * by
            q10 += x * wy * ay
            q11 += x * wy * by
        if g + 1 == npt or gi[g + 1] != e:     # the element's last point: add its sums
            Cn[ecur, 0, 0] += p00
            Cn[ecur, 0, 1] += p01
            Cn[ecur, 0, 2] += p02
            Cn[ecur, 0, 3] += p03
            Cn[ecur, 0, 4] += p04
            Cn[ecur, 0, 5] += p05
            Cn[ecur, 1, 0] += p10
            Cn[ecur, 1, 1] += p11
            Cn[ecur, 1, 2] += p12
            Cn[ecur, 1, 3] += p13
            Cn[ecur, 1, 4] += p14
            Cn[ecur, 1, 5] += p15
            Cn[ecur + 1, 0, 0] += q00
            Cn[ecur + 1, 0, 1] += q01
            Cn[ecur + 1, 0, 2] += q02
            Cn[ecur + 1, 0, 3] += q03
            Cn[ecur + 1, 0, 4] += q04
            Cn[ecur + 1, 0, 5] += q05
            Cn[ecur + 1, 1, 0] += q10
            Cn[ecur + 1, 1, 1] += q11
            Cn[ecur + 1, 1, 2] += q12
            Cn[ecur + 1, 1, 3] += q13
            Cn[ecur + 1, 1, 4] += q14
            Cn[ecur + 1, 1, 5] += q15
    anyd = dt != 0.0
    for node in range(m):
        for r in range(2):
            c0 = Cn[node, r, 0]
            c1 = Cn[node, r, 1]
            c2 = Cn[node, r, 2]
            c3 = Cn[node, r, 3]
            c4 = Cn[node, r, 4]
            c5 = Cn[node, r, 5]
            if c0 == 0.0 and c1 == 0.0 and c2 == 0.0 and c3 == 0.0 and c4 == 0.0 and c5 == 0.0:
                continue
            for j in range(6):
                Pe[node, r, j] += (c0 * ce[E_DL, j] + c1 * ce[E_DSIG, j] + c2 * ce[E_DVA, j]
                                   + c3 * ce[E_DVA + 1, j] + c4 * ce[E_DVB, j] + c5 * ce[E_DVB + 1, j])
                if anyd:
                    Pd[node, r, j] += (c2 * ce[E_DVAD, j] + c3 * ce[E_DVAD + 1, j]
                                       + c4 * ce[E_DVBD, j] + c5 * ce[E_DVBD + 1, j])


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _node_partials(Y, D, U, Lo, U2, Lo2, psi, grad, kb, dkb, dPdd, dd, ce, bend, is_pitch, inertia, istiff,
                   dstiff, yhat, dyhat, Pe):
    """The rest of dP/dq at fixed free nodes in the end columns, added to Pe: the prescribed end
    nodes A, B (core/condensation.py, `_finish`) through dA/dq, dB/dq; the kink springs' (a band's
    EI / l_bar follows the element lengths; the end springs act against the rim tangent); the
    inertia's (predicted positions and lumped masses follow q); and dPdd through the element
    lengths' dd."""
    m = Pe.shape[0]
    n_el = m - 1
    reach = 2 if bend else 1
    for kk in range(2):
        k = 0 if kk == 0 else m - 1
        rowd = E_DA if kk == 0 else E_DB
        for jn in range(max(0, k - reach), min(m, k + reach + 1)):
            b00, b01, b10, b11, ok = _block(D, U, Lo, U2, Lo2, bend, jn, k)
            if not ok:
                continue
            for j in range(6):
                Pe[jn, 0, j] += b00 * ce[rowd, j] + b01 * ce[rowd + 1, j]
                Pe[jn, 1, j] += b10 * ce[rowd, j] + b11 * ce[rowd + 1, j]
    if bend:
        if not is_pitch:            # EI / l_bar follows the element lengths
            for i in range(m):
                for c in range(2):
                    for b3 in range(3):
                        node = i - 1 + b3
                        if node < 0 or node > m - 1:
                            continue
                        gv = -psi[i] * grad[i, b3, c]
                        if gv != 0.0:
                            for j in range(6):
                                Pe[node, c, j] += gv * dkb[i, j]
        # the end springs act against the rim tangent, whose angle is beta + pi/2
        for c in range(2):
            for j in range(6):
                db = ce[E_DBETA, j]
                Pe[0, c, j] += kb[0] * grad[0, 1, c] * db
                Pe[1, c, j] += kb[0] * grad[0, 2, c] * db
                Pe[m - 2, c, j] -= kb[m - 1] * grad[m - 1, 0, c] * db
                Pe[m - 1, c, j] -= kb[m - 1] * grad[m - 1, 1, c] * db
    if inertia:
        for i in range(1, m - 1):
            for c in range(2):
                dy = Y[i, c] - yhat[i, c]
                for j in range(6):
                    Pe[i, c, j] += istiff[i] * dyhat[i, c, j] - dy * dstiff[i, j]
    for e in range(n_el):
        for r in range(2):
            a0 = dPdd[e, 0, r]
            a1 = dPdd[e, 1, r]
            for j in range(6):
                ddq = dd[e, j]
                Pe[e, r, j] += a0 * ddq
                Pe[e + 1, r, j] += a1 * ddq


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _wheel_partials(P, Pe, Pd, Pn, psi, grad, kb, dkb, ce, n0, n1, radii, bend, J, Dm):
    """The wheel forces' derivatives at fixed free nodes: the end nodes' loads (Pe, Pd of nodes 0
    and m - 1, with the middle wheels' Pn) into the first and last wheel's rows of J and Dm, their
    torques (with the normal's turn), and the end kink springs' reaction torques."""
    m = Pe.shape[0]
    N = radii.size
    nq = 3 * N
    r1 = radii[0]
    rN = radii[N - 1]
    # --- forces on the wheels: partial derivatives at fixed free nodes
    for j in range(6):
        col = _ecol(j, nq)
        for r in range(2):
            Pn[0, r, col] += Pe[0, r, j]
            Pn[1, r, col] += Pe[m - 1, r, j]
    for col in range(nq):
        for r in range(2):
            J[r, col] += Pn[0, r, col]
            J[3 * (N - 1) + r, col] += Pn[1, r, col]
    for j in range(6):
        col = _ecol(j, nq)
        dn0 = ce[E_DN, j]
        dn1 = ce[E_DN + 1, j]
        J[2, col] += r1 * (dn0 * P[0, 1] - dn1 * P[0, 0])
        J[3 * N - 1, col] += rN * (dn0 * P[m - 1, 1] - dn1 * P[m - 1, 0])
        for r in range(2):
            Dm[r, col] += Pd[0, r, j]
            Dm[3 * (N - 1) + r, col] += Pd[m - 1, r, j]
        Dm[2, col] += r1 * (n0 * Pd[0, 1, j] - n1 * Pd[0, 0, j])
        Dm[3 * N - 1, col] += rN * (n0 * Pd[m - 1, 1, j] - n1 * Pd[m - 1, 0, j])
    for col in range(nq):
        J[2, col] += r1 * (n0 * Pn[0, 1, col] - n1 * Pn[0, 0, col])
        J[3 * N - 1, col] += rN * (n0 * Pn[1, 1, col] - n1 * Pn[1, 0, col])
    if bend:
        # the end springs' reaction torques on the first and last wheel (their free-node part below)
        for end in range(2):
            if end == 0:
                w, sign, i, dpsi_dbeta = 0, 1.0, 0, -1.0
            else:
                w, sign, i, dpsi_dbeta = N - 1, -1.0, m - 1, 1.0
            kw = sign * kb[i]
            b0 = 1 if end == 0 else 0
            for j in range(6):
                J[3 * w + 2, _ecol(j, nq)] += kw * dpsi_dbeta * ce[E_DBETA, j] + sign * psi[i] * dkb[i, j]
            for g2 in range(2):
                node = (0 if end == 0 else m - 2) + g2
                g0 = grad[i, b0 + g2, 0]
                g1 = grad[i, b0 + g2, 1]
                if node == 0:
                    for j in range(6):
                        J[3 * w + 2, _ecol(j, nq)] += kw * (g0 * ce[E_DA, j] + g1 * ce[E_DA + 1, j])
                elif node == m - 1:
                    for j in range(6):
                        J[3 * w + 2, _ecol(j, nq)] += kw * (g0 * ce[E_DB, j] + g1 * ce[E_DB + 1, j])


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _right_hand_sides(Pe, Pd, pe, pw, Ga, Gb, npair, has_mid, anyd, nq, cmap, cinv, Rf):
    """The condensation's right-hand sides: the non-zero columns of [dP/dq, dP/dqdot] of the free
    nodes (the six end columns, the X, Z columns of the contacted middle wheels, the six damping
    columns if anyd), their q-column numbers in cmap (cinv: the inverse, -1 elsewhere), written
    into Rf as a (2 (m - 2), nact) array. Returns nact."""
    m = Pe.shape[0]
    N = nq // 3
    nb = m - 2
    nf = 2 * nb
    for c in range(2 * nq):
        cinv[c] = -1
    nact = _I0           # not the literal 0: see _I0
    for j in range(6):
        cmap[nact] = _ecol(j, nq)
        cinv[_ecol(j, nq)] = nact
        nact += 1
    if has_mid:
        for k in range(npair):
            w = pw[k]
            if w == 0 or w == N - 1:
                continue
            for c in range(2):
                if cinv[3 * w + c] < 0:
                    cmap[nact] = 3 * w + c
                    cinv[3 * w + c] = nact
                    nact += 1
    if anyd:
        for j in range(6):
            cmap[nact] = nq + _ecol(j, nq)
            cinv[nq + _ecol(j, nq)] = nact
            nact += 1
    R = Rf[:nf * nact].reshape((nf, nact))
    for f in range(nb):
        for r in range(2):
            row = 2 * f + r
            for j in range(nact):
                R[row, j] = 0.0
            for j in range(6):
                R[row, j] = Pe[f + 1, r, j]
            if anyd:
                for j in range(6):
                    R[row, cinv[nq + _ecol(j, nq)]] = Pd[f + 1, r, j]
    if has_mid:
        for k in range(npair):
            w = pw[k]
            if w == 0 or w == N - 1:
                continue
            e = pe[k]
            for r in range(2):
                for c in range(2):
                    jc = cinv[3 * w + c]
                    if e >= 1:
                        R[2 * (e - 1) + r, jc] -= Ga[k, r, c]
                    if e + 1 <= m - 2:
                        R[2 * e + r, jc] -= Gb[k, r, c]
    return nact


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _scatter_sensitivities(R, cmap, nact, nq, Xq, Xd):
    """The solved columns R (2 (m - 2), nact) scattered into du/dq (Xq) and du/dqdot (Xd) of the
    free nodes (zeros in the columns nothing depends on)."""
    nf = Xq.shape[0]
    for row in range(nf):
        for col in range(nq):
            Xq[row, col] = 0.0
            Xd[row, col] = 0.0
        for j in range(nact):
            col = cmap[j]
            if col < nq:
                Xq[row, col] = R[row, j]
            else:
                Xd[row, col - nq] = R[row, j]


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _add_fu_x(D, U, Lo, U2, Lo2, grad, kb, pe, pw, Ga, Gb, npair, n0, n1, radii, bend, R, cmap, nact, Gf, J, Dm):
    """J += F_u X, Dm += F_u X with X = du/d(q, qdot) the solved columns R (F_u: the wheels' loads'
    dependence on the free nodes: wheel contact, end-node blocks with their torque, end kink
    springs), summed in G (Gf) over the non-zero columns of X, then scattered."""
    m = D.shape[0]
    N = radii.size
    nq = 3 * N
    r1 = radii[0]
    rN = radii[N - 1]
    reach = 2 if bend else 1
    # --- J += F_u X, Dm += F_u X (F_u: the wheels' loads' dependence on the free nodes), summed in
    # G over the non-zero columns of X, then scattered
    G = Gf[:nq * nact].reshape((nq, nact))
    for r in range(nq):
        for j in range(nact):
            G[r, j] = 0.0
    for k in range(npair):
        w = pw[k]
        e = pe[k]
        for r in range(2):
            for c in range(2):
                _axpy_fux(G, R, nact, 3 * w + r, e, c, -Ga[k, r, c], m)
                _axpy_fux(G, R, nact, 3 * w + r, e + 1, c, -Gb[k, r, c], m)
    for ww in range(2):
        w = 0 if ww == 0 else N - 1
        k = 0 if ww == 0 else m - 1
        rr = r1 if ww == 0 else rN
        for jn in range(max(1, k - reach), min(m - 1, k + reach + 1)):
            b00, b01, b10, b11, ok = _block(D, U, Lo, U2, Lo2, bend, k, jn)
            if not ok:
                continue
            _axpy_fux(G, R, nact, 3 * w, jn, _I0, b00, m)
            _axpy_fux(G, R, nact, 3 * w, jn, _I1, b01, m)
            _axpy_fux(G, R, nact, 3 * w + 1, jn, _I0, b10, m)
            _axpy_fux(G, R, nact, 3 * w + 1, jn, _I1, b11, m)
            _axpy_fux(G, R, nact, 3 * w + 2, jn, _I0, rr * (n0 * b10 - n1 * b00), m)
            _axpy_fux(G, R, nact, 3 * w + 2, jn, _I1, rr * (n0 * b11 - n1 * b01), m)
    if bend:
        for end in range(2):
            if end == 0:
                w, sign, i = 0, 1.0, 0
            else:
                w, sign, i = N - 1, -1.0, m - 1
            kw = sign * kb[i]
            b0 = 1 if end == 0 else 0
            for g2 in range(2):
                node = (0 if end == 0 else m - 2) + g2
                _axpy_fux(G, R, nact, 3 * w + 2, node, _I0, kw * grad[i, b0 + g2, 0], m)
                _axpy_fux(G, R, nact, 3 * w + 2, node, _I1, kw * grad[i, b0 + g2, 1], m)
    for r in range(nq):
        for j in range(nact):
            col = cmap[j]
            if col < nq:
                J[r, col] += G[r, j]
            else:
                Dm[r, col - nq] += G[r, j]


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _condense(Y, ev, cx, ce, dt, s, d, dd, ma, mb, kb, dkb, inertia, istiff, dstiff, yhat, dyhat, radii, cst,
              icst, jac, F, J, Dm, C, Xq, Xd, cw, K, lat_on):
    """Wheel forces F and, if ``jac``, dF/dq (J), dF/dqdot (Dm) and Xq = du/dq, Xd = du/dqdot of the
    free nodes (core/laws.py `_sensitivities`, core/condensation.py `_finish`), by the implicit function theorem.
    All q-derivatives of the context live in the six end columns; the wheel contact adds the
    X, Z columns of its wheel. Only the non-zero right-hand sides are solved. Each stage is a
    compiled function of its own. Returns a status."""
    (P, D, U, Lo, U2, Lo2, T, Tp, lam, unit, kneg, psi, grad, pe, pw, Fa, Fb, Ga, Gb, E, gforce, gi, gf,
     isc) = ev
    (dPdd, Pe, Pd, Pn, C4, Rf, cmap, cinv, Gf) = cw
    m = Y.shape[0]
    nq = 3 * radii.size
    bend = icst[I_BEND] != 0
    reach = 2 if bend else 1
    nb = m - 2
    nf = 2 * nb
    npair = isc[1]
    npt = isc[2]
    n0 = cx[X_N0]
    n1 = cx[X_N1]
    # --- forces on the wheels: radial contact C and the end-node loads with their torque
    _wheel_forces(P, kb, psi, pw, Fa, Fb, npair, n0, n1, radii, bend, F, C)
    if not jac:
        return OK
    # --- direct sensitivities at fixed node positions; the soil's through the context (Sec. 7, 10)
    has_mid = _direct_partials(Tp, lam, unit, d, dd, ce, cst, pe, pw, Fa, Fb, Ga, Gb, npair, E, dPdd, Pe, Pd, Pn,
                               J, Dm)
    anyd = False
    if npt:
        _soil_coefficients(gi, gf, npt, s, d, ma, mb, cx[X_L], dt, ce, C4, Pe, Pd, lat_on)
        anyd = dt != 0.0
    _node_partials(Y, D, U, Lo, U2, Lo2, psi, grad, kb, dkb, dPdd, dd, ce, bend, icst[I_PITCH] != 0, inertia, istiff,
                   dstiff, yhat, dyhat, Pe)
    # --- forces on the wheels: partial derivatives at fixed free nodes
    _wheel_partials(P, Pe, Pd, Pn, psi, grad, kb, dkb, ce, n0, n1, radii, bend, J, Dm)
    if nb == 0:
        return OK
    # --- right-hand sides, the LU of the free nodes' K and the solve, du/dq and du/dqdot
    nact = _right_hand_sides(Pe, Pd, pe, pw, Ga, Gb, npair, has_mid, anyd, nq, cmap, cinv, Rf)
    R = Rf[:nf * nact].reshape((nf, nact))
    kscale = _kband(D, U, Lo, U2, Lo2, kneg, np.bool_(False), bend, K, nb)
    if not _block_lu(K, nb, reach, kscale, np.bool_(False)):
        return FAIL_CONDENSE
    _block_solve(K, nb, reach, R, nact)
    _scatter_sensitivities(R, cmap, nact, nq, Xq, Xd)
    # --- J += F_u X, Dm += F_u X
    _add_fu_x(D, U, Lo, U2, Lo2, grad, kb, pe, pw, Ga, Gb, npair, n0, n1, radii, bend, R, cmap, nact, Gf, J, Dm)
    return OK




# ---------------------------------------------------------------- docs/theory.md "Lateral shear" (outputs)
@njit(cache=True, error_model="numpy")
def lateral_size(N, cap):
    """Size of the lateral output array ``lout`` of `solve_kernel` for N wheels and ``cap`` ground
    points: lateral forces (N) [N], roll moments about the wheel centres (N) [N m], d F_y / d v_y
    (N, N) [N s/m], d F_y / d q (N, 3N), d F_y / d qdot (N, 3N), d F / d v_y (3N, N) (F the in-plane
    forces of `solve_kernel`), and per ground point tau_y [Pa] and j_y [m] (cap each)."""
    return 2 * N + 10 * N * N + 2 * cap


@njit(cache=True, error_model="numpy", fastmath=_CONTRACT, no_cpython_wrapper=True)
def _lateral(Y, ev, cx, ce, dt, s, d, dd, ma, mb, kb, radii, cst, icst, q, lat, jac, J, Xq, Xd, K, lout, cap):
    """The lateral outputs of a converged solve with lateral shear (docs/theory.md "Lateral shear"),
    written into ``lout`` (`lateral_size`), and the in-plane Jacobian's share through the wheels' X
    (v_y(X) between them) added to J.

    Each ground point's force b W tau_y goes to its two wheels a, a + 1 (`_bracket`) by the lever
    rule in X, so the sum and the yaw moment sum(F_i X_i) are the quadrature's. Derivatives (if
    ``jac``), all exact for the discrete solve: at fixed nodes through j_y (v_y, the wheels' X, the
    label), j_x (the label, the rim velocities), the pressure and sinkage, the lever weights, the
    element lengths and the moving parts' end points (the records' dxi/dY, dW/dY); the nodes' response
    du/dq, du/dqdot of the condensation (Xq, Xd) and du/d(X_w, v_y) of the in-plane loads' new
    dependence, solved here on the condensation's factored K (it is still in ``K``)."""
    (P, D, U, Lo, U2, Lo2, T, Tp, lam, unit, kneg, psi, grad, pe, pw, Fa, Fb, Ga, Gb, E, gforce, gi, gf,
     isc) = ev
    N = q.shape[0]
    nq = 3 * N
    m = Y.shape[0]
    n = m - 1
    nb = m - 2
    npt = isc[2]
    npair = isc[1]
    b = cst[C_B]
    L = cx[X_L]
    for i in range(lout.size):
        lout[i] = 0.0
    Fy = lout[0:N]
    Mx = lout[N:2 * N]
    o = 2 * N
    Dyy = lout[o:o + N * N].reshape((N, N))
    o += N * N
    Jy = lout[o:o + N * nq].reshape((N, nq))
    o += N * nq
    Jyd = lout[o:o + N * nq].reshape((N, nq))
    o += N * nq
    Fv = lout[o:o + nq * N].reshape((nq, N))
    o += nq * N
    TY = lout[o:o + cap]
    JY = lout[o + cap:o + 2 * cap]
    LUy = np.zeros((N, m, 2))          # dF_y/dY at fixed q (nodes 0 and m - 1 move with q through A, B)
    Cy = np.zeros((N, 6))              # dF_y/d(L, sigma_A, vA, vB) at fixed nodes
    Ed = np.zeros((N, n))              # F_y per element (W is proportional to the element length)
    Pl = np.zeros((m, 2, 2 * N))       # dP/d(X_w, v_y) at fixed nodes (tau_x through j_y)
    for g in range(npt):
        e = gi[g]
        x = gf[g, G_XI]
        Wg = gf[g, G_W]
        sl = gf[g, G_SLOPE]
        de = d[e]
        dX = Y[e + 1, 0] - Y[e, 0]
        dZ = Y[e + 1, 1] - Y[e, 1]
        Xp = gf[g, G_XP]
        Zp = Y[e, 1] + x * dZ
        ia, tv, tf, vy, dvy = _bracket(Xp, q, lat)
        ib = ia + 1
        h = q[ib, 0] - q[ia, 0]
        ty = gf[g, G_TAUY]
        TY[g] = ty
        JY[g] = gf[g, G_JY]
        fpt = b * Wg * ty
        wa = 1.0 - tf
        wb = tf
        Fy[ia] += wa * fpt
        Fy[ib] += wb * fpt
        Mx[ia] -= (Zp - q[ia, 1]) * wa * fpt
        Mx[ib] -= (Zp - q[ib, 1]) * wb * fpt
        if not jac:
            continue
        tys = gf[g, G_TYS]
        tyjx = gf[g, G_TYJX]
        tyjy = gf[g, G_TYJY]
        tyx = gf[g, G_TYX]
        jys = gf[g, G_JYS]
        js = gf[g, G_JSLOPE]
        dvt = gf[g, G_DVT]
        # j_y's derivatives by v_y and X of the wheels a, b
        ga = dt * (1.0 - tv)
        gb = dt * tv
        gxa = -dt * dvy * (1.0 - tv)
        gxb = -dt * dvy * tv
        # the label's and the rim velocities' coefficients (as `_soil_coefficients`)
        alpha = (1.0 - x) * ma[e] + x * ma[e + 1]
        betac = (1.0 - x) * mb[e] + x * mb[e + 1]
        s_g = s[e] + x * de
        ratio = s_g / L
        c0 = js * alpha + dt * dvt * (alpha / L - s_g / L ** 2)
        c1 = js * (1.0 + betac) + dt * dvt * betac / L
        wA = dt * (1.0 - ratio)
        wB = dt * ratio
        iv = 1.0 / math.sqrt(1.0 + sl * sl)
        sv = sl * iv
        djdxi = de * (js + dt * dvt / L)
        for kk in range(2):
            k = ia if kk == 0 else ib
            wk = wa if kk == 0 else wb
            dwk = -1.0 / h if kk == 0 else 1.0 / h
            bw = b * Wg * wk
            Dyy[k, ia] += bw * tyjy * ga
            Dyy[k, ib] += bw * tyjy * gb
            Jy[k, 3 * ia] += bw * tyjy * gxa
            Jy[k, 3 * ib] += bw * tyjy * gxb
            # the lever weights move with the wheels' X
            sg_ = 1.0 if kk == 0 else -1.0
            Jy[k, 3 * ia] += sg_ * fpt * wa / h
            Jy[k, 3 * ib] += sg_ * fpt * wb / h
            # the element's nodes: at fixed xi, and through the moving point and weight
            GX = b * ((tys * sl + tyx + tyjy * dt * dvy) * wk + ty * dwk)
            GZ = -b * tys * wk
            Gk = b * ty * wk
            Gxi = GX * dX + GZ * dZ + b * wk * (tyjx * djdxi + tyjy * de * jys)
            for c4 in range(4):
                node = e + c4 // 2
                comp = c4 % 2
                sh = (1.0 - x) if c4 < 2 else x
                fixed = sh * (GX if comp == 0 else GZ)
                LUy[k, node, comp] += Wg * (fixed + Gxi * gf[g, G_DX0 + c4]) + Gk * gf[g, G_DW0 + c4]
            Cy[k, 0] += bw * (tyjx * c0 + tyjy * jys * alpha)
            Cy[k, 1] += bw * (tyjx * c1 + tyjy * jys * (1.0 + betac))
            Cy[k, 2] += bw * tyjx * wA * iv
            Cy[k, 3] += bw * tyjx * wA * sv
            Cy[k, 4] += bw * tyjx * wB * iv
            Cy[k, 5] += bw * tyjx * wB * sv
            Ed[k, e] += Wg * Gk
        # the in-plane loads through j_y
        for nn in range(2):
            node = e + nn
            sh = Wg * ((1.0 - x) if nn == 0 else x)
            for r in range(2):
                fj = sh * gf[g, G_FJY0 + r]
                Pl[node, r, ia] += fj * gxa
                Pl[node, r, ib] += fj * gxb
                Pl[node, r, N + ia] += fj * ga
                Pl[node, r, N + ib] += fj * gb
    if not jac:
        return
    anyd = dt != 0.0
    for k in range(N):
        for j in range(6):
            col = _ecol(j, nq)
            v = (Cy[k, 0] * ce[E_DL, j] + Cy[k, 1] * ce[E_DSIG, j] + Cy[k, 2] * ce[E_DVA, j]
                 + Cy[k, 3] * ce[E_DVA + 1, j] + Cy[k, 4] * ce[E_DVB, j] + Cy[k, 5] * ce[E_DVB + 1, j])
            for e in range(n):
                if Ed[k, e] != 0.0:
                    v += Ed[k, e] / d[e] * dd[e, j]
            v += (LUy[k, 0, 0] * ce[E_DA, j] + LUy[k, 0, 1] * ce[E_DA + 1, j]
                  + LUy[k, m - 1, 0] * ce[E_DB, j] + LUy[k, m - 1, 1] * ce[E_DB + 1, j])
            Jy[k, col] += v
            if anyd:
                Jyd[k, col] += (Cy[k, 2] * ce[E_DVAD, j] + Cy[k, 3] * ce[E_DVAD + 1, j]
                                + Cy[k, 4] * ce[E_DVBD, j] + Cy[k, 5] * ce[E_DVBD + 1, j])
    # the end nodes' loads act on the end wheels directly (`_wheel_forces`)
    n0 = cx[X_N0]
    n1 = cx[X_N1]
    for c in range(2 * N):
        for end in range(2):
            w = 0 if end == 0 else N - 1
            node = 0 if end == 0 else m - 1
            rr = radii[w]
            px_ = Pl[node, 0, c]
            pz_ = Pl[node, 1, c]
            if c < N:
                J[3 * w, 3 * c] += px_
                J[3 * w + 1, 3 * c] += pz_
                J[3 * w + 2, 3 * c] += rr * (n0 * pz_ - n1 * px_)
            else:
                Fv[3 * w, c - N] += px_
                Fv[3 * w + 1, c - N] += pz_
                Fv[3 * w + 2, c - N] += rr * (n0 * pz_ - n1 * px_)
    if nb == 0:
        return
    nf = 2 * nb
    bend = icst[I_BEND] != 0
    reach = 2 if bend else 1
    # the nodes' response: du/dq, du/dqdot of the condensation, du/d(X_w, v_y) solved here
    nc = 2 * N
    R2 = np.empty((nf, nc))
    for f in range(nb):
        for r in range(2):
            for c in range(nc):
                R2[2 * f + r, c] = Pl[f + 1, r, c]
    _block_solve(K, nb, reach, R2, nc)
    for k in range(N):
        for f in range(nb):
            for r in range(2):
                lv = LUy[k, f + 1, r]
                if lv == 0.0:
                    continue
                row = 2 * f + r
                for col in range(nq):
                    Jy[k, col] += lv * Xq[row, col]
                    Jyd[k, col] += lv * Xd[row, col]
                for c in range(N):
                    Jy[k, 3 * c] += lv * R2[row, c]
                    Dyy[k, c] += lv * R2[row, N + c]
    cmap2 = np.empty(nc, np.int64)
    for c in range(N):
        cmap2[c] = 3 * c
        cmap2[N + c] = nq + c
    Gf2 = np.empty(nq * nc)
    _add_fu_x(D, U, Lo, U2, Lo2, grad, kb, pe, pw, Ga, Gb, npair, n0, n1, radii, bend, R2, cmap2, nc, Gf2, J, Fv)


# ---------------------------------------------------------------- docs/theory.md Sec. 9 (predictor)
@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _interp(x, xp, fp):
    """np.interp(x, xp, fp) for one x and non-decreasing xp (len >= 2), with numpy's arithmetic
    and edge cases (its result to the bit): fp[0] left of xp, fp[-1] right of it, fp[j] at a
    sample point. Numba's np.interp is generic (array x, complex values, error checks) and cost
    5 s of a cold compile in `_predict`."""
    n = xp.size
    if math.isnan(x):
        return x
    if x < xp[0]:
        return fp[0]
    if x >= xp[n - 1]:
        return fp[n - 1]
    lo = 0            # the largest j with xp[j] <= x < xp[j + 1], found by bisection
    hi = n - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    j = lo
    if xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    v = slope * (x - xp[j]) + fp[j]
    if math.isnan(v):
        v = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(v) and fp[j] == fp[j + 1]:
            v = fp[j]
    return v


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _predict(q, qdot, cx, s, bq, bqd, bnodes, bSq, bSqd, same_top, blabels, Y, dqs, nzq, nzd):
    """u_base + du/dq (q - q_base) + du/dqdot (qdot - qdot_base) into Y; after a re-mesh the new
    nodes are placed by material label along the predicted polygon (core/history.py, `_initial_nodes`)."""
    mb_ = bnodes.shape[0]
    m = s.size
    N = q.shape[0]
    nqq = 3 * N
    nnq = 0
    nnd = 0
    for c in range(nqq):
        a = q[c // 3, c % 3] - bq[c // 3, c % 3]
        b = qdot[c // 3, c % 3] - bqd[c // 3, c % 3]
        dqs[c] = a
        dqs[nqq + c] = b
        if a != 0.0:
            nzq[nnq] = c
            nnq += 1
        if b != 0.0:
            nzd[nnd] = c
            nnd += 1
    sigA = cx[X_SIGA]
    L = cx[X_L]
    if same_top and mb_ == m:
        Yb = Y
    else:
        Yb = np.empty((mb_, 2))
    for i in range(mb_):
        Yb[i, 0] = bnodes[i, 0]
        Yb[i, 1] = bnodes[i, 1]
    for f in range(mb_ - 2):
        for r in range(2):
            row = 2 * f + r
            acc = 0.0
            for k in range(nnq):
                c = nzq[k]
                acc += bSq[row, c] * dqs[c]
            for k in range(nnd):
                c = nzd[k]
                acc += bSqd[row, c] * dqs[nqq + c]
            Yb[f + 1, r] += acc
    if not (same_top and mb_ == m):
        Yb[0, 0] = cx[X_A0]
        Yb[0, 1] = cx[X_A1]
        Yb[mb_ - 1, 0] = cx[X_B0]
        Yb[mb_ - 1, 1] = cx[X_B1]
        lab = blabels.copy()
        lab[0] = sigA
        lab[mb_ - 1] = sigA + L
        for i in range(1, mb_):
            lab[i] = max(lab[i], lab[i - 1])
        for i in range(m):
            Y[i, 0] = _interp(sigA + s[i], lab, Yb[:, 0])
            Y[i, 1] = _interp(sigA + s[i], lab, Yb[:, 1])
    Y[0, 0] = cx[X_A0]
    Y[0, 1] = cx[X_A1]
    Y[m - 1, 0] = cx[X_B0]
    Y[m - 1, 1] = cx[X_B1]


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _slot(wf, o, wi, oi, m, cp, cap):
    n = m - 1
    P, o = _take(wf, o, 2 * m)
    D, o = _take(wf, o, 4 * m)
    U, o = _take(wf, o, 4 * n)
    Lo, o = _take(wf, o, 4 * n)
    U2, o = _take(wf, o, 4 * m)
    Lo2, o = _take(wf, o, 4 * m)
    T, o = _take(wf, o, n)
    Tp, o = _take(wf, o, n)
    lam, o = _take(wf, o, n)
    unit, o = _take(wf, o, 2 * n)
    kneg, o = _take(wf, o, 4 * n)
    psi, o = _take(wf, o, m)
    grad, o = _take(wf, o, 6 * m)
    Fa, o = _take(wf, o, 2 * cp)
    Fb, o = _take(wf, o, 2 * cp)
    Ga, o = _take(wf, o, 4 * cp)
    Gb, o = _take(wf, o, 4 * cp)
    E, o = _take(wf, o, 4 * n)
    gforce, o = _take(wf, o, _I2)
    gf, o = _take(wf, o, N_GF * cap)
    Ys, o = _take(wf, o, 2 * m)
    pe, oi = _take(wi, oi, cp)
    pw, oi = _take(wi, oi, cp)
    gi, oi = _take(wi, oi, cap)
    isc, oi = _take(wi, oi, _I4)
    ev = (P.reshape((m, 2)), D.reshape((m, 2, 2)), U.reshape((n, 2, 2)), Lo.reshape((n, 2, 2)),
          U2.reshape((m, 2, 2)), Lo2.reshape((m, 2, 2)), T, Tp, lam, unit.reshape((n, 2)), kneg.reshape((n, 2, 2)),
          psi, grad.reshape((m, 3, 2)), pe, pw, Fa.reshape((cp, 2)), Fb.reshape((cp, 2)), Ga.reshape((cp, 2, 2)),
          Gb.reshape((cp, 2, 2)), E.reshape((n, 4)), gforce, gi, gf.reshape((cap, N_GF)), isc)
    return ev, Ys.reshape((m, 2)), o, oi


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _newton_step(ev, Y, evt, Yt, P, KF, du2, mu, bend, bw, nb, m, nfd, L, d, s, cx, dt, q, radii, kwheel, cst,
                 icst, kb, inertia, istiff, yhat, terr, gauss, svals, sfirst, lat, bk, bscr, sm, nodes_c):
    """One Newton iteration of `solve_kernel` (docs/theory.md Sec. 9) from the slot ``ev`` (state Y)
    into the slot ``evt`` (trial state Yt): the Newton matrix, its block LU with Levenberg-Marquardt
    retries (mu) and the backtracking line search. Returns (status, ground points wanted, accepted,
    mu, mu_unit), status 0, FAIL_PIVOT or FAIL_WORK. A function of its own so that numba compiles
    it before and apart from solve_kernel (on a first compilation's second process)."""
    # the Newton matrix is built in KF and factorised in place; a Levenberg-Marquardt retry
    # builds it again (no copy of K per attempt)
    kscale = _kband(ev[1], ev[2], ev[3], ev[4], ev[5], ev[10], ev[23][3] != 0, bend, KF, nb)
    mu_unit = 0.0
    for f in range(nb):
        mu_unit = max(mu_unit, abs(KF[f, 2, 0, 0]), abs(KF[f, 2, 1, 1]))
    mu_unit *= 1e-9
    rn = _free_norm(P)
    accepted = False
    fresh = True
    for _ in range(14):
        if not fresh:
            _kband(ev[1], ev[2], ev[3], ev[4], ev[5], ev[10], ev[23][3] != 0, bend, KF, nb)
        fresh = False
        if mu != 0.0:
            for f in range(nb):
                KF[f, 2, 0, 0] += mu
                KF[f, 2, 1, 1] += mu
        if not _block_lu(KF, nb, bw, kscale if mu == 0.0 else -1.0, np.bool_(False)):
            return FAIL_PIVOT, 0, False, mu, mu_unit
        for f in range(nb):
            du2[2 * f, 0] = P[f + 1, 0]
            du2[2 * f + 1, 0] = P[f + 1, 1]
        _block_solve(KF, nb, bw, du2, _I1)
        finite = True
        dmax = 0.0
        for i in range(nfd):
            v = du2[i, 0]
            if not math.isfinite(v):
                finite = False
                break
            dmax = max(dmax, abs(v))
        if finite:
            alpha = 1.0
            while alpha >= 1.0 / 1024.0:
                for i in range(m):
                    Yt[i, 0] = Y[i, 0]
                    Yt[i, 1] = Y[i, 1]
                for f in range(nb):
                    Yt[f + 1, 0] += alpha * du2[2 * f, 0]
                    Yt[f + 1, 1] += alpha * du2[2 * f + 1, 0]
                step_small = alpha * dmax < 1e-7 * L
                _evaluate(Yt, evt, d, s, cx, dt, q, radii, kwheel, cst, icst, kb, inertia, istiff, yhat, terr,
                          gauss, svals, sfirst, lat, bk, bscr, sm, nodes_c)
                stt = evt[23][0]
                if stt == -1:
                    return FAIL_WORK, evt[23][2], False, mu, mu_unit
                rt = math.inf if stt != 0 else _free_norm(evt[0])
                if rt < (1.0 - 1e-4 * alpha) * rn or (step_small and rt <= 10.0 * rn):
                    accepted = True
                    break
                if mu != 0.0:
                    break
                alpha *= 0.5
            if accepted:
                break
        mu = max(10.0 * mu, mu_unit)
    return 0, 0, accepted, mu, mu_unit


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _pseudo_time_matrix(ev, c, pmass, KF, bend, nb):
    """KF = K + c M (`_kband` without the Newton's negative-stiffness part, M the lumped
    pseudo-mass ``pmass`` per free node on both of its coordinates)."""
    _kband(ev[1], ev[2], ev[3], ev[4], ev[5], ev[10], np.bool_(False), bend, KF, nb)
    for f in range(nb):
        KF[f, 2, 0, 0] += c * pmass[f]
        KF[f, 2, 1, 1] += c * pmass[f]


@njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
def _continuation(start, cs, evA, evB, YA, YB, Ystart, Ysave, pmass, lbar, nsolves, KF, du2, bend, bw, nb, m, nfd, L,
                  d, s, cx, dt, q, radii, kwheel, cst, icst, kb, inertia, istiff, yhat, terr, gauss, svals, sfirst,
                  lat, bk, bscr, sm, nodes_c):
    """Pseudo-time continuation to a stable equilibrium (docs/theory.md Sec. 14), compiled: the
    steps of the reference path's `NewtonSolver._continuation`. Implicit, fully damped
    pseudo-time steps R(Y) - c M (Y - Y_prev) = 0 with the lumped pseudo-mass M (node lengths
    over their mean), each by Newton on K + c M and taken only where the symmetric part of
    K + c M is positive definite; c starts at the stiffest diagonal entry of K, falls 10x / 4x /
    2x after a step that took 1-2 / 3-4 / more iterations, rises 4x after a refused one.

    ``start``: from ``Ystart``; else resumed from ``Ysave`` after a polish that failed. Once per
    decade of residual below 1e-3 it stops for a polish (a plain Newton of 10 iterations, which
    `solve_kernel` runs), its state kept in ``Ysave`` and ``cs`` (c, the residual of the last
    polish, the linear solves so far: at most ``nsolves``). Returns (status, the slot of the
    result (0: evA, YA; 1: evB, YB), residual, converged, polish wanted, ground points wanted);
    status 0 or FAIL_WORK."""
    if start:
        lm = 0.0
        for i in range(m):
            lm += lbar[i]
        lm /= m
        for f in range(nb):
            pmass[f] = lbar[f + 1] / lm
    Yfrom = Ystart if start else Ysave
    for i in range(m):
        YA[i, 0] = Yfrom[i, 0]
        YA[i, 1] = Yfrom[i, 1]
    _evaluate(YA, evA, d, s, cx, dt, q, radii, kwheel, cst, icst, kb, inertia, istiff, yhat, terr, gauss, svals,
              sfirst, lat, bk, bscr, sm, nodes_c)
    if evA[23][0] == -1:
        return FAIL_WORK, 0, math.inf, False, False, evA[23][2]
    if evA[23][0] != 0:
        return 0, 0, math.inf, False, False, 0
    cur = 0
    res, conv = _residual_norm(evA[0], evA[6], YA, d, L, cst)
    if start:
        _kband(evA[1], evA[2], evA[3], evA[4], evA[5], evA[10], np.bool_(False), bend, KF, nb)
        c = 0.0
        for f in range(nb):
            c = max(c, abs(KF[f, 2, 0, 0]), abs(KF[f, 2, 1, 1]))
        cs[0] = c
        cs[1] = math.inf
        cs[2] = 0.0
    c = cs[0]
    while not conv and cs[2] < nsolves:
        ev = evA if cur == 0 else evB
        Yp = YA if cur == 0 else YB
        evt = evB if cur == 0 else evA
        Yt = YB if cur == 0 else YA
        R0 = _free_norm(ev[0])
        ok = False
        moved = False
        inner = 0
        for inner in range(8):                       # Newton on the pseudo-time step
            se = evt if moved else ev
            sY = Yt if moved else Yp
            gn = 0.0
            for f in range(nb):
                g0 = se[0][f + 1, 0] - c * pmass[f] * (sY[f + 1, 0] - Yp[f + 1, 0])
                g1 = se[0][f + 1, 1] - c * pmass[f] * (sY[f + 1, 1] - Yp[f + 1, 1])
                du2[2 * f, 0] = g0
                du2[2 * f + 1, 0] = g1
                gn += g0 * g0 + g1 * g1
            _pseudo_time_matrix(se, c, pmass, KF, bend, nb)
            cs[2] += 1.0
            _symmetric_part(KF, nb, bw)
            if not _block_lu(KF, nb, bw, -1.0, np.bool_(True)):
                break
            if math.sqrt(gn) <= 1e-2 * R0:
                ok = True
                break
            _pseudo_time_matrix(se, c, pmass, KF, bend, nb)
            if not _block_lu(KF, nb, bw, -1.0, np.bool_(False)):
                break
            _block_solve(KF, nb, bw, du2, _I1)
            finite = True
            for i in range(nfd):
                if not math.isfinite(du2[i, 0]):
                    finite = False
                    break
            if not finite:
                break
            if not moved:
                for i in range(m):
                    Yt[i, 0] = Yp[i, 0]
                    Yt[i, 1] = Yp[i, 1]
            for f in range(nb):
                Yt[f + 1, 0] += du2[2 * f, 0]
                Yt[f + 1, 1] += du2[2 * f + 1, 0]
            _evaluate(Yt, evt, d, s, cx, dt, q, radii, kwheel, cst, icst, kb, inertia, istiff, yhat, terr, gauss,
                      svals, sfirst, lat, bk, bscr, sm, nodes_c)
            if evt[23][0] == -1:
                return FAIL_WORK, cur, math.inf, False, False, evt[23][2]
            if evt[23][0] != 0:
                break
            moved = True
        if not ok:
            c *= 4.0
            if c > 1e30:
                break
            continue
        if moved:
            cur = 1 - cur
        ev = evA if cur == 0 else evB
        Y = YA if cur == 0 else YB
        res, conv = _residual_norm(ev[0], ev[6], Y, d, L, cst)
        c *= (0.1 if inner < 2 else 0.25) if inner < 4 else 0.5      # easy steps: a longer next one
        if not conv and res < min(1e-3, 0.1 * cs[1]):
            cs[0] = c
            cs[1] = res                              # one polish per decade of residual
            for i in range(m):
                Ysave[i, 0] = Y[i, 0]
                Ysave[i, 1] = Y[i, 1]
            return 0, cur, res, False, True, 0
    cs[0] = c
    return 0, cur, res, conv, False, 0


@njit(cache=True, error_model="numpy")
def solve_kernel(q, qdot, dt, cst, icst, wheel, terr, gauss, s0, ma, mb, svals, sfirst, mode, Y0, bq, bqd, bnodes,
                 bSq, bSqd, same_top, blabels, inertia, lab_c, nodes_c, vel_c, jac, wf, wi, of, cap, lat, lout):
    """One warm solve of a track segment (TrackSegment.solve), start to end, allocation-free.

    mode 0 starts Newton from ``Y0``; mode 1 from the predictor on the base state
    (bq, bqd, bnodes, bSq, bSqd, same_top, blabels). ``wf``, ``wi`` are the segment's work
    arrays (`work_size`), ``of`` the float outputs (`out_layout`: F, J, Dm, Y, T, C, ground
    force, s, A, B, vA, vB, L, sigma_A, samples (x, z, sinkage, p, tau, j, W, element), the
    sensitivities du/dq, du/dqdot of the free nodes (written if ``jac``)), ``cap`` the room
    for ground points. Returns (status, Newton iterations, residual, number of ground points,
    smallest element tension [N]); FAIL_WORK: more room needed (the 4th value).

    ``lat`` empty: the planar model. Otherwise lateral shear (`_soil_contact`: lat = (v_y of the
    wheels [m/s], first grid index of the committed lateral field, its values [m])), and ``lout``
    (`lateral_size`) receives the lateral outputs (`_lateral`).
    """
    N = q.shape[0]
    nq = 3 * N
    m = s0.size
    n = m - 1
    nb = m - 2
    cp = n * N
    radii = wheel[0]
    kwheel = wheel[1]
    nfl, nin = work_size(m, N, cap)
    lay = out_layout(m, N, cap)
    if wf.size < nfl or wi.size < nin or of.size < lay[12]:
        return FAIL_WORK, 0, math.inf, cap, math.nan, -1
    # --- outputs and work arrays (views)
    F = of[lay[0]:lay[0] + 3 * N].reshape((N, 3))
    J = of[lay[1]:lay[1] + 9 * N * N].reshape((nq, nq))
    Dm = of[lay[2]:lay[2] + 9 * N * N].reshape((nq, nq))
    Yo = of[lay[3]:lay[3] + 2 * m].reshape((m, 2))
    To = of[lay[4]:lay[4] + n]
    Co = of[lay[5]:lay[5] + 2 * N].reshape((N, 2))
    Go = of[lay[6]:lay[6] + 2]
    s = of[lay[7]:lay[7] + m]
    CXo = of[lay[8]:lay[8] + 10]
    SMP = of[lay[9]:lay[9] + 8 * cap].reshape((8, cap))
    Xq = of[lay[10]:lay[11]].reshape((2 * nb, nq))
    Xd = of[lay[11]:lay[12]].reshape((2 * nb, nq))
    evA, YA, o, oint = _slot(wf, _I0, wi, _I0, m, cp, cap)
    evB, YB, o, oint = _slot(wf, o, wi, oint, m, cp, cap)
    cx, o = _take(wf, o, _I16)
    ce, o = _take(wf, o, N_CE * 6)
    ce = ce.reshape((N_CE, 6))
    d, o = _take(wf, o, n)
    dd, o = _take(wf, o, 6 * n)
    dd = dd.reshape((n, 6))
    lbar, o = _take(wf, o, m)
    dlbar, o = _take(wf, o, 6 * m)
    dlbar = dlbar.reshape((m, 6))
    kb, o = _take(wf, o, m)
    dkb, o = _take(wf, o, 6 * m)
    dkb = dkb.reshape((m, 6))
    istiff, o = _take(wf, o, m)
    dstiff, o = _take(wf, o, 6 * m)
    dstiff = dstiff.reshape((m, 6))
    yhat, o = _take(wf, o, 2 * m)
    yhat = yhat.reshape((m, 2))
    dyhat, o = _take(wf, o, 12 * m)
    dyhat = dyhat.reshape((m, 2, 6))
    bscr, o = _take(wf, o, 7 * n)
    bscr = bscr.reshape((n, 7))
    sm, o = _take(wf, o, _I80)
    K, o = _take(wf, o, 20 * m)
    K = K.reshape((m, 5, 2, 2))
    KF, o = _take(wf, o, 20 * m)
    KF = KF.reshape((m, 5, 2, 2))
    du, o = _take(wf, o, 2 * m)
    dPdd, o = _take(wf, o, 4 * n)
    Pe, o = _take(wf, o, 12 * m)
    Pd, o = _take(wf, o, 12 * m)
    Pn, o = _take(wf, o, 4 * nq)
    C4, o = _take(wf, o, 24 * n)
    Rf, o = _take(wf, o, 2 * m * 2 * nq)
    Gf, o = _take(wf, o, 2 * nq * nq)
    dqs, o = _take(wf, o, 2 * nq)
    o_cont = o                          # the continuation's arrays follow, carved only when it runs
    cmap, oint = _take(wi, oint, 2 * nq)
    cinv, oint = _take(wi, oint, 2 * nq)
    wi[nin - 1] = 0                     # set when the continuation runs (read by core/compiled.py)
    cw = (dPdd.reshape((n, 2, 2)), Pe.reshape((m, 2, 6)), Pd.reshape((m, 2, 6)), Pn.reshape((2, 2, nq)),
          C4.reshape((n, 4, 6)), Rf, cmap, cinv, Gf)
    bk = sm[64:72]          # Bekker constants (sm[:64] is the evaluation's scratch)
    # --- context (Sec. 1-2), kink springs (Sec. 13), inertia (Sec. 15)
    status = _context(q, qdot, radii, cst, s0, ma, mb, cx, ce, s, d, dd)
    CXo[0] = cx[X_A0]
    CXo[1] = cx[X_A1]
    CXo[2] = cx[X_B0]
    CXo[3] = cx[X_B1]
    CXo[4] = cx[X_VA0]
    CXo[5] = cx[X_VA1]
    CXo[6] = cx[X_VB0]
    CXo[7] = cx[X_VB1]
    CXo[8] = cx[X_L]
    CXo[9] = cx[X_SIGA]
    if status != 0:
        return status, 0, math.inf, 0, math.nan, -1
    L = cx[X_L]
    bend = icst[I_BEND] != 0
    bw = 2 if bend else 1
    _node_lengths(d, dd, lbar, dlbar)
    _kinks(lbar, dlbar, bend, icst[I_PITCH] != 0, cst[C_EI], cst[C_PIN], kb, dkb)
    if inertia:
        _inertia(s, ma, mb, cx[X_SIGA], ce, lbar, dlbar, dt, cst[C_MU], lab_c, nodes_c, vel_c, istiff, dstiff,
                 yhat, dyhat)
    if mode == 1:
        _predict(q, qdot, cx, s, bq, bqd, bnodes, bSq, bSqd, same_top, blabels, YA, dqs, cmap, cinv)
    else:
        for i in range(m):
            YA[i, 0] = Y0[i, 0]
            YA[i, 1] = Y0[i, 1]
    bk[0] = cst[C_SK]          # the pressure law's slab (`_soil_laws.power_slab`)
    bk[1] = cst[C_SN]
    bk[2] = cst[C_SD0]
    bk[3], bk[4] = onset_quadratic(bk[0], bk[1], bk[2])
    # --- Newton with a backtracking line search, then Levenberg-Marquardt (Sec. 9)
    cur = 0
    _evaluate(YA, evA, d, s, cx, dt, q, radii, kwheel, cst, icst, kb, inertia, istiff, yhat, terr, gauss, svals,
              sfirst, lat, bk, bscr, sm, nodes_c)
    st0 = evA[23][0]
    if st0 == -1:
        return FAIL_WORK, 0, math.inf, evA[23][2], math.nan, -1
    if st0 != 0:
        return FAIL_NEWTON, 0, math.inf, 0, math.nan, -1
    nfd = 2 * nb
    du2 = du[:nfd].reshape((nfd, 1))
    it = 0
    maxit = icst[I_MAXIT]
    polishing = False
    Ystart = Ysave = YA                 # (typed placeholders until the continuation carves its own)
    pmass = ccs = du
    while True:
        k = 0
        mu = 0.0
        res = math.inf
        conv = False
        while True:
            ev = evA if cur == 0 else evB
            Y = YA if cur == 0 else YB
            P = ev[0]
            res, conv = _residual_norm(P, ev[6], Y, d, L, cst)
            if conv:
                break
            if k >= maxit:
                break
            k += 1
            evt = evB if cur == 0 else evA
            Yt = YB if cur == 0 else YA
            stn, want, accepted, mu, mu_unit = _newton_step(
                ev, Y, evt, Yt, P, KF, du2, mu, bend, bw, nb, m, nfd, L, d, s, cx, dt, q, radii, kwheel, cst, icst,
                kb, inertia, istiff, yhat, terr, gauss, svals, sfirst, lat, bk, bscr, sm, nodes_c)
            if stn == FAIL_PIVOT and not polishing:
                return FAIL_PIVOT, it + k, math.inf, 0, math.nan, -1
            if stn == FAIL_WORK:
                return FAIL_WORK, it + k, math.inf, want, math.nan, -1
            if stn == FAIL_PIVOT or not accepted:
                break
            cur = 1 - cur
            mu = 0.0 if mu <= mu_unit else 0.1 * mu
        if polishing:
            ccs[2] += k
        else:
            it = k
        if conv or nb == 0 or icst[I_NCONT] <= 0:
            break
        # Newton alone did not converge: the pseudo-time continuation from the same start, as the
        # reference path would run it, with a Newton polish (this loop, 10 iterations) per decade
        if not polishing:
            Ystart, oc = _take(wf, o_cont, 2 * m)
            Ystart = Ystart.reshape((m, 2))
            Ysave, oc = _take(wf, oc, 2 * m)
            Ysave = Ysave.reshape((m, 2))
            pmass, oc = _take(wf, oc, m)
            ccs, oc = _take(wf, oc, _I4)            # its state: c, the last polish's residual, solves
            # Newton's start again (the predictor is a function of the inputs: the same nodes)
            if mode == 1:
                _predict(q, qdot, cx, s, bq, bqd, bnodes, bSq, bSqd, same_top, blabels, Ystart, dqs, cmap, cinv)
            else:
                for i in range(m):
                    Ystart[i, 0] = Y0[i, 0]
                    Ystart[i, 1] = Y0[i, 1]
            wi[nin - 1] = 1
        stc, cur, res, conv, polish, want = _continuation(
            not polishing, ccs, evA, evB, YA, YB, Ystart, Ysave, pmass, lbar, icst[I_NCONT], KF, du2, bend, bw, nb,
            m, nfd, L, d, s, cx, dt, q, radii, kwheel, cst, icst, kb, inertia, istiff, yhat, terr, gauss, svals,
            sfirst, lat, bk, bscr, sm, nodes_c)
        if stc == FAIL_WORK:
            return FAIL_WORK, it + int(ccs[2]), math.inf, want, math.nan, -1
        if conv or not polish:
            break
        polishing = True
        maxit = _I10
    if wi[nin - 1]:
        it += int(ccs[2])
    if not conv:
        return FAIL_NEWTON, it, res, 0, math.nan, -1
    ev = evA if cur == 0 else evB
    Y = YA if cur == 0 else YB
    # --- stability of a compressed state (Sec. 14): is the symmetric part of K positive definite?
    definite = -1
    if bend and nb > 0:
        compressed = False
        for e in range(n):
            if ev[6][e] <= -1e-4 * cst[C_EA]:
                compressed = True
                break
        if compressed:
            _kband(ev[1], ev[2], ev[3], ev[4], ev[5], ev[10], np.bool_(False), bend, KF, nb)
            _symmetric_part(KF, nb, bw)
            definite = 1 if _block_lu(KF, nb, bw, -1.0, np.bool_(True)) else 0
    # --- condensation (Sec. 10) and ground samples
    lat_on = lat.size > 0
    st = _condense(Y, ev, cx, ce, dt, s, d, dd, ma, mb, kb, dkb, inertia, istiff, dstiff, yhat, dyhat, radii, cst,
                   icst, jac, F, J, Dm, Co, Xq, Xd, cw, K, lat_on)
    if lat_on and st == OK:
        _lateral(Y, ev, cx, ce, dt, s, d, dd, ma, mb, kb, radii, cst, icst, q, lat, jac, J, Xq, Xd, K, lout, cap)
    for i in range(m):
        Yo[i, 0] = Y[i, 0]
        Yo[i, 1] = Y[i, 1]
    T = ev[6]
    tmin = math.inf
    for e in range(n):
        To[e] = T[e]
        tmin = min(tmin, T[e])
    Go[0] = ev[20][0]
    Go[1] = ev[20][1]
    gi = ev[21]
    gf = ev[22]
    npt = ev[23][2]
    for g in range(npt):
        e = gi[g]
        x = gf[g, G_XI]
        SMP[0, g] = Y[e, 0] + x * (Y[e + 1, 0] - Y[e, 0])
        SMP[1, g] = Y[e, 1] + x * (Y[e + 1, 1] - Y[e, 1])
        SMP[2, g] = gf[g, G_SINK]
        SMP[3, g] = gf[g, G_P]
        SMP[4, g] = gf[g, G_TAU]
        SMP[5, g] = gf[g, G_J]
        SMP[6, g] = gf[g, G_W]
        SMP[7, g] = e
    return st, it, res, npt, tmin, definite


@njit(cache=True, error_model="numpy")
def input_check(q, qdot, q_trial, q_commit):
    """(q and qdot all finite, max |q - q_trial|, max |q - q_commit|) in one call (the prologue of
    TrackSegment.solve: its finiteness checks and `_base`'s distances); same shapes."""
    fin = True
    dtr = 0.0
    dcm = 0.0
    for i in range(q.shape[0]):
        for c in range(q.shape[1]):
            v = q[i, c]
            if not (math.isfinite(v) and math.isfinite(qdot[i, c])):
                fin = False
            dtr = max(dtr, abs(v - q_trial[i, c]))
            dcm = max(dcm, abs(v - q_commit[i, c]))
    return fin, dtr, dcm


LATERAL_PLANAR = 0
"""`lateral_check`: the lateral velocities and the committed lateral field are all zero (the planar model)."""
LATERAL_NOT_FINITE = 1
"""`lateral_check`: a lateral velocity is not finite."""
LATERAL_UNSORTED = 2
"""`lateral_check`: the wheel centres are not strictly ascending in X."""
LATERAL_OK = 3
"""`lateral_check`: a solve with lateral shear."""


@njit(cache=True, error_model="numpy")
def lateral_check(v, q, jy):
    """The checks of a solve's lateral velocities ``v`` (N,) [m/s] in one call (the prologue of
    `TrackSegment._lateral_input`): LATERAL_NOT_FINITE, else LATERAL_PLANAR if ``v`` and the
    committed lateral field ``jy`` are all zero, else LATERAL_UNSORTED if the wheel centres'
    X (``q[:, 0]``) do not strictly ascend, else LATERAL_OK."""
    nonzero = False
    for i in range(v.size):
        if not math.isfinite(v[i]):
            return LATERAL_NOT_FINITE
        if v[i] != 0.0:
            nonzero = True
    if not nonzero:
        for i in range(jy.size):
            if jy[i] != 0.0:
                nonzero = True
                break
    if not nonzero:
        return LATERAL_PLANAR
    for i in range(q.shape[0] - 1):
        if not q[i + 1, 0] - q[i, 0] > 0.0:
            return LATERAL_UNSORTED
    return LATERAL_OK


# ---------------------------------------------------------------- docs/theory.md Sec. 7 (commit of j)
@njit(cache=True, error_model="numpy")
def advance_labels(sigA, L, dt, vA, vB, s_nodes, nodes, sp, sfirst, svals, k0, tx, tslope, tx0, tz0, X, contact, jc):
    """Material grid labels k0, k0 + 1, ... (as many as ``X`` holds) advanced over a committed
    step (`core.soil.SoilContact._advanced_shear`, the reference): their position X on the
    polygon (clamped to its ends), whether they are in ground contact, and their committed j
    plus the slip of the rim along the terrain over dt (docs/theory.md Sec. 7). In place."""
    nv = svals.size
    nn = s_nodes.size
    jn = 0
    for ii in range(X.size):
        k = k0 + ii
        si = k * sp - sigA
        # linear interpolation along the polygon (np.interp, the labels ascend with ii)
        while jn < nn - 2 and s_nodes[jn + 1] <= si:
            jn += 1
        if si <= s_nodes[0]:
            Xi = nodes[0, 0]
            Z = nodes[0, 1]
        elif si >= s_nodes[nn - 1]:
            Xi = nodes[nn - 1, 0]
            Z = nodes[nn - 1, 1]
        else:
            w = (si - s_nodes[jn]) / (s_nodes[jn + 1] - s_nodes[jn])
            Xi = nodes[jn, 0] + w * (nodes[jn + 1, 0] - nodes[jn, 0])
            Z = nodes[jn, 1] + w * (nodes[jn + 1, 1] - nodes[jn, 1])
        X[ii] = Xi
        contact[ii] = False
        jc[ii] = 0.0
        if not si <= L * (1.0 + 1e-9):       # a grid point at B (within round-off) stays on the track
            continue
        pc = np.searchsorted(tx, Xi, side="right")
        h = tz0[pc] + tslope[pc] * (Xi - tx0[pc])
        idx = k - sfirst
        j = svals[idx] if (nv and idx >= 0 and idx < nv) else 0.0
        if dt:
            sl = tslope[pc]
            iv = 1.0 / math.sqrt(1.0 + sl * sl)
            ratio = min(max(si / L, 0.0), 1.0)
            vs0 = (1.0 - ratio) * vA[0] + ratio * vB[0]
            vs1 = (1.0 - ratio) * vA[1] + ratio * vB[1]
            j = j + (vs0 + sl * vs1) * iv * dt
        jc[ii] = j
        contact[ii] = h - Z > 0.0


@njit(cache=True, error_model="numpy")
def commit_shear(sigA, L, dt, vA, vB, s_nodes, nodes, sp, sfirst, svals, tx, tslope, tx0, tz0):
    """New shear field at commit (core/history.py, `MeshHistory.commit`): grid points in ground contact
    advance by their slip v_t dt (`advance_labels`), points off the ground reset to zero. Returns
    (first, values)."""
    k0 = math.floor(sigA / sp) - 1
    k1 = math.ceil((sigA + L) / sp) + 1
    nk = k1 - k0 + 1
    X = np.empty(nk)
    contact = np.empty(nk, dtype=np.bool_)
    out = np.empty(nk)
    advance_labels(sigA, L, dt, vA, vB, s_nodes, nodes, sp, sfirst, svals, k0, tx, tslope, tx0, tz0, X, contact, out)
    for ii in range(nk):
        if not contact[ii]:
            out[ii] = 0.0
    return k0, out


@njit(cache=True, error_model="numpy")
def commit_lateral_shear(sigA, L, dt, vA, vB, s_nodes, nodes, sp, sfirst, svals, yfirst, yvals, q, vlat, tx, tslope,
                         tx0, tz0, K):
    """New lateral shear field j_y at commit (docs/theory.md "Lateral shear"), on the labels of
    `commit_shear`'s: grid points in ground contact (as j_x's, `advance_labels`) advance by
    v_y(X) dt (`_bracket`: v_y of the wheels ``vlat`` [m/s] linear in X between them), points off
    the ground reset to zero. ``yfirst``, ``yvals``: the committed lateral field. Returns (first,
    values)."""
    k0 = math.floor(sigA / sp) - 1
    k1 = math.ceil((sigA + L) / sp) + 1
    nk = k1 - k0 + 1
    X = np.empty(nk)
    contact = np.empty(nk, dtype=np.bool_)
    jx = np.empty(nk)
    advance_labels(sigA, L, dt, vA, vB, s_nodes, nodes, sp, sfirst, svals, k0, tx, tslope, tx0, tz0, X, contact, jx)
    out = np.zeros(nk)
    ny = yvals.size
    for ii in range(nk):
        if not contact[ii]:
            continue
        idx = k0 + ii - yfirst
        j = yvals[idx] if (idx >= 0 and idx < ny) else 0.0
        _a, _tv, _tf, vy, _dv = _bracket(X[ii], q, vlat)
        out[ii] = lateral_shear_reversal(j, vy * dt, K)
    return k0, out


LATERAL_ELASTIC_RANGE = 3.0
"""c: a ground point's lateral shear displacement is recovered on a reversal of its slip up to c K
(K the soil's shear modulus), where Janosi-Hanamoto's shear is 1 - exp(-c) = 95 % mobilised; what
lies beyond is plastic flow (docs/theory.md "Lateral shear", reversal)."""


@njit(cache=True, error_model="numpy", fastmath=False)
def lateral_shear_reversal(j, d, K):
    """A ground point's lateral shear displacement after the lateral slip ``d`` [m] from ``j`` [m]
    (docs/theory.md "Lateral shear", reversal): ``j + d``, except that where the slip reverses
    (j d < 0) from beyond the elastic range c K (:data:`LATERAL_ELASTIC_RANGE`), the
    displacement beyond it is plastic and not recovered: the reverse slip starts from +/- c K."""
    if j * d < 0.0:
        cap = LATERAL_ELASTIC_RANGE * K
        if j > cap:
            j = cap
        elif j < -cap:
            j = -cap
    return j + d


@njit(cache=True, error_model="numpy")
def commit_velocities(nodes, labels, lab_c, nodes_c, dt):
    """Node velocities (y - y_c(label)) / dt at commit (inertia, docs/theory.md Sec. 15)."""
    v = np.empty_like(nodes)
    for c in range(2):
        yc = np.interp(labels, lab_c, np.ascontiguousarray(nodes_c[:, c]))
        for i in range(nodes.shape[0]):
            v[i, c] = (nodes[i, c] - yc[i]) / dt
    return v


@njit(cache=True, error_model="numpy")
def history_drift(nodes, nodes_c, du_dq, du_dqdot, q, q_c, qdot, qdot_c, drift_c):
    """The history drift of a commit and the next step's predictor base (docs/theory.md Sec. 9).

    ``drift`` (m - 2, 2) [m]: the part of the committed step's free-node motion that the
    sensitivities of the step's base did not foresee, nodes - nodes_c - du_dq (q - q_c) -
    du_dqdot (qdot - qdot_c), with ``nodes_c``, ``q_c``, ``qdot_c``, ``du_dq``, ``du_dqdot`` the
    previous commit's. It is the effect of what the previous commit changed besides q and qdot
    (shear history, the soil damping's reference, committed node velocities, soil memory)
    plus the predictor's second-order terms. ``start`` (m, 2): the nodes the next step's
    predictor starts from, ``nodes`` moved by the drift extrapolated to the next step,
    2 drift - drift_c (drift_c the previous commit's drift, same shape), or by the drift alone
    if ``drift_c`` is empty. Returns (drift, start)."""
    m = nodes.shape[0]
    N = q.shape[0]
    nqq = 3 * N
    dq = np.empty(nqq)
    dqd = np.empty(nqq)
    for c in range(nqq):
        dq[c] = q[c // 3, c % 3] - q_c[c // 3, c % 3]
        dqd[c] = qdot[c // 3, c % 3] - qdot_c[c // 3, c % 3]
    drift = np.empty((m - 2, 2))
    start = nodes.copy()
    second = drift_c.shape[0] == m - 2
    for f in range(m - 2):
        for r in range(2):
            row = 2 * f + r
            acc = 0.0
            for c in range(nqq):
                acc += du_dq[row, c] * dq[c] + du_dqdot[row, c] * dqd[c]
            v = nodes[f + 1, r] - nodes_c[f + 1, r] - acc
            drift[f, r] = v
            start[f + 1, r] += 2.0 * v - drift_c[f, r] if second else v
    return drift, start


# ---------------------------------------------------------------- free span: docs/theory.md Sec. 2-3 closed form
@njit(cache=True, error_model="numpy")
def span_kernel(q, radii, phi_ref0, phi_ref1, beta_ref, Lref, EA, eps, width_tr, half_w):
    """Forces and Jacobian of a straight one-element span (core/span.py, `TrackSpan.solve`).

    Returns (status, out) with out a fresh flat array: F (2, 3) [0:6], J (6, 6) [6:42],
    damping (6, 6) zeros [42:78], nodes (2, 2) [78:82], s = (0, L) [82:84], (T,) [84],
    weight force (2,) [85:87], ground force zeros (2,) [87:89], wheel contact forces zeros
    (2, 2) [89:93]."""
    out = np.zeros(93)
    ok = True
    for i in range(2):
        for c in range(3):
            if not math.isfinite(q[i, c]):
                ok = False
    r0 = radii[0]
    r1 = radii[1]
    x1 = q[0, 0]
    z1 = q[0, 1]
    dx = q[1, 0] - x1
    dz = q[1, 1] - z1
    dr = r0 - r1
    geometry_ok, nx, nz, dn00, dn01, dn10, dn11 = _lower_tangent(dx, dz, dr)
    status = 0 if (ok and geometry_ok) else FAIL_GEOMETRY
    Ax = x1 + r0 * nx
    Az = z1 + r0 * nz
    Bx = x1 + dx + r1 * nx
    Bz = z1 + dz + r1 * nz
    db0 = -nz * dn00 + nx * dn10
    db1 = -nz * dn01 + nx * dn11
    beta = math.atan2(nz, nx)
    dbeta = _wrap_angle(beta - beta_ref)
    L = Lref + r0 * (q[0, 2] - phi_ref0 - dbeta) - r1 * (q[1, 2] - phi_ref1 - dbeta)
    if status == 0 and not L > 0.0:
        status = FAIL_LENGTH
    out[78] = Ax
    out[79] = Az
    out[80] = Bx
    out[81] = Bz
    out[83] = L
    if status != 0:
        return status, out
    # dn/dq (2, 6), dbeta/dq, dL/dq
    dn = np.empty((2, 6))
    dn[0, 0] = -dn00
    dn[0, 1] = -dn01
    dn[0, 2] = 0.0
    dn[0, 3] = dn00
    dn[0, 4] = dn01
    dn[0, 5] = 0.0
    dn[1, 0] = -dn10
    dn[1, 1] = -dn11
    dn[1, 2] = 0.0
    dn[1, 3] = dn10
    dn[1, 4] = dn11
    dn[1, 5] = 0.0
    dL = np.empty(6)
    dL[0] = -(r1 - r0) * db0
    dL[1] = -(r1 - r0) * db1
    dL[2] = r0
    dL[3] = (r1 - r0) * db0
    dL[4] = (r1 - r0) * db1
    dL[5] = -r1
    ddx = Bx - Ax
    ddz = Bz - Az
    ln, e0, e1, lam, T, Tp, k00, k01, k11, _, _, _ = string_pull(ddx, ddz, L, EA, eps, width_tr)
    wz = -half_w * L
    out[84] = T
    out[86] = 2.0 * wz
    c = -Tp * lam / L
    for col in range(6):
        # d(B - A)/dq = (r1 - r0) dn/dq + the wheel centres
        dD0 = (r1 - r0) * dn[0, col]
        dD1 = (r1 - r0) * dn[1, col]
        if col == 0:
            dD0 -= 1.0
        elif col == 1:
            dD1 -= 1.0
        elif col == 3:
            dD0 += 1.0
        elif col == 4:
            dD1 += 1.0
        dp0 = k00 * dD0 + k01 * dD1 + e0 * c * dL[col]
        dp1 = k01 * dD0 + k11 * dD1 + e1 * c * dL[col]
        for i in range(2):
            sign = 1.0 if i == 0 else -1.0
            r = r0 if i == 0 else r1
            P0 = sign * T * e0
            P1 = sign * T * e1 + wz
            dP0 = sign * dp0
            dP1 = sign * dp1 - half_w * dL[col]
            out[6 + (3 * i) * 6 + col] = dP0
            out[6 + (3 * i + 1) * 6 + col] = dP1
            out[6 + (3 * i + 2) * 6 + col] = r * (dn[0, col] * P1 + nx * dP1 - dn[1, col] * P0 - nz * dP0)
    for i in range(2):
        sign = 1.0 if i == 0 else -1.0
        r = r0 if i == 0 else r1
        P0 = sign * T * e0
        P1 = sign * T * e1 + wz
        out[3 * i] = P0
        out[3 * i + 1] = P1
        out[3 * i + 2] = r * (nx * P1 - nz * P0)
    return status, out


# ---------------------------------------------------------------- docs/theory.md Sec. 16 (soil memory)
ENTRY_SPEED = 0.1     # m/s: the entry/exit forces fade in as tanh(v / ENTRY_SPEED) (core/soil.py)


@njit(cache=True, error_model="numpy")
def memory_end_forces(q, qdot, radii, cst, icst, terr, jac, F, J, Dm, G, Y, x_lo, x_hi):
    """Soil memory: the work done on the soil outside the segment as horizontal forces on the
    end wheels (`core.soil.SoilContact._entry_exit`, the reference), added to the compiled
    solve's outputs F (N, 3), J, Dm (3N, 3N) (if ``jac``) and the ground force G (2,) in place.
    The leading end gets -s b w_entry, the trailing end +s b w_exit (`_soil_laws.end_work`),
    s = tanh(v / ENTRY_SPEED), v the mean X velocity of the end wheels. Returns False (and adds
    nothing) if a node of the solution Y lies outside (x_lo, x_hi) [m], the memory window the
    solve read."""
    for i in range(Y.shape[0]):
        if not (x_lo < Y[i, 0] < x_hi):
            return False
    N = q.shape[0]
    nq = 3 * N
    v = 0.5 * (qdot[0, 0] + qdot[N - 1, 0])
    sv = math.tanh(v / ENTRY_SPEED)
    if sv == 0.0:
        return True
    ds = 0.5 * (1.0 - sv * sv) / ENTRY_SPEED
    r1 = radii[0]
    rN = radii[N - 1]
    dx = q[N - 1, 0] - q[0, 0]
    dz = q[N - 1, 1] - q[0, 1]
    ok, nx, nz, dn00, dn01, dn10, dn11 = _lower_tangent(dx, dz, r1 - rN)
    nb = icst[I_NB]
    nlev = icst[I_NLEV]
    bp = terr[1:nb + 1]
    tslope = terr[nb + 2:2 * nb + 3]
    tinter = terr[2 * nb + 3:3 * nb + 4]
    nmem = icst[I_NMEM]
    mo = 3 * nb + 4 + nlev
    mfull = terr[mo:mo + nmem]
    mold = terr[mo + nmem:mo + 2 * nmem]
    slab = np.empty(5)
    slab[0] = cst[C_SK]
    slab[1] = cst[C_SN]
    slab[2] = cst[C_SD0]
    slab[3], slab[4] = onset_quadratic(slab[0], slab[1], slab[2])
    b = cst[C_B]
    kind = icst[I_KIND]
    for end in range(2):
        w = 0 if end == 0 else N - 1
        r = r1 if end == 0 else rN
        col = 0 if end == 0 else nq - 3
        PX = q[w, 0] + r * nx
        PZ = q[w, 1] + r * nz
        leads = (w == N - 1) == (sv > 0.0)
        piece = np.searchsorted(bp, PX, side="right")
        slope = tslope[piece]
        delta = tinter[piece] + slope * PX - PZ
        zm, dzm = ramped_max_sinkage(PX, mfull, mold, cst[C_MFIRST], cst[C_MSP], cst[C_LEADX], cst[C_LEADS],
                                     cst[C_RAMP])
        e, de_dd, de_dz = end_work(kind, delta, zm, leads, slab, cst[C_K0], cst[C_AU])
        if e == 0.0 and de_dd == 0.0:
            continue
        sign = -1.0 if leads else 1.0
        fx = sign * sv * b * e
        F[w, 0] += fx
        G[0] += fx
        if jac:
            cX = sign * sv * b * (de_dd * slope + de_dz * dzm)
            cZ = -sign * sv * b * de_dd
            # dP/dq of the tangent point P = q_w + r n(q_N - q_1): columns of the end wheels
            for k in range(2):
                sk = -1.0 if k == 0 else 1.0
                c0 = 0 if k == 0 else nq - 3
                J[3 * w, c0] += cX * (r * sk * dn00) + cZ * (r * sk * dn10)
                J[3 * w, c0 + 1] += cX * (r * sk * dn01) + cZ * (r * sk * dn11)
            J[3 * w, col] += cX
            J[3 * w, col + 1] += cZ
            fv = sign * ds * b * e
            Dm[3 * w, 0] += fv
            Dm[3 * w, nq - 3] += fv
    return True
