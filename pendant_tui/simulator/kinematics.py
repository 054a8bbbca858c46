"""Robot kinematics in plain Python: DH forward kinematics and numeric-Jacobian inverse kinematics.

Conventions (documented in docs/INTERFACES.md):
- Joint values in degrees (mm for a prismatic axis), Cartesian poses ``[x, y, z, A, B, C]`` in mm and
  degrees, with R = Rz(C) * Ry(B) * Rx(A) (fixed-axis X-Y-Z roll/pitch/yaw).
- A pose is the TCP of the given tool in the base frame; a user frame is a pose of the base frame.
- IK is damped least squares on a numeric Jacobian, seeded from the current joints, so it follows
  the branch the robot is on (what a jog needs) and never flips configuration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

Mat = list[list[float]]

DEG = math.pi / 180.0


# --- small 4x4 / 3x3 helpers ---------------------------------------------------------------------------


def mat_mul(a: Mat, b: Mat) -> Mat:
    return [
        [a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] + a[i][3] * b[3][j] for j in range(4)]
        for i in range(4)
    ]


def identity() -> Mat:
    return [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]


def inverse(t: Mat) -> Mat:
    """Inverse of a rigid transform."""
    r = [[t[j][i] for j in range(3)] for i in range(3)]
    p = [-(r[i][0] * t[0][3] + r[i][1] * t[1][3] + r[i][2] * t[2][3]) for i in range(3)]
    return [r[0] + [p[0]], r[1] + [p[1]], r[2] + [p[2]], [0.0, 0.0, 0.0, 1.0]]


def rot_xyz(a: float, b: float, c: float) -> list[list[float]]:
    """Rz(c) * Ry(b) * Rx(a), angles in degrees."""
    ca, sa = math.cos(a * DEG), math.sin(a * DEG)
    cb, sb = math.cos(b * DEG), math.sin(b * DEG)
    cc, sc = math.cos(c * DEG), math.sin(c * DEG)
    return [
        [cc * cb, cc * sb * sa - sc * ca, cc * sb * ca + sc * sa],
        [sc * cb, sc * sb * sa + cc * ca, sc * sb * ca - cc * sa],
        [-sb, cb * sa, cb * ca],
    ]


def pose_to_mat(pose: list[float]) -> Mat:
    x, y, z, a, b, c = (list(pose) + [0.0] * 6)[:6]
    r = rot_xyz(a, b, c)
    return [r[0] + [x], r[1] + [y], r[2] + [z], [0.0, 0.0, 0.0, 1.0]]


def mat_to_pose(t: Mat) -> list[float]:
    r20 = max(-1.0, min(1.0, t[2][0]))
    b = math.asin(-r20)
    if abs(r20) < 0.999999:
        a = math.atan2(t[2][1], t[2][2])
        c = math.atan2(t[1][0], t[0][0])
    else:  # gimbal lock: put all of the rotation into C
        a = 0.0
        c = math.atan2(-t[0][1], t[1][1])
    return [t[0][3], t[1][3], t[2][3], a / DEG, b / DEG, c / DEG]


def rot_axis(axis: list[float], angle_deg: float) -> Mat:
    """Rotation about a unit axis through the origin (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle_deg * DEG), math.sin(angle_deg * DEG)
    v = 1 - c
    return [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s, 0.0],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s, 0.0],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]


