"""Small-array helpers shared by the groups: component access, the series that keep exp and
log smooth through zero angles (complex-safe, for complex-step derivatives), and unit
quaternions in closed form (scalar first)."""

from __future__ import annotations

import numpy as np

SMALL_ANGLE = 1e-4  # rad: below this the exp/log coefficients use Taylor series


def parts(a):
    """The last-axis components of ``a`` (indexing: np.moveaxis is slow on small arrays)."""
    a = np.asarray(a)
    return tuple(a[..., i] for i in range(a.shape[-1]))


def pack(*components):
    """Stack same-shape components along a new last axis (np.stack is slow on small arrays)."""
    out = np.empty(np.shape(components[0]) + (len(components),),
                   dtype=np.result_type(*components))
    for i, part in enumerate(components):
        out[..., i] = part
    return out


def wrap_angle(theta):
    """Map angles to [-pi, pi)."""
    return (np.asarray(theta) + np.pi) % (2.0 * np.pi) - np.pi


def sin_over(t):
    """sin(t)/t, smooth through 0 (works for complex t)."""
    t = np.asarray(t)
    small = np.abs(t) < SMALL_ANGLE
    safe = np.where(small, 1.0, t)
    return np.where(small, 1.0 - t * t / 6.0 + t**4 / 120.0, np.sin(safe) / safe)


def one_minus_cos_over2(t):
    """(1 - cos t)/t^2, smooth through 0 (works for complex t)."""
    t = np.asarray(t)
    small = np.abs(t) < SMALL_ANGLE
    safe = np.where(small, 1.0, t)
    half = np.sin(0.5 * safe) / safe  # 2 sin^2(t/2) / t^2 keeps precision near the threshold
    return np.where(small, 0.5 - t * t / 24.0 + t**4 / 720.0, 2.0 * half * half)


def t_minus_sin_over3(t):
    """(t - sin t)/t^3, smooth through 0 (works for complex t)."""
    t = np.asarray(t)
    small = np.abs(t) < 1e-2
    safe = np.where(small, 1.0, t)
    series = 1.0 / 6.0 - t * t / 120.0 + t**4 / 5040.0
    return np.where(small, series, (safe - np.sin(safe)) / safe**3)


