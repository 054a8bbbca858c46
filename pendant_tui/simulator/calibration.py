"""Calibration math: a tool (TCP and orientation) from seven flange poses, a user frame from three
points. Plain Python, no simulator state: the handlers in vars.py feed it recorded poses.

Tool, seven points (0x3802 records the robot's joints as point 0..6):
  0-4  the tool tip on one fixed spot, in different orientations (4: the orientation the tool frame
       should have). The TCP offset ``t`` (flange frame) is the least-squares solution of
       ``R_i t + p_i = c`` for the five flange poses ``(R_i, p_i)`` and the unknown spot ``c``;
       the residual (each pose's tip distance from ``c``) is reported.
  5    from 4, moved straight (same orientation) along the wanted tool +X;
  6    from 4, moved straight along the wanted tool +Z.
User frame, three points (TCP positions in the base frame): the origin O, a point X on the +X
axis, a point Y in the XY plane on the +Y side.

Refusals raise :class:`CalibrationError` with the operator's text (English and Chinese) naming the
cause: poses that do not fix the TCP (all rotations about one axis, or too little rotation), a
point that does not touch the common spot, points too close together, collinear user-frame points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .kinematics import Mat, mat_to_pose

TOOL_POINTS = 7
SPOT_POINTS = 5  #: points 0-4 touch the spot
#: below this smallest eigenvalue of sum (R_i - R_mean)^T (R_i - R_mean) the TCP is not fixed
#: along one direction (~ a few degrees of tilt about a second axis across the five poses)
MIN_ROTATION_SPREAD = 0.02
#: a pose whose tip is farther than this from the common spot does not touch it (mm)
MAX_SPOT_ERROR = 5.0
#: points 5 and 6 must move at least this far from point 4, O-X and Y off the X axis as well (mm)
MIN_DISTANCE = 10.0
#: points 5 and 6 must keep point 4's orientation within this (deg)
MAX_ORIENTATION_CHANGE = 2.0


class CalibrationError(Exception):
    def __init__(self, en: str, zh: str):
        super().__init__(en)
        self.en = en
        self.zh = zh


@dataclass
class ToolResult:
    pose: list[float]  #: [x, y, z, A, B, C] of the tool in the flange frame
    rms: float  #: RMS distance of the five spot poses' tips from their common spot (mm)
    max_error: float  #: the largest of those distances (mm)
    worst: int  #: the point with the largest distance
    spot: list[float]  #: the common spot in the base frame (mm)


@dataclass
class UserResult:
    pose: list[float]  #: the user frame in the base frame [x, y, z, A, B, C]
    xy_angle: float  #: the angle between O->X and O->Y (deg; 90 when Y was taught square)


# --- small vector helpers -------------------------------------------------------------------------------------


def _sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def _dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _norm(a) -> float:
    return math.sqrt(_dot(a, a))


def _unit(a):
    n = _norm(a)
    return [x / n for x in a]


def _rot(m: Mat) -> list[list[float]]:
    return [row[:3] for row in m[:3]]


def _pos(m: Mat) -> list[float]:
    return [m[i][3] for i in range(3)]


def _apply(r, v):
    return [sum(r[i][k] * v[k] for k in range(3)) for i in range(3)]


def _angle_between(r1, r2) -> float:
    """Rotation angle (deg) from r1 to r2."""
    tr = sum(r1[k][i] * r2[k][i] for i in range(3) for k in range(3))  # trace(r1^T r2)
    return math.degrees(math.acos(max(-1.0, min(1.0, (tr - 1.0) / 2.0))))


def sym_eigen(a: list[list[float]]) -> tuple[list[float], list[list[float]]]:
    """Eigenvalues (ascending) and unit eigenvectors of a symmetric 3x3 matrix (Jacobi rotations)."""
    m = [row[:] for row in a]
    v = [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]
    for _ in range(50):
        off = max(abs(m[0][1]), abs(m[0][2]), abs(m[1][2]))
        if off < 1e-15:
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            if abs(m[p][q]) < 1e-18:
                continue
            theta = (m[q][q] - m[p][p]) / (2 * m[p][q])
            t = (1.0 if theta >= 0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1))
            c = 1 / math.sqrt(t * t + 1)
            s = t * c
            for k in range(3):  # m = J^T m J
                mkp, mkq = m[k][p], m[k][q]
                m[k][p], m[k][q] = c * mkp - s * mkq, s * mkp + c * mkq
            for k in range(3):
                mpk, mqk = m[p][k], m[q][k]
                m[p][k], m[q][k] = c * mpk - s * mqk, s * mpk + c * mqk
            for k in range(3):
                vkp, vkq = v[k][p], v[k][q]
                v[k][p], v[k][q] = c * vkp - s * vkq, s * vkp + c * vkq
    order = sorted(range(3), key=lambda i: m[i][i])
    return [m[i][i] for i in order], [[v[k][i] for k in range(3)] for i in order]


# --- tool ----------------------------------------------------------------------------------------------------


def tcp_fit(flanges: list[Mat]) -> tuple[list[float], list[float], list[float]]:
    """Least-squares tip offset ``t`` (flange frame) and spot ``c`` (base) with ``R_i t + p_i = c``;
    returns (t, c, per-pose distances of the tip from c). Raises CalibrationError when the poses do
    not fix ``t`` (their rotations all share one axis, or barely differ)."""
    n = len(flanges)
    rs = [_rot(f) for f in flanges]
    ps = [_pos(f) for f in flanges]
    r_mean = [[sum(r[i][j] for r in rs) / n for j in range(3)] for i in range(3)]
    p_mean = [sum(p[i] for p in ps) / n for i in range(3)]
    # eliminate c: (R_i - R_mean) t = -(p_i - p_mean); normal equations N t = g
    nmat = [[0.0] * 3 for _ in range(3)]
    g = [0.0] * 3
    for r, p in zip(rs, ps):
        a = [[r[i][j] - r_mean[i][j] for j in range(3)] for i in range(3)]
        b = [p_mean[i] - p[i] for i in range(3)]
        for i in range(3):
            for j in range(3):
                nmat[i][j] += sum(a[k][i] * a[k][j] for k in range(3))
            g[i] += sum(a[k][i] * b[k] for k in range(3))
    vals, vecs = sym_eigen(nmat)
    if vals[2] < MIN_ROTATION_SPREAD:
        raise CalibrationError(
            "points 0-4 have (nearly) the same orientation, so they cannot fix the tool tip: "
            "record them with the tool tilted in clearly different directions",
            "点0-4的姿态（几乎）相同，无法确定工具末端：请以明显不同的倾斜方向记录",
        )
    if vals[0] < MIN_ROTATION_SPREAD:
        d = vecs[0]
        axis = "[" + ", ".join(f"{x:.2f}" for x in d) + "]"
        raise CalibrationError(
            f"points 0-4 only rotate about one axis (direction {axis} in the flange frame), so the tool "
            "length along it is not fixed: tilt the tool about a second axis for some of the points",
            f"点0-4只绕一个轴（法兰坐标方向{axis}）旋转，沿该轴的工具长度无法确定：请让部分点绕第二个轴倾斜",
        )
    t = [0.0] * 3
    for lam, v in zip(vals, vecs):
        k = _dot(v, g) / lam
        t = [t[i] + k * v[i] for i in range(3)]
    tips = [[_apply(r, t)[i] + p[i] for i in range(3)] for r, p in zip(rs, ps)]
    c = [sum(tip[i] for tip in tips) / n for i in range(3)]
    return t, c, [_norm(_sub(tip, c)) for tip in tips]


def tool_from_poses(flanges: list[Mat]) -> ToolResult:
    """The tool from the seven flange poses (points 0..6, see the module docstring)."""
    if len(flanges) != TOOL_POINTS:
        raise CalibrationError(f"need {TOOL_POINTS} points, got {len(flanges)}", f"需要{TOOL_POINTS}个点，收到{len(flanges)}个")
    t, spot, dists = tcp_fit(flanges[:SPOT_POINTS])
    worst = max(range(SPOT_POINTS), key=lambda i: dists[i])
    rms = math.sqrt(sum(d * d for d in dists) / SPOT_POINTS)
    if dists[worst] > MAX_SPOT_ERROR:
        raise CalibrationError(
            f"point {worst} is {dists[worst]:.1f} mm from the spot the other points share (more than "
            f"{MAX_SPOT_ERROR:g} mm): points 0-4 must all touch the same spot; record point {worst} again",
            f"点{worst}距离其它点的公共位置{dists[worst]:.1f}mm（超过{MAX_SPOT_ERROR:g}mm）：点0-4必须接触同一点，请重新记录点{worst}",
        )
    r4 = _rot(flanges[4])
    tips = {}
    for i in (4, 5, 6):
        r = _rot(flanges[i])
        tips[i] = [_apply(r, t)[k] + _pos(flanges[i])[k] for k in range(3)]
    for i, axis in ((5, "X"), (6, "Z")):
        turned = _angle_between(r4, _rot(flanges[i]))
        if turned > MAX_ORIENTATION_CHANGE:
            raise CalibrationError(
                f"point {i} is rotated {turned:.1f} deg against point 4: move straight along the tool's +{axis} "
                "without turning the tool",
                f"点{i}相对点4旋转了{turned:.1f}度：请沿工具+{axis}方向直线移动，不要转动工具",
            )
        dist = _norm(_sub(tips[i], tips[4]))
        if dist < MIN_DISTANCE:
            raise CalibrationError(
                f"point {i} is only {dist:.1f} mm from point 4: move at least {MIN_DISTANCE:g} mm along the tool's +{axis}",
                f"点{i}距离点4只有{dist:.1f}mm：请沿工具+{axis}方向至少移动{MIN_DISTANCE:g}mm",
            )
    x = _unit(_sub(tips[5], tips[4]))
    z = _unit(_sub(tips[6], tips[4]))
    between = math.degrees(math.acos(max(-1.0, min(1.0, _dot(x, z)))))
    if not 45.0 <= between <= 135.0:
        raise CalibrationError(
            f"the directions to points 5 (+X) and 6 (+Z) are {between:.0f} deg apart: they must be roughly square",
            f"点5（+X）与点6（+Z）的方向夹角为{between:.0f}度：两方向必须大致垂直",
        )
    y = _unit(_cross(z, x))
    x = _cross(y, z)
    cols = [x, y, z]
    # tool rotation in the flange frame: R4^T [x y z]
    rt = [[sum(r4[k][i] * cols[j][k] for k in range(3)) for j in range(3)] for i in range(3)]
    pose = mat_to_pose([rt[0] + [t[0]], rt[1] + [t[1]], rt[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]])
    return ToolResult(pose=pose, rms=rms, max_error=dists[worst], worst=worst, spot=spot)


# --- user frame ----------------------------------------------------------------------------------------------


def user_frame_from_points(o: list[float], x: list[float], y: list[float]) -> UserResult:
    """The user frame from its origin O, a point X on +X and a point Y on the +Y side (base frame, mm)."""
    o, x, y = ([float(v) for v in p[:3]] for p in (o, x, y))
    ox = _sub(x, o)
    oy = _sub(y, o)
    d_ox = _norm(ox)
    if d_ox < MIN_DISTANCE:
        raise CalibrationError(
            f"the X point is only {d_ox:.1f} mm from the origin: move at least {MIN_DISTANCE:g} mm along the wanted +X",
            f"X点距离原点只有{d_ox:.1f}mm：请沿+X方向至少移动{MIN_DISTANCE:g}mm",
        )
    xhat = [v / d_ox for v in ox]
    off_axis = _norm(_cross(xhat, oy))  # Y's distance from the O-X line
    if off_axis < MIN_DISTANCE:
        raise CalibrationError(
            f"O, X and Y are (nearly) on one line: Y is {off_axis:.1f} mm from the O-X line (at least "
            f"{MIN_DISTANCE:g} mm needed); record Y to the side of the X axis",
            f"O、X、Y三点（几乎）共线：Y点距离O-X直线{off_axis:.1f}mm（至少需要{MIN_DISTANCE:g}mm）；请在X轴一侧记录Y点",
        )
    zhat = _unit(_cross(xhat, oy))
    yhat = _cross(zhat, xhat)
    pose = mat_to_pose([[xhat[i], yhat[i], zhat[i], o[i]] for i in range(3)] + [[0.0, 0.0, 0.0, 1.0]])
    angle = math.degrees(math.acos(max(-1.0, min(1.0, _dot(ox, oy) / (d_ox * _norm(oy))))))
    return UserResult(pose=pose, xy_angle=angle)
