"""6-DoF rigid-body dynamics of the BlueROV2 (Fossen 2011; the paper's eq. 4-11).

Conventions (stated once for the whole simulator)
-------------------------------------------------
- World frame NED: x north, y east, z down; ``eta = [x, y, z, phi, theta, psi]`` (m, rad),
  z is depth (+down), psi is heading (clockwise seen from above), all Euler angles zyx.
- Body frame: x forward, y starboard, z down, origin at the centre of buoyancy;
  ``nu = [u, v, w, p, q, r]`` (m/s, rad/s).
- Model (eq. 4): ``M nu_dot + C(nu) nu + D(nu_r) nu_r + g(eta) = tau`` with
  ``M = M_RB + M_A``; the Coriolis-centripetal part is split into ``C_RB(nu) nu`` and
  ``C_A(nu_r) nu_r`` (optionally scaled, see ``VehicleParams.added_mass_coriolis_scale``),
  and damping acts on the velocity relative to the water
  ``nu_r = nu - [R^T v_c; 0]`` (v_c the NED current). The current's own acceleration
  (Froude-Krylov term ``M_A nu_c_dot``) is neglected: the current changes slowly.
- Kinematics (eq. 6, 8-11): ``eta_dot = J(eta) nu``. Euler angles are singular at
  theta = +-90 deg (J2 divides by cos theta); the BlueROV2 is strongly self-righting in
  pitch (r_g below r_b), so the simulator never goes near it; |cos theta| is only kept
  away from zero to avoid a division by zero.
- Water surface: buoyancy falls linearly to zero as the vehicle emerges above z = 0 over
  its height h (``B_eff = B * clip(1 + z/h, 0, 1)``), so at rest it floats at
  ``z = -h (1 - W/B)`` (about -4 mm with the defaults), never above; z is clamped at -h.
- Floor (optional): the vehicle cannot go below ``floor_depth_m``: on contact z is clamped
  and the downward NED velocity is removed.

``RigidBody`` integrates with a fixed-step classical RK4 written in scalar Python (the
state is small; numpy's per-call overhead would dominate). The numpy functions in this
module (``mass_matrix``, ``coriolis_matrix``, ``damping_matrix``, ``restoring_forces``,
``kinematics_matrix``, ``derivative_reference``) are the same model written plainly from
the matrices; they are the reference the fast path is tested against.
"""

from __future__ import annotations

import math

import numpy as np

from sitl.params import VehicleParams

__all__ = [
    "skew",
    "wrap_pi",
    "mass_matrix_rb",
    "added_mass_matrix",
    "mass_matrix",
    "coriolis_matrix",
    "damping_matrix",
    "restoring_forces",
    "kinematics_matrix",
    "rotation_matrix",
    "buoyancy_scale",
    "derivative_reference",
    "kinetic_energy",
    "RigidBody",
]

_MIN_COS_THETA = 1e-6