def cross(a, b):
    """Cross product over the last axis (np.cross is slow on small arrays)."""
    a0, a1, a2 = parts(a)
    b0, b1, b2 = parts(b)
    return pack(a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


def hat3(w):
    """Skew matrices (..., 3, 3) of vectors (..., 3)."""
    w = np.asarray(w)
    m = np.zeros(w.shape[:-1] + (3, 3), dtype=w.dtype)
    m[..., 0, 1], m[..., 0, 2], m[..., 1, 2] = -w[..., 2], w[..., 1], -w[..., 0]
    m[..., 1, 0], m[..., 2, 0], m[..., 2, 1] = w[..., 2], -w[..., 1], w[..., 0]
    return m


def vee3(m):
    return pack(m[..., 2, 1], m[..., 0, 2], m[..., 1, 0])


def rodrigues(w):
    """(exp(hat w), and the coefficients (a, b, c) of its series) for rotation vectors."""
    theta = np.sqrt(np.sum(w * w, axis=-1))  # complex-safe norm
    a = sin_over(theta)[..., None, None]
    b = one_minus_cos_over2(theta)[..., None, None]
    c = t_minus_sin_over3(theta)[..., None, None]
    k = hat3(w)
    k2 = k @ k
    return np.eye(3) + a * k + b * k2, k, k2, (a, b, c)


def rotation_from_quaternion(q):
    """Rotation matrices (..., 3, 3) of quaternions (..., 4) (w, x, y, z), normalised first."""
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:  # one quaternion (OMPL's states): plain floats cost less than arrays
        return np.array(_rotation_floats(*q.tolist()))
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = parts(q)
    out = np.empty(q.shape[:-1] + (3, 3))
    out[..., 0, 0] = 1 - 2 * (y * y + z * z)
    out[..., 0, 1] = 2 * (x * y - w * z)
    out[..., 0, 2] = 2 * (x * z + w * y)
    out[..., 1, 0] = 2 * (x * y + w * z)
    out[..., 1, 1] = 1 - 2 * (x * x + z * z)
    out[..., 1, 2] = 2 * (y * z - w * x)
    out[..., 2, 0] = 2 * (x * z - w * y)
    out[..., 2, 1] = 2 * (y * z + w * x)
    out[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return out


def _rotation_floats(w, x, y, z):
    import math

    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]


def quaternion_from_rotation(r):
    """Unit quaternions (..., 4) (w, x, y, z) with w >= 0 of rotation matrices, by
    Shepperd's method (the largest of the four squared components picks the formula)."""
    r = np.real(np.asarray(r, dtype=float))
    m00, m11, m22 = r[..., 0, 0], r[..., 1, 1], r[..., 2, 2]
    squares = np.stack([1 + m00 + m11 + m22, 1 + m00 - m11 - m22, 1 - m00 + m11 - m22,
                        1 - m00 - m11 + m22], -1)
    pick = np.argmax(squares, axis=-1)
    s = 2.0 * np.sqrt(np.maximum(np.take_along_axis(squares, pick[..., None], -1)[..., 0],
                                 1e-300))
    d21, d02, d10 = r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], \
        r[..., 1, 0] - r[..., 0, 1]
    s01, s02, s12 = r[..., 0, 1] + r[..., 1, 0], r[..., 0, 2] + r[..., 2, 0], \
        r[..., 1, 2] + r[..., 2, 1]
    candidates = np.stack([
        np.stack([0.25 * s, d21 / s, d02 / s, d10 / s], -1),
        np.stack([d21 / s, 0.25 * s, s01 / s, s02 / s], -1),
        np.stack([d02 / s, s01 / s, 0.25 * s, s12 / s], -1),
        np.stack([d10 / s, s02 / s, s12 / s, 0.25 * s], -1)], -2)
    q = np.take_along_axis(candidates, pick[..., None, None], -2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def rotvec_from_rotation(r):
    """Rotation vectors (..., 3) of rotation matrices, through the unit quaternion: robust
    at every angle, pi included."""
    q = quaternion_from_rotation(r)
    vec = q[..., 1:]
    s = np.linalg.norm(vec, axis=-1)
    w = q[..., 0]
    small = s < 1e-8
    safe = np.where(small, 1.0, s)
    scale = np.where(small, 2.0 / np.maximum(w, 1e-300) * (1 - s * s / (3 * w * w + 1e-300)),
                     2.0 * np.arctan2(s, w) / safe)
    return vec * scale[..., None]


def quaternion_angle(q, p):
    """Angle of the rotation between unit quaternions q and p (plain float tuples):
    2 atan2(|vec|, |scalar|) of conj(q) p, precise near 0 (arccos is not)."""
    import math

    qw, qx, qy, qz = q
    w, x, y, z = p
    scalar = qw * w + qx * x + qy * y + qz * z
    vx = qw * x - w * qx - (qy * z - qz * y)
    vy = qw * y - w * qy - (qz * x - qx * z)
    vz = qw * z - w * qz - (qx * y - qy * x)
    return 2.0 * math.atan2(math.sqrt(vx * vx + vy * vy + vz * vz), abs(scalar))


def quaternion_floats(r):
    """Unit quaternion (w, x, y, z) of one rotation matrix given as nested lists, by
    Shepperd's method in plain floats (a goal check per OMPL state must be cheap)."""
    import math

    trace = r[0][0] + r[1][1] + r[2][2]
    if trace > 0:
        s = 2.0 * math.sqrt(1.0 + trace)
        return (0.25 * s, (r[2][1] - r[1][2]) / s, (r[0][2] - r[2][0]) / s,
                (r[1][0] - r[0][1]) / s)
    if r[0][0] > r[1][1] and r[0][0] > r[2][2]:
        s = 2.0 * math.sqrt(1.0 + r[0][0] - r[1][1] - r[2][2])
        return ((r[2][1] - r[1][2]) / s, 0.25 * s, (r[0][1] + r[1][0]) / s,
                (r[0][2] + r[2][0]) / s)
    if r[1][1] > r[2][2]:
        s = 2.0 * math.sqrt(1.0 + r[1][1] - r[0][0] - r[2][2])
        return ((r[0][2] - r[2][0]) / s, (r[0][1] + r[1][0]) / s, 0.25 * s,
                (r[1][2] + r[2][1]) / s)
    s = 2.0 * math.sqrt(1.0 + r[2][2] - r[0][0] - r[1][1])
    return ((r[1][0] - r[0][1]) / s, (r[0][2] + r[2][0]) / s, (r[1][2] + r[2][1]) / s,
            0.25 * s)


def random_quaternions(rng, size=()):
    """Uniformly distributed unit quaternions (w >= 0)."""
    shape = (size,) if isinstance(size, (int, np.integer)) else tuple(size)
    q = rng.normal(size=shape + (4,))
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)


def so3_right_jacobian_inverse(phi):
    """J_r^-1(phi): d log(R exp(w)) / dw at w = 0 (closed form, in plain floats: one 3 x 3
    per Newton step, where NumPy's per-call overhead would be the cost)."""
    import math

    x, y, z = (float(v) for v in phi)
    theta = math.sqrt(x * x + y * y + z * z)
    if theta < 1e-6:
        coef = 1.0 / 12.0
    else:
        coef = 1.0 / theta**2 - (1.0 + math.cos(theta)) / (2.0 * theta * math.sin(theta))
    # I + K / 2 + coef K^2 with K = hat(phi), K^2 = phi phi^T - theta^2 I
    xx, yy, zz, xy, xz, yz = x * x, y * y, z * z, x * y, x * z, y * z
    return np.array([[1.0 - coef * (yy + zz), -0.5 * z + coef * xy, 0.5 * y + coef * xz],
                     [0.5 * z + coef * xy, 1.0 - coef * (xx + zz), -0.5 * x + coef * yz],
                     [-0.5 * y + coef * xz, 0.5 * x + coef * yz, 1.0 - coef * (xx + yy)]])


def so3_log(rotation):
    """Rotation vector of a single rotation matrix (closed form, robust near pi; plain
    floats but for the case near pi)."""
    import math

    r = np.real(rotation)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = r.tolist()
    cos = min(1.0, max(-1.0, (r00 + r11 + r22 - 1.0) / 2.0))
    ax, ay, az = r21 - r12, r02 - r20, r10 - r01
    sin = 0.5 * math.sqrt(ax * ax + ay * ay + az * az)
    theta = math.atan2(sin, cos)
    if theta < 1e-6:
        return np.array([0.5 * ax, 0.5 * ay, 0.5 * az])
    if cos > -0.99:
        scale = theta / (2.0 * sin)
        return np.array([ax * scale, ay * scale, az * scale])
    return rotvec_from_rotation(r)