def rotvec_between(r1: Mat, r2: Mat) -> list[float]:
    """Rotation vector (radians, base frame) taking orientation r1 to r2."""
    # R = R2 * R1^T
    r = [[sum(r2[i][k] * r1[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
    cos_t = max(-1.0, min(1.0, (r[0][0] + r[1][1] + r[2][2] - 1) / 2))
    theta = math.acos(cos_t)
    if theta < 1e-9:
        return [0.0, 0.0, 0.0]
    if math.pi - theta < 1e-6:
        # 180 degrees: axis from the diagonal
        ax = [math.sqrt(max(0.0, (r[i][i] + 1) / 2)) for i in range(3)]
        if ax[0] > 1e-6:
            ax[1] = math.copysign(ax[1], r[0][1])
            ax[2] = math.copysign(ax[2], r[0][2])
        elif ax[1] > 1e-6:
            ax[2] = math.copysign(ax[2], r[1][2])
        return [a * theta for a in ax]
    k = theta / (2 * math.sin(theta))
    return [(r[2][1] - r[1][2]) * k, (r[0][2] - r[2][0]) * k, (r[1][0] - r[0][1]) * k]


def solve(a: list[list[float]], b: list[float]) -> list[float] | None:
    """Gaussian elimination with partial pivoting; None when singular."""
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        if abs(m[piv][col]) < 1e-12:
            return None
        m[col], m[piv] = m[piv], m[col]
        inv = 1.0 / m[col][col]
        for r in range(col + 1, n):
            f = m[r][col] * inv
            if f:
                row_r, row_c = m[r], m[col]
                for c in range(col, n + 1):
                    row_r[c] -= f * row_c[c]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        s = m[r][n] - sum(m[r][c] * x[c] for c in range(r + 1, n))
        x[r] = s / m[r][r]
    return x


# --- robot models ---------------------------------------------------------------------------------------


@dataclass
class DHLink:
    a: float = 0.0
    alpha: float = 0.0  # degrees
    d: float = 0.0
    theta: float = 0.0  # offset, degrees
    prismatic: bool = False
    #: for a prismatic axis: +1 moves along the link's z, -1 against it
    direction: float = 1.0

    @property
    def ca(self) -> float:
        return math.cos(self.alpha * DEG)

    @property
    def sa(self) -> float:
        return math.sin(self.alpha * DEG)


class IKError(Exception):
    """No joint solution near the seed (out of reach, singular, or beyond the joint limits)."""


@dataclass
class Kinematics:
    """A serial arm described by DH links, with joint limits used by IK."""

    robot_type: str
    links: list[DHLink]
    #: Cartesian degrees of freedom IK controls: 6 for an arm, 4 (x y z C) for a SCARA.
    cart_dof: int = 6
    upside_down: bool = False
    limits: list[tuple[float, float]] = field(default_factory=list)

    @property
    def axes(self) -> int:
        return len(self.links)

    # FK ------------------------------------------------------------------------------------------------
    def _chain(self, joints: list[float], tool: list[float] | None, want_axes: bool = False):
        """Forward pass: (TCP transform, [(z axis, origin) of each joint] if ``want_axes``)."""
        if self.upside_down:
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0
        else:
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
        px = py = pz = 0.0
        axes = [] if want_axes else None
        cos, sin = math.cos, math.sin
        for link, q in zip(self.links, joints):
            if want_axes:
                axes.append(((r02, r12, r22), (px, py, pz)))
            if link.prismatic:
                theta, d = link.theta * DEG, link.d + link.direction * q
            else:
                theta, d = (link.theta + q) * DEG, link.d
            ct, st = cos(theta), sin(theta)
            ca, sa = link.ca, link.sa
            a = link.a
            # frame i = frame i-1 * Rz(theta) Tz(d) Tx(a) Rx(alpha)
            lx, ly, lz = a * ct, a * st, d
            px, py, pz = (px + r00 * lx + r01 * ly + r02 * lz, py + r10 * lx + r11 * ly + r12 * lz,
                          pz + r20 * lx + r21 * ly + r22 * lz)
            m00, m01, m02 = ct, -st * ca, st * sa
            m10, m11, m12 = st, ct * ca, -ct * sa
            r00, r01, r02 = r00 * m00 + r01 * m10, r00 * m01 + r01 * m11 + r02 * sa, r00 * m02 + r01 * m12 + r02 * ca
            r10, r11, r12 = r10 * m00 + r11 * m10, r10 * m01 + r11 * m11 + r12 * sa, r10 * m02 + r11 * m12 + r12 * ca
            r20, r21, r22 = r20 * m00 + r21 * m10, r20 * m01 + r21 * m11 + r22 * sa, r20 * m02 + r21 * m12 + r22 * ca
        t = [[r00, r01, r02, px], [r10, r11, r12, py], [r20, r21, r22, pz], [0.0, 0.0, 0.0, 1.0]]
        if tool and any(tool):
            t = mat_mul(t, pose_to_mat(tool))
        return t, axes

    def flange(self, joints: list[float]) -> Mat:
        return self._chain(joints, None)[0]

    def fk_mat(self, joints: list[float], tool: list[float] | None = None) -> Mat:
        return self._chain(joints, tool)[0]

    def fk(self, joints: list[float], tool: list[float] | None = None) -> list[float]:
        """TCP pose ``[x, y, z, A, B, C]`` in the base frame."""
        return mat_to_pose(self.fk_mat(joints, tool))

    # IK ------------------------------------------------------------------------------------------------
    def _error(self, target: Mat, current: Mat) -> list[float]:
        dp = [target[i][3] - current[i][3] for i in range(3)]
        dr = rotvec_between(current, target)
        if self.cart_dof == 4:
            return dp + [dr[2]]
        return dp + dr

    def ik_mat(
        self,
        target: Mat,
        seed: list[float],
        tool: list[float] | None = None,
        *,
        max_iter: int = 60,
        tol_mm: float = 1e-4,
        tol_rad: float = 1e-6,
        check_limits: bool = True,
    ) -> list[float]:
        n = self.axes
        q = list(seed[:n]) + [0.0] * max(0, n - len(seed))
        # rotation errors weighted so 1 rad ~ 100 mm: keeps the damped step well conditioned
        w_rot = 100.0
        lam = 0.1
        err_norm = None
        for _ in range(max_iter):
            cur, axes = self._chain(q, tool, want_axes=True)
            e = self._error(target, cur)
            pos_err = math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2)
            rot_err = math.sqrt(sum(x * x for x in e[3:]))
            if pos_err < tol_mm and rot_err < tol_rad:
                break
            ew = e[:3] + [x * w_rot for x in e[3:]]
            pe = (cur[0][3], cur[1][3], cur[2][3])
            # geometric Jacobian per degree (per mm for a prismatic axis)
            cols = []
            for (z, o), link in zip(axes, self.links):
                if link.prismatic:
                    lin = [x * link.direction for x in z]
                    ang = [0.0, 0.0, 0.0]
                else:
                    rx, ry, rz = pe[0] - o[0], pe[1] - o[1], pe[2] - o[2]
                    lin = [(z[1] * rz - z[2] * ry) * DEG, (z[2] * rx - z[0] * rz) * DEG, (z[0] * ry - z[1] * rx) * DEG]
                    ang = [z[0] * DEG * w_rot, z[1] * DEG * w_rot, z[2] * DEG * w_rot]
                cols.append(lin + ([ang[2]] if self.cart_dof == 4 else ang))
            m = len(ew)
            # (J^T J + lam^2 I) dq = J^T e
            jtj = [[sum(cols[i][k] * cols[j][k] for k in range(m)) for j in range(n)] for i in range(n)]
            for i in range(n):
                jtj[i][i] += lam * lam
            jte = [sum(cols[i][k] * ew[k] for k in range(m)) for i in range(n)]
            dq = solve(jtj, jte)
            if dq is None:
                raise IKError("singular position")
            # cap the step: big jumps mean a branch change, which a small-step solver must not take
            biggest = max(abs(x) for x in dq)
            if biggest > 20.0:
                dq = [x * 20.0 / biggest for x in dq]
            q = [a + b for a, b in zip(q, dq)]
            norm = pos_err + rot_err * w_rot
            if err_norm is not None and norm > err_norm * 0.999 and norm > 1.0:
                lam = min(lam * 2, 50.0)
            else:
                lam = max(lam * 0.5, 1e-3)
            err_norm = norm
        else:
            cur = self.fk_mat(q, tool)
            e = self._error(target, cur)
            if math.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2) > 0.01 or math.sqrt(sum(x * x for x in e[3:])) > 1e-4:
                raise IKError("target out of reach")
        if check_limits and self.limits:
            for i, (lo, hi) in enumerate(self.limits[:n]):
                if q[i] < lo - 1e-6 or q[i] > hi + 1e-6:
                    raise IKError(f"axis {i + 1} would be at {q[i]:.3f}, beyond its limit [{lo:g}, {hi:g}]")
        return q

    def ik(self, pose: list[float], seed: list[float], tool: list[float] | None = None, **kw) -> list[float]:
        """Joints reaching TCP ``pose`` (base frame), solved from ``seed``. Raises IKError."""
        if self.cart_dof == 4:
            # A SCARA cannot tilt: keep only the yaw
            pose = list(pose[:3]) + [0.0, 0.0, pose[5] if len(pose) > 5 else 0.0]
        return self.ik_mat(pose_to_mat(pose), seed, tool, **kw)


# --- defaults --------------------------------------------------------------------------------------------

#: The spec's DH example (0x3A01): axis1 a=50 d=321.5, axis2 a=270, axis3 a=70, axis4 d=299,
#: axis5 theta=90, axis6 d=78.5.
DEFAULT_DH_6S = {
    "axis1": {"a": 50.0, "d": 321.5},
    "axis2": {"a": 270.0},
    "axis3": {"a": 70.0},
    "axis4": {"d": 299.0},
    "axis5": {"theta": 90.0},
    "axis6": {"d": 78.5},
}
DEFAULT_DH_SCARA = {
    "axis1": {"a": 250.0, "d": 321.5},
    "axis2": {"a": 200.0},
    "axis3": {"d": 0.0},
    "axis4": {"d": 0.0},
}


def _num(d: dict, key: str, default: float = 0.0) -> float:
    try:
        return float(d.get(key, default))
    except (TypeError, ValueError):
        return default


def build_kinematics(robot_type: str, dh: dict | None = None, upside_down: bool = False) -> Kinematics:
    """Kinematics for a robot type from the 0x3A01 ``Link`` dict (axisN -> {a, d, theta})."""
    if robot_type == "R_SCARA":
        p = {k: dict(v) for k, v in DEFAULT_DH_SCARA.items()}
    else:
        p = {k: dict(v) for k, v in DEFAULT_DH_6S.items()}
    for k, v in (dh or {}).items():
        if isinstance(v, dict) and k in p:
            p[k].update(v)
    if robot_type == "R_SCARA":
        links = [
            DHLink(a=_num(p["axis1"], "a"), d=_num(p["axis1"], "d"), theta=_num(p["axis1"], "theta")),
            DHLink(a=_num(p["axis2"], "a"), theta=_num(p["axis2"], "theta")),
            # J3 is the quill: prismatic, a positive value moves the tool down
            DHLink(d=_num(p["axis3"], "d"), prismatic=True, direction=-1.0),
            DHLink(d=_num(p["axis4"], "d"), theta=_num(p["axis4"], "theta")),
        ]
        return Kinematics(robot_type, links, cart_dof=4, upside_down=upside_down)
    a1, d1 = _num(p["axis1"], "a"), _num(p["axis1"], "d")
    a2, a3 = _num(p["axis2"], "a"), _num(p["axis3"], "a")
    d4, d6 = _num(p["axis4"], "d"), _num(p["axis6"], "d")
    links = [
        DHLink(a=a1, alpha=-90.0, d=d1, theta=_num(p["axis1"], "theta")),
        # offset -90: with all joints at 0 the upper arm stands vertical
        DHLink(a=a2, theta=-90.0 + _num(p["axis2"], "theta")),
        DHLink(a=a3, alpha=-90.0, theta=_num(p["axis3"], "theta")),
        DHLink(alpha=90.0, d=d4, theta=_num(p["axis4"], "theta")),
        # the spec's axis5 theta=90: with J5 at 0 the wrist is bent and the flange points down,
        # away from the wrist singularity
        DHLink(alpha=-90.0, theta=_num(p["axis5"], "theta")),
        DHLink(d=d6, theta=_num(p["axis6"], "theta")),
    ]
    return Kinematics(robot_type, links, cart_dof=6, upside_down=upside_down)