def skew(a) -> np.ndarray:
    """Skew-symmetric matrix S(a) with S(a) b = a x b."""
    ax, ay, az = (float(x) for x in a)
    return np.array([[0.0, -az, ay], [az, 0.0, -ax], [-ay, ax, 0.0]])


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to (-pi, pi] (rad)."""
    a = math.fmod(angle_rad + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def mass_matrix_rb(vp: VehicleParams) -> np.ndarray:
    """Rigid-body mass matrix M_RB about the body origin (Fossen 2011, eq. 3.44)."""
    m = vp.mass
    s = skew(vp.r_g_m)
    mrb = np.zeros((6, 6))
    mrb[:3, :3] = m * np.eye(3)
    mrb[:3, 3:] = -m * s
    mrb[3:, :3] = m * s
    mrb[3:, 3:] = np.diag(vp.inertia_kg_m2)
    return mrb


def added_mass_matrix(vp: VehicleParams) -> np.ndarray:
    """Added mass M_A = -diag(X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot)."""
    return -np.diag(vp.added_mass)


def mass_matrix(vp: VehicleParams) -> np.ndarray:
    """M = M_RB + M_A (paper eq. 4), symmetric positive definite."""
    return mass_matrix_rb(vp) + added_mass_matrix(vp)


def coriolis_matrix(m6: np.ndarray, nu) -> np.ndarray:
    """Coriolis-centripetal matrix of a symmetric mass matrix (Fossen 2011, Thm 3.2).

    ``C(nu) = [[0, -S(M11 nu1 + M12 nu2)], [-S(M11 nu1 + M12 nu2), -S(M21 nu1 + M22 nu2)]]``,
    skew-symmetric, so ``nu^T C(nu) nu = 0``. Used for both M_RB (with nu) and M_A (with nu_r).
    """
    nu = np.asarray(nu, dtype=float)
    a = m6[:3, :3] @ nu[:3] + m6[:3, 3:] @ nu[3:]
    b = m6[3:, :3] @ nu[:3] + m6[3:, 3:] @ nu[3:]
    c = np.zeros((6, 6))
    c[:3, 3:] = -skew(a)
    c[3:, :3] = -skew(a)
    c[3:, 3:] = -skew(b)
    return c


def damping_matrix(vp: VehicleParams, nu_r) -> np.ndarray:
    """D(nu_r) = -diag(X_u, ...) - diag(X_u|u|, ...) |nu_r| (linear + quadratic)."""
    nu_r = np.asarray(nu_r, dtype=float)
    return -np.diag(vp.linear_damping) - np.diag(vp.quadratic_damping) * np.abs(nu_r)


def rotation_matrix(phi: float, theta: float, psi: float) -> np.ndarray:
    """Body-to-NED rotation J1 (paper eq. 9)."""
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    return np.array(
        [
            [cp * ct, -sp * cf + sf * st * cp, sp * sf + st * cp * cf],
            [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
            [-st, sf * ct, cf * ct],
        ]
    )


def kinematics_matrix(eta) -> np.ndarray:
    """J(eta) = blockdiag(J1, J2) (paper eq. 8-10)."""
    phi, theta, psi = (float(x) for x in eta[3:6])
    cf, sf = math.cos(phi), math.sin(phi)
    ct = math.cos(theta)
    ct = math.copysign(max(abs(ct), _MIN_COS_THETA), ct)
    tt = math.sin(theta) / ct
    j = np.zeros((6, 6))
    j[:3, :3] = rotation_matrix(phi, theta, psi)
    j[3:, 3:] = [[1.0, sf * tt, cf * tt], [0.0, cf, -sf], [0.0, sf / ct, cf / ct]]
    return j


def buoyancy_scale(z_m: float, height_m: float) -> float:
    """Fraction of the buoyancy left at depth z: 1 submerged, falling linearly to 0 at z = -h."""
    return min(1.0, max(0.0, 1.0 + z_m / height_m))


def restoring_forces(eta, weight_n: float, buoyancy_n: float, r_g, r_b) -> np.ndarray:
    """Restoring forces and moments g(eta) (Fossen 2011, eq. 4.6), body frame.

    Parameters
    ----------
    eta : array_like, shape (6,)
        Pose; only phi and theta are used (rad).
    weight_n, buoyancy_n : float
        W and the (already surface-scaled) B (N).
    r_g, r_b : array_like, shape (3,)
        Centres of gravity and buoyancy, body frame (m).
    """
    phi, theta = float(eta[3]), float(eta[4])
    w, b = weight_n, buoyancy_n
    # Computed as f_g + f_b expressed in body and their moments, instead of expanding
    # eq. 4.6, so this reference is independent of the expanded scalar fast path.
    r = rotation_matrix(phi, theta, 0.0)
    f_g = r.T @ np.array([0.0, 0.0, w])
    f_b = -(r.T @ np.array([0.0, 0.0, b]))
    m = np.cross(np.asarray(r_g, float), f_g) + np.cross(np.asarray(r_b, float), f_b)
    return -np.concatenate([f_g + f_b, m])


def derivative_reference(vp: VehicleParams, eta, nu, tau, current_ned_m_s=(0.0, 0.0, 0.0),
                         buoyancy_n: float | None = None):
    """State derivative written with matrices (slow reference for tests).

    Returns
    -------
    eta_dot, nu_dot : ndarray, shape (6,)
        From eq. 6 and eq. 4 solved for nu_dot.
    """
    eta = np.asarray(eta, dtype=float)
    nu = np.asarray(nu, dtype=float)
    b = vp.buoyancy_n * buoyancy_scale(eta[2], vp.height_m) if buoyancy_n is None else buoyancy_n
    j = kinematics_matrix(eta)
    nu_c = np.concatenate([j[:3, :3].T @ np.asarray(current_ned_m_s, float), np.zeros(3)])
    nu_r = nu - nu_c
    mrb, ma = mass_matrix_rb(vp), added_mass_matrix(vp)
    rhs = (
        np.asarray(tau, dtype=float)
        - coriolis_matrix(mrb, nu) @ nu
        - vp.added_mass_coriolis_scale * coriolis_matrix(ma, nu_r) @ nu_r
        - damping_matrix(vp, nu_r) @ nu_r
        - restoring_forces(eta, vp.weight_n, b, vp.r_g_m, vp.r_b_m)
    )
    return j @ nu, np.linalg.solve(mrb + ma, rhs)


def kinetic_energy(vp: VehicleParams, nu) -> float:
    """Kinetic energy 1/2 nu^T M nu (J), rigid body plus added mass."""
    nu = np.asarray(nu, dtype=float)
    return 0.5 * float(nu @ mass_matrix(vp) @ nu)


class RigidBody:
    """Fixed-step RK4 integrator of the vehicle's 6-DoF state (scalar fast path).

    Parameters
    ----------
    vp : VehicleParams
    water_density_kg_m3 : float
        Scales the buoyancy given at ``vp.buoyancy_ref_density_kg_m3``.
    floor_depth_m : float or None
        Depth of the floor (m), or None.
    eta, nu : array_like, shape (6,)
        Initial pose and velocity.
    """

    def __init__(self, vp: VehicleParams | None = None, water_density_kg_m3: float = 1000.0,
                 floor_depth_m: float | None = None, eta=None, nu=None):
        self.vp = vp or VehicleParams()
        self.floor_depth_m = floor_depth_m
        self.eta = [0.0] * 6 if eta is None else [float(x) for x in eta]
        self.nu = [0.0] * 6 if nu is None else [float(x) for x in nu]
        self.buoyancy_n = self.vp.buoyancy_n * water_density_kg_m3 / self.vp.buoyancy_ref_density_kg_m3
        self.minv = np.linalg.inv(mass_matrix(self.vp))
        if _is_symmetric_vehicle(self.vp):
            self._f = _make_derivative_symmetric(self.vp, self.buoyancy_n, self.minv)
        else:
            self._f = _make_derivative(self.vp, self.buoyancy_n, self.minv)

    def derivative(self, eta, nu, tau, current_ned_m_s=(0.0, 0.0, 0.0)):
        """Fast state derivative: (eta_dot, nu_dot) as lists (same model as the reference)."""
        d = self._f(list(eta) + list(nu), tau, tuple(current_ned_m_s))
        return d[:6], d[6:]

    def step(self, h: float, tau, current_ned_m_s=(0.0, 0.0, 0.0)) -> None:
        """One RK4 step of ``h`` seconds with the body wrench ``tau`` held (zero-order hold).

        Parameters
        ----------
        h : float
            Step (s).
        tau : sequence of 6 floats
            Body wrench X, Y, Z (N), K, M, N (N m): thrust plus any disturbance.
        current_ned_m_s : sequence of 3 floats
            Water current over the step, NED (m/s).
        """
        f = self._f
        vc = current_ned_m_s
        x = self.eta + self.nu
        k1 = f(x, tau, vc)
        hh = 0.5 * h
        k2 = f(_axpy(x, k1, hh), tau, vc)
        k3 = f(_axpy(x, k2, hh), tau, vc)
        k4 = f(_axpy(x, k3, h), tau, vc)
        x = _rk4_combine(x, k1, k2, k3, k4, h / 6.0)
        eta = x[:6]
        nu = x[6:]
        if not -math.pi < eta[3] <= math.pi:
            eta[3] = wrap_pi(eta[3])
        if not -math.pi < eta[5] <= math.pi:
            eta[5] = wrap_pi(eta[5])
        self.eta = eta
        self.nu = nu
        self._constrain()

    def _constrain(self) -> None:
        eta, nu = self.eta, self.nu
        z = eta[2]
        top = -self.vp.height_m
        floor = self.floor_depth_m
        if z < top:
            self._clamp_vertical(top, upward=True)
        elif floor is not None and z > floor:
            self._clamp_vertical(floor, upward=False)

    def _clamp_vertical(self, z_m: float, upward: bool) -> None:
        """Put the vehicle at ``z_m`` and remove the NED vertical velocity into the boundary."""
        self.eta[2] = z_m
        r = rotation_matrix(self.eta[3], self.eta[4], self.eta[5])
        v_ned = r @ np.array(self.nu[:3])
        if (upward and v_ned[2] < 0.0) or (not upward and v_ned[2] > 0.0):
            v_ned[2] = 0.0
            self.nu[:3] = (r.T @ v_ned).tolist()


def _axpy(x, k, c):
    """x + c k for 12-element lists (unrolled: about twice as fast as a comprehension)."""
    x0, x1, x2, x3, x4, x5, x6, x7, x8, x9, x10, x11 = x
    k0, k1, k2, k3, k4, k5, k6, k7, k8, k9, k10, k11 = k
    return [x0 + c * k0, x1 + c * k1, x2 + c * k2, x3 + c * k3, x4 + c * k4, x5 + c * k5,
            x6 + c * k6, x7 + c * k7, x8 + c * k8, x9 + c * k9, x10 + c * k10, x11 + c * k11]


def _rk4_combine(x, k1, k2, k3, k4, h6):
    """x + h/6 (k1 + 2 k2 + 2 k3 + k4)."""
    return [a + h6 * (b1 + 2.0 * (b2 + b3) + b4) for a, b1, b2, b3, b4 in zip(x, k1, k2, k3, k4)]


def _make_derivative(vp: VehicleParams, buoyancy_n: float, minv: np.ndarray):
    """Build the scalar derivative ``f(x, tau, vc) -> list(12)`` with the constants bound."""
    m = vp.mass
    W = vp.weight_n
    B0 = buoyancy_n
    hgt = vp.height_m
    xg, yg, zg = vp.r_g_m
    xb, yb, zb = vp.r_b_m
    ix, iy, iz = vp.inertia_kg_m2
    # added-mass momenta in C_A(nu_r) nu_r, scaled by added_mass_coriolis_scale
    s0, s1, s2, s3, s4, s5 = (-x * vp.added_mass_coriolis_scale for x in vp.added_mass)
    l0, l1, l2, l3, l4, l5 = (-x for x in vp.linear_damping)
    q0, q1, q2, q3, q4, q5 = (-x for x in vp.quadratic_damping)
    (
        (m00, m01, m02, m03, m04, m05),
        (m10, m11, m12, m13, m14, m15),
        (m20, m21, m22, m23, m24, m25),
        (m30, m31, m32, m33, m34, m35),
        (m40, m41, m42, m43, m44, m45),
        (m50, m51, m52, m53, m54, m55),
    ) = minv.tolist()
    cos, sin, fabs = math.cos, math.sin, math.fabs

    def f(x, tau, vc):
        _, _, z, phi, theta, psi, u, v, w, p, q, r = x
        cf, sf = cos(phi), sin(phi)
        ct, st = cos(theta), sin(theta)
        cp, sp = cos(psi), sin(psi)
        if fabs(ct) < _MIN_COS_THETA:
            ct = _MIN_COS_THETA if ct >= 0.0 else -_MIN_COS_THETA
        # J1 (eq. 9)
        r00 = cp * ct
        r01 = -sp * cf + sf * st * cp
        r02 = sp * sf + st * cp * cf
        r10 = sp * ct
        r11 = cp * cf + sf * st * sp
        r12 = -cp * sf + st * sp * cf
        r20 = -st
        r21 = sf * ct
        r22 = cf * ct
        # eq. 6 with J2 (eq. 10)
        tt = st / ct
        xd = r00 * u + r01 * v + r02 * w
        yd = r10 * u + r11 * v + r12 * w
        zd = r20 * u + r21 * v + r22 * w
        phid = p + (sf * q + cf * r) * tt
        thetad = cf * q - sf * r
        psid = (sf * q + cf * r) / ct
        # velocity relative to the water (current is irrotational)
        cx, cy, cz = vc
        if cx or cy or cz:
            ur = u - (r00 * cx + r10 * cy + r20 * cz)
            vr = v - (r01 * cx + r11 * cy + r21 * cz)
            wr = w - (r02 * cx + r12 * cy + r22 * cz)
        else:
            ur, vr, wr = u, v, w
        # C_RB(nu) nu = [nu2 x p1; nu1 x p1 + nu2 x p2], p = M_RB nu (Fossen Thm 3.2)
        p1x = m * (u + q * zg - r * yg)
        p1y = m * (v + r * xg - p * zg)
        p1z = m * (w + p * yg - q * xg)
        p2x = m * (yg * w - zg * v) + ix * p
        p2y = m * (zg * u - xg * w) + iy * q
        p2z = m * (xg * v - yg * u) + iz * r
        # C_A(nu_r) nu_r with diagonal added mass
        pax, pay, paz = s0 * ur, s1 * vr, s2 * wr
        pbx, pby, pbz = s3 * p, s4 * q, s5 * r
        c0 = (q * p1z - r * p1y) + (q * paz - r * pay)
        c1 = (r * p1x - p * p1z) + (r * pax - p * paz)
        c2 = (p * p1y - q * p1x) + (p * pay - q * pax)
        c3 = (v * p1z - w * p1y + q * p2z - r * p2y) + (vr * paz - wr * pay + q * pbz - r * pby)
        c4 = (w * p1x - u * p1z + r * p2x - p * p2z) + (wr * pax - ur * paz + r * pbx - p * pbz)
        c5 = (u * p1y - v * p1x + p * p2y - q * p2x) + (ur * pay - vr * pax + p * pby - q * pbx)
        # restoring (Fossen 2011, eq. 4.6) with surface-scaled buoyancy
        B = B0 if z >= 0.0 else B0 * max(0.0, 1.0 + z / hgt)
        wb = W - B
        xw = xg * W - xb * B
        yw = yg * W - yb * B
        zw = zg * W - zb * B
        ctcf = ct * cf
        ctsf = ct * sf
        g0 = wb * st
        g1 = -wb * ctsf
        g2 = -wb * ctcf
        g3 = -yw * ctcf + zw * ctsf
        g4 = zw * st + xw * ctcf
        g5 = -xw * ctsf - yw * st
        # rhs = tau - C nu - D(nu_r) nu_r - g
        t0, t1, t2, t3, t4, t5 = tau
        f0 = t0 - c0 - (l0 + q0 * fabs(ur)) * ur - g0
        f1 = t1 - c1 - (l1 + q1 * fabs(vr)) * vr - g1
        f2 = t2 - c2 - (l2 + q2 * fabs(wr)) * wr - g2
        f3 = t3 - c3 - (l3 + q3 * fabs(p)) * p - g3
        f4 = t4 - c4 - (l4 + q4 * fabs(q)) * q - g4
        f5 = t5 - c5 - (l5 + q5 * fabs(r)) * r - g5
        return [
            xd, yd, zd, phid, thetad, psid,
            m00 * f0 + m01 * f1 + m02 * f2 + m03 * f3 + m04 * f4 + m05 * f5,
            m10 * f0 + m11 * f1 + m12 * f2 + m13 * f3 + m14 * f4 + m15 * f5,
            m20 * f0 + m21 * f1 + m22 * f2 + m23 * f3 + m24 * f4 + m25 * f5,
            m30 * f0 + m31 * f1 + m32 * f2 + m33 * f3 + m34 * f4 + m35 * f5,
            m40 * f0 + m41 * f1 + m42 * f2 + m43 * f3 + m44 * f4 + m45 * f5,
            m50 * f0 + m51 * f1 + m52 * f2 + m53 * f3 + m54 * f4 + m55 * f5,
        ]

    return f


def _is_symmetric_vehicle(vp: VehicleParams) -> bool:
    """True when r_g lies on the body z axis (x_g = y_g = 0), as for the BlueROV2 sets.

    Then M couples only surge-pitch and sway-roll (through m z_g), so M^-1 has the same
    sparsity and many Coriolis terms vanish: the specialised derivative below skips them.
    """
    return vp.r_g_m[0] == 0.0 and vp.r_g_m[1] == 0.0


def _make_derivative_symmetric(vp: VehicleParams, buoyancy_n: float, minv: np.ndarray):
    """As :func:`_make_derivative` for x_g = y_g = 0 (about 30 % fewer operations)."""
    m = vp.mass
    W = vp.weight_n
    B0 = buoyancy_n
    hgt = vp.height_m
    zg = vp.r_g_m[2]
    xb, yb, zb = vp.r_b_m
    ix, iy, iz = vp.inertia_kg_m2
    mzg = m * zg
    # added-mass momenta in C_A(nu_r) nu_r, scaled by added_mass_coriolis_scale
    s0, s1, s2, s3, s4, s5 = (-x * vp.added_mass_coriolis_scale for x in vp.added_mass)
    l0, l1, l2, l3, l4, l5 = (-x for x in vp.linear_damping)
    q0, q1, q2, q3, q4, q5 = (-x for x in vp.quadratic_damping)
    mi = minv
    # the only non-zero entries of M^-1 for this structure (checked in the tests)
    m00, m04, m40, m44 = mi[0, 0], mi[0, 4], mi[4, 0], mi[4, 4]
    m11, m13, m31, m33 = mi[1, 1], mi[1, 3], mi[3, 1], mi[3, 3]
    m22, m55 = mi[2, 2], mi[5, 5]
    m00, m04, m40, m44, m11, m13, m31, m33, m22, m55 = (
        float(v) for v in (m00, m04, m40, m44, m11, m13, m31, m33, m22, m55)
    )
    cos, sin, fabs = math.cos, math.sin, abs

    def f(x, tau, vc):
        _, _, z, phi, theta, psi, u, v, w, p, q, r = x
        cf, sf = cos(phi), sin(phi)
        ct, st = cos(theta), sin(theta)
        cp, sp = cos(psi), sin(psi)
        if fabs(ct) < _MIN_COS_THETA:
            ct = _MIN_COS_THETA if ct >= 0.0 else -_MIN_COS_THETA
        r00 = cp * ct
        r01 = -sp * cf + sf * st * cp
        r02 = sp * sf + st * cp * cf
        r10 = sp * ct
        r11 = cp * cf + sf * st * sp
        r12 = -cp * sf + st * sp * cf
        r21 = sf * ct
        r22 = cf * ct
        sqcr = sf * q + cf * r
        cx, cy, cz = vc
        if cx or cy or cz:
            ur = u - (r00 * cx + r10 * cy - st * cz)
            vr = v - (r01 * cx + r11 * cy + r21 * cz)
            wr = w - (r02 * cx + r12 * cy + r22 * cz)
        else:
            ur, vr, wr = u, v, w
        p1x = m * u + mzg * q
        p1y = m * v - mzg * p
        p1z = m * w
        p2x = ix * p - mzg * v
        p2y = iy * q + mzg * u
        p2z = iz * r
        pax, pay, paz = s0 * ur, s1 * vr, s2 * wr
        pbx, pby, pbz = s3 * p, s4 * q, s5 * r
        B = B0 if z >= 0.0 else B0 * max(0.0, 1.0 + z / hgt)
        wb = W - B
        xw = -xb * B
        yw = -yb * B
        zw = zg * W - zb * B
        ctcf = r22
        ctsf = r21
        t0, t1, t2, t3, t4, t5 = tau
        f0 = (t0 - (q * (p1z + paz) - r * (p1y + pay)) - (l0 + q0 * fabs(ur)) * ur - wb * st)
        f1 = (t1 - (r * (p1x + pax) - p * (p1z + paz)) - (l1 + q1 * fabs(vr)) * vr + wb * ctsf)
        f2 = (t2 - (p * (p1y + pay) - q * (p1x + pax)) - (l2 + q2 * fabs(wr)) * wr + wb * ctcf)
        f3 = (t3 - (v * p1z - w * p1y + q * p2z - r * p2y + vr * paz - wr * pay + q * pbz - r * pby)
              - (l3 + q3 * fabs(p)) * p + yw * ctcf - zw * ctsf)
        f4 = (t4 - (w * p1x - u * p1z + r * p2x - p * p2z + wr * pax - ur * paz + r * pbx - p * pbz)
              - (l4 + q4 * fabs(q)) * q - zw * st - xw * ctcf)
        f5 = (t5 - (u * p1y - v * p1x + p * p2y - q * p2x + ur * pay - vr * pax + p * pby - q * pbx)
              - (l5 + q5 * fabs(r)) * r + xw * ctsf + yw * st)
        return [
            r00 * u + r01 * v + r02 * w,
            r10 * u + r11 * v + r12 * w,
            -st * u + r21 * v + r22 * w,
            p + sqcr * st / ct,
            cf * q - sf * r,
            sqcr / ct,
            m00 * f0 + m04 * f4,
            m11 * f1 + m13 * f3,
            m22 * f2,
            m31 * f1 + m33 * f3,
            m40 * f0 + m44 * f4,
            m55 * f5,
        ]

    return f
