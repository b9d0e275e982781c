"""The phone's orientation: the vertical in its axes while it tilts or turns.

A phone on a weight stack need not keep one attitude: it rocks, slides or is
turned by a hand. The fixed-axis projection (the vertical taken once, as the
mean specific force at rest) then takes a tilt θ's g·(1 - cos θ) of gravity
for acceleration and reads the true one scaled by cos θ, plus the horizontal
one scaled by sin θ.

With a gyroscope (:func:`vertical_specific_force`) the angular rate is
integrated to the orientation, and gravity corrects its slow drift: over a
window of several seconds the mean specific force points up, because the mean
acceleration of a stack that keeps returning to where it started is zero.
This is a complementary filter (Mahony et al. 2008): the gyroscope is trusted
at high frequency, the direction of gravity at low frequency. Run offline and
without feedback, it is computed in closed form instead of sample by sample:

1. the gyroscope's rotation over each step of a grid at about
   :data:`ORIENTATION_RATE_HZ` is composed into the orientation G from the first
   sample by a blocked parallel-prefix product of quaternions (Blelloch 1990):
   vectorised, and exact up to rounding but for the first-order sum of the
   rotation vector within one grid step (the rate itself where it is lower);
2. the specific force is rotated by G; its zero-phase low-pass over the window
   is the direction u of up in G's frame, which gyro drift turns slowly (a
   zero-phase filter follows a steady drift without lag);
3. a constant gyroscope bias b turns u at the rate (G b) × u: its
   least-squares estimate is removed and G and u recomputed;
4. up in the phone's axes, s = Gᵀu, varies only as fast as the phone turns; it
   is interpolated to every sample, and the vertical specific force is s·f.
   A rotation about the vertical (heading, which gravity cannot see) changes
   nothing in it.

Without a gyroscope (:func:`tilt_without_gyro`) only the tilt is observable: the
direction of the low-passed specific force, which a fixed phone keeps along the
vertical whatever its vertical acceleration, and the direction at each rest.
:func:`magnitude_vertical_acceleration` is the rotation-invariant fallback
``|f| - g``. On the real squats with a Vicon reference (sensor turning 20-27 deg
a rep) neither replaces a gyroscope: integrated freely from each rep's start the
magnitude's median peak error is 4.7 % against the fixed axis's 19 % (gyro 4.0 %),
but its acceleration is further off (RMS 0.76 against 0.55 m/s², gyro 0.20:
horizontal sway and folds), and with both ends of each rep anchored its median
is 5.8 % against 7.8 % with a worst rep at 25 % against 10 % (gyro 0.5 %). So a
turned rep without a gyroscope is flagged, not silently re-integrated.

Libraries considered: ``imufusion`` (x-io Fusion, C; Madgwick 2010's revised
filter) and ``ahrs`` (pure Python) update one sample per Python call and offer
no batch call. imufusion 1.3.3 took 13-16 µs a sample here, 25 s for an hour at
500 Hz against a 3 s budget for the whole analysis (on the Vicon reference it is
as accurate as this module: median peak error 3.1-3.6 % against 4.0 %, free
integration); ``ahrs`` is slower still. ``scipy.spatial.transform.Rotation``
composes and applies arrays of rotations, but took several times as long as the
few numpy lines used here. So this module uses numpy and scipy's filters alone,
and adds no dependency.

References
----------
Mahony R, Hamel T, Pflimlin J-M (2008). Nonlinear complementary filters on the
special orthogonal group. IEEE Trans Automatic Control 53(5):1203-1218.
Madgwick SOH (2010). An efficient orientation filter for inertial and
inertial/magnetic sensor arrays. Report, University of Bristol.
Blelloch GE (1990). Prefix sums and their applications. Report CMU-CS-90-190.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import signal as sps

from engine import domain
from engine.filters import lowpass
from engine.rests import quiet_runs

__all__ = [
    "CORRECTION_WINDOW_S",
    "TILT_FLAG_DEG",
    "Tilt",
    "WorldVertical",
    "integrate_gyro",
    "magnitude_vertical_acceleration",
    "tilt_without_gyro",
    "vertical_specific_force",
]

#: Window [s] over which the mean specific force is taken as up (the gravity correction's
#: time constant; the low-pass cut-off is its inverse). It must span a few rep cycles
#: (2-5 s on a leg press) so that the horizontal acceleration averages out: its mean over
#: the window is the change of horizontal velocity over it, divided by the window. On the
#: reference squats 2-16 s change the peak velocities by under 0.2 %: the gyroscope's
#: drift there is slow, and the bias estimate removes most of a fast one.
CORRECTION_WINDOW_S = 8.0
#: Rate [Hz] of the grid on which the orientation is composed and filtered (the recording's
#: own rate where that is lower). Up in the phone's axes is interpolated linearly from it:
#: for a phone swinging 30 deg in 0.6 s the error is below 1e-3 rad.
ORIENTATION_RATE_HZ = 50.0
#: Order of the zero-phase Butterworth low-pass of the direction of up (doubled by filtfilt).
SLOW_FILTER_ORDER = 2
#: Singular values of the bias fit below this fraction of the largest are dropped: the
#: bias about the phone's vertical is unobservable while the phone keeps its tilt, and
#: harmless to the vertical.
BIAS_RCOND = 0.05

#: Low-pass cut-off [Hz] of the specific force whose direction shows a tilt without a
#: gyroscope. A fixed phone keeps it along the vertical whatever the vertical acceleration;
#: a stack on rails has no lasting horizontal acceleration; 2 Hz keeps a tilt that lasts a
#: rep (0.3-1.5 s) and drops vibration and impacts.
TILT_LOWPASS_HZ = 2.0
#: Rate [Hz] of the block means whose direction is filtered (the recording's own where lower).
TILT_RATE_HZ = 25.0
#: The direction is measured only where the specific force along the vertical exceeds this
#: fraction of g: near free fall (a stack thrown at lock-out) it is undefined, and an
#: accelerometer offset β tilts it by about |β|/(fraction·g).
TILT_MIN_SUPPORT = 0.5
#: Tilt [deg] beyond which a fixed-axis integration is no longer trusted: a tilt θ leaves
#: g·(1 - cos θ) of gravity in the vertical acceleration and takes cos θ off its scale;
#: at 5 deg that is 0.037 m/s² (0.04 m/s of drift over a one-second rep) and 0.4 %, and a
#: still phone's accelerometer offset keeps the measured angle within about 2 deg.
TILT_FLAG_DEG = 5.0
#: Shortest quiet run [s] whose mean direction counts as a rest's.
MIN_REST_S = 0.5
#: Gravity [m/s²] assumed by :func:`tilt_without_gyro` when no quiet sample shows it.
G_M_S2 = domain.GRAVITY_M_S2


@dataclass(frozen=True)
class WorldVertical:
    """The specific force along the world's vertical, and how the phone turned.

    Attributes
    ----------
    vertical_specific_force_m_s2 : numpy.ndarray, shape (N,)
        Specific force along up [m/s²] (the world frame's z component; the horizontal
        part's magnitude is ``sqrt(|f|² - f_z²)``; its heading is unobservable without a
        magnetometer and nothing here needs it).
    gravity_m_s2 : float
        Gravity as this accelerometer reads it [m/s²]: the median vertical specific force
        over the quiet samples given, else its mean over the whole recording.
    up_sensor : numpy.ndarray, shape (N, 3)
        Unit vector of up in the phone's axes at each sample.
    tilt_rad : numpy.ndarray, shape (N,)
        Angle [rad] between up in the phone's axes and up at the first sample: the
        rotation that breaks a fixed-axis projection.
    rotation_rad : numpy.ndarray, shape (N,)
        Angle [rad] by which the phone has turned since the first sample, heading included
        (the heading's part drifts with what is left of the gyroscope's bias).
    gyro_bias_rad_s : numpy.ndarray, shape (3,)
        Constant gyroscope bias [rad/s] estimated and removed, phone axes.
    """

    vertical_specific_force_m_s2: np.ndarray = field(repr=False)
    gravity_m_s2: float
    up_sensor: np.ndarray = field(repr=False)
    tilt_rad: np.ndarray = field(repr=False)
    rotation_rad: np.ndarray = field(repr=False)
    gyro_bias_rad_s: np.ndarray

    @property
    def vertical_acceleration_m_s2(self) -> np.ndarray:
        """Vertical acceleration [m/s²], up positive: the vertical specific force less g."""
        return self.vertical_specific_force_m_s2 - self.gravity_m_s2


@dataclass(frozen=True)
class Tilt:
    """How far the vertical moved in the phone's axes, seen without a gyroscope.

    Attributes
    ----------
    rest_angles_deg : numpy.ndarray, shape (R,)
        Angle [deg] of the mean specific force of each rest (quiet run of at least
        :data:`MIN_REST_S`) from the fixed vertical, in time order.
    vertical : numpy.ndarray, shape (3,)
        The fixed vertical [unit vector, phone axes] the angles are measured from.
    block_angle_deg : numpy.ndarray, shape (M,)
        The angle [deg] at the centres of the blocks of samples it is computed on (see
        :attr:`angle_deg`).
    block_centres : numpy.ndarray, shape (M,)
        Those centres [sample numbers, float].
    n_samples : int
        Samples N of the recording.
    """

    rest_angles_deg: np.ndarray
    vertical: np.ndarray
    block_angle_deg: np.ndarray = field(repr=False)
    block_centres: np.ndarray = field(repr=False)
    n_samples: int = 0

    @property
    def angle_deg(self) -> np.ndarray:
        """Angle [deg] per sample, shape (N,), between the low-passed specific force and the
        fixed vertical; NaN where it is undefined (the specific force along the vertical
        below :data:`TILT_MIN_SUPPORT` of g: near free fall). Interpolated from the blocks
        when asked for (14 MB an hour at 500 Hz, where a rep needs its own samples only)."""
        return self._between(0, self.n_samples)

    @property
    def max_deg(self) -> float:
        """Largest tilt [deg] anywhere: over the motion and at the rests."""
        return float(max(self.max_between(0, self.n_samples), *self.rest_angles_deg, 0.0))

    def max_between(self, start: int, stop: int) -> float:
        """Largest tilt [deg] over the samples ``start:stop`` (a rep), 0 if none is defined."""
        part = self._between(start, stop)
        part = part[np.isfinite(part)]
        return float(part.max()) if part.size else 0.0

    def _between(self, start: int, stop: int) -> np.ndarray:
        """The angle [deg] at samples ``start:stop``: each sample's value of the interpolation
        over the whole recording (np.interp is pointwise), with none of the others."""
        if self.block_angle_deg.size == self.n_samples:  # a block a sample
            return self.block_angle_deg[start:stop]
        start, stop = max(start, 0), min(stop, self.n_samples)
        # float sample numbers: the same values as integers, without interp's float copy
        samples = np.arange(start, max(start, stop), dtype=np.float64)
        angle: np.ndarray = np.interp(samples, self.block_centres, self.block_angle_deg)
        return angle


# --- with a gyroscope ------------------------------------------------------------------


def vertical_specific_force(
    t_s: np.ndarray,
    acc_m_s2: np.ndarray,
    gyro_rad_s: np.ndarray,
    *,
    quiet: np.ndarray | None = None,
    window_s: float = CORRECTION_WINDOW_S,
    estimate_bias: bool = True,
) -> WorldVertical:
    """The specific force along the world's vertical, from accelerometer and gyroscope.

    The gyroscope is integrated to the orientation and gravity corrects its drift
    (see the module's notes): over ``window_s`` the mean specific force is taken as up.
    The vertical acceleration is then ``result.vertical_acceleration_m_s2``.

    Parameters
    ----------
    t_s : numpy.ndarray, shape (N,)
        Sample times [s] of a uniform grid.
    acc_m_s2 : numpy.ndarray, shape (N, 3)
        Specific force [m/s²] including gravity, phone axes.
    gyro_rad_s : numpy.ndarray, shape (N, 3)
        Angular rate [rad/s], phone axes, at ``t_s``.
    quiet : numpy.ndarray of bool, shape (N,), optional
        Samples where the stack is still; gravity is their median vertical specific
        force. Without it, the mean over the recording (exact when the stack ends
        as still as it started, whatever the accelerometer's gain).
    window_s : float
        Time constant [s] of the gravity correction (:data:`CORRECTION_WINDOW_S`).
    estimate_bias : bool
        Estimate and remove a constant gyroscope bias (True), or trust the gyroscope.

    Returns
    -------
    WorldVertical
        The vertical specific force, gravity, up in the phone's axes, the tilt and
        rotation per sample, and the gyroscope bias removed.
    """
    t = np.asarray(t_s, dtype=float)
    acc = np.asarray(acc_m_s2, dtype=float)
    gyro = np.asarray(gyro_rad_s, dtype=float)
    n = t.size
    if acc.shape != (n, 3) or gyro.shape != (n, 3) or n < 2:
        raise ValueError("t_s (N,), acc_m_s2 (N, 3) and gyro_rad_s (N, 3) must match, N >= 2")
    dt = float(t[-1] - t[0]) / (n - 1)
    step = max(1, int((1.0 / dt) // ORIENTATION_RATE_HZ))
    grid = np.append(np.arange(0, n - 1, step), n - 1)
    t_grid = t[grid]
    turn, force = _grid_sums(gyro, acc, grid, dt)

    bias = np.zeros(3)
    orientation, up = _up_in_gyro_frame(turn, force, t_grid, window_s)
    if estimate_bias and t_grid[-1] - t_grid[0] > window_s:
        bias = _gyro_bias(orientation, up, t_grid, window_s)
        turn = turn - np.diff(t_grid)[:, None] * bias
        orientation, up = _up_in_gyro_frame(turn, force, t_grid, window_s)

    up_grid = _rotate(_conjugate(orientation), up)
    tilt = np.arccos(np.clip(up_grid @ up_grid[0], -1.0, 1.0))
    # world = (least rotation taking up to z) ∘ G; its angle from the first sample's
    world = _quat_mul(_align_to_z(up), orientation)
    relative = _quat_mul(world, _conjugate(world[0]))
    angle = 2.0 * np.arctan2(np.linalg.norm(relative[:, :3], axis=1), np.abs(relative[:, 3]))
    # up in the phone's axes varies only as the phone turns: interpolate it to every sample
    # (a chord is shorter than its unit ends by at most θ²/8, θ the turn over one grid step:
    # 2e-4 at 2 rad/s on a 50 Hz grid, 0.002 m/s² of the vertical while turning: left so)
    every = _interpolate(grid, np.vstack([up_grid.T, tilt, angle]))
    vertical = every[0] * acc[:, 0] + every[1] * acc[:, 1] + every[2] * acc[:, 2]
    if quiet is not None and np.any(quiet):
        gravity = float(np.median(vertical[quiet]))  # robust to a few moving samples
    else:
        gravity = float(np.mean(vertical))  # the mean acceleration of a closed motion is 0
    return WorldVertical(
        vertical_specific_force_m_s2=vertical,
        gravity_m_s2=gravity,
        up_sensor=every[:3].T,
        tilt_rad=every[3],
        rotation_rad=every[4],
        gyro_bias_rad_s=bias,
    )


def _grid_sums(
    gyro: np.ndarray, acc: np.ndarray, grid: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """The rotation vector [rad] over each grid step (trapezoidal rule, summed to first
    order within a step) and the mean specific force [m/s²] around each grid point."""
    n = acc.shape[0]
    # samples grid[j] .. grid[j+1]-1, then half of each end off and on (the trapezoid)
    whole = np.add.reduceat(gyro[:-1], grid[:-1], axis=0)
    turn = dt * (whole - 0.5 * gyro[grid[:-1]] + 0.5 * gyro[grid[1:]])
    # the mean over a step's width centred on each grid point (the last one's half-width)
    step = int(grid[1] - grid[0])
    lo = np.maximum(grid - step // 2, 0)
    force = np.add.reduceat(acc, lo, axis=0) / np.diff(np.append(lo, n))[:, None]
    return turn, force


def _interpolate(grid: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Rows of ``values`` (K, G) on the grid's sample indices, linearly interpolated to
    every sample: shape (K, N).

    Same as :func:`numpy.interp` row by row, but the grid is regular except for its last
    step, so the regular steps are one broadcast (about twice as fast).
    """
    step = int(grid[1] - grid[0])
    last = int(grid[-1] - grid[-2])
    n_regular = (grid.size - 2) * step
    slope = np.diff(values, axis=1)
    out = np.empty((values.shape[0], n_regular + last + 1))
    regular = out[:, :n_regular].reshape(values.shape[0], grid.size - 2, step)
    np.multiply(slope[:, :-1, None], np.arange(step) / step, out=regular)
    regular += values[:, :-2, None]
    out[:, n_regular:] = values[:, -2:-1] + slope[:, -1:] * (np.arange(last + 1) / last)
    return out


def _up_in_gyro_frame(
    turn: np.ndarray, force: np.ndarray, t_grid: np.ndarray, window_s: float
) -> tuple[np.ndarray, np.ndarray]:
    """The gyro orientation on the grid and up in its frame (the low-passed specific force)."""
    orientation = _prefix_product(_rotvec_to_quat(turn), first=_IDENTITY)
    up = _unit(_lowpass_grid(_rotate(orientation, force), t_grid, window_s))
    return orientation, up


def _lowpass_grid(x: np.ndarray, t_grid: np.ndarray, window_s: float) -> np.ndarray:
    """Zero-phase low-pass at 1/``window_s`` [Hz]; the mean where the series is too short.

    Each end is extended by a window point-reflected about a straight line fitted to a
    quarter window there: a steady drift of up continues through the ends, and the
    first sample's own noise does not pin them (as scipy's odd extension would).
    """
    m = x.shape[0]
    fs = (m - 1) / (t_grid[-1] - t_grid[0])
    sos = sps.butter(SLOW_FILTER_ORDER, min(1.0 / window_s, 0.4 * fs), fs=fs, output="sos")
    if m <= 3 * (2 * len(sos) + 1):
        return np.broadcast_to(x.mean(axis=0), x.shape).copy()
    pad = min(m - 1, round(window_s * fs))
    fit = min(m, max(2, round(0.25 * window_s * fs)))
    head, tail = _line_start(x[:fit]), _line_start(x[::-1][:fit])
    extended = np.concatenate([2.0 * head - x[pad:0:-1], x, 2.0 * tail - x[-2 : -pad - 2 : -1]])
    return sps.sosfiltfilt(sos, extended, axis=0, padtype=None)[pad : pad + m]


def _line_start(x: np.ndarray) -> np.ndarray:
    """Value at the first row of a straight line fitted to the rows of ``x`` (per column)."""
    i = np.arange(x.shape[0]) - 0.5 * (x.shape[0] - 1)
    slope = (i @ (x - x.mean(axis=0))) / (i @ i)
    start: np.ndarray = x.mean(axis=0) - slope * 0.5 * (x.shape[0] - 1)
    return start


def _gyro_bias(
    orientation: np.ndarray, up: np.ndarray, t_grid: np.ndarray, window_s: float
) -> np.ndarray:
    """Least-squares constant gyroscope bias [rad/s] from the drift of up.

    With the orientation G integrated from a gyroscope reading ω + b, up seen in
    G's frame turns as du/dt = (G b) × u. With s = Gᵀu (up in the phone's axes),
    the normal equations are Σ (I - s sᵀ) b = Σ Gᵀ (u × du/dt). The filter's edges
    (half a window each side) are left out.
    """
    inner = (t_grid >= t_grid[0] + 0.5 * window_s) & (t_grid <= t_grid[-1] - 0.5 * window_s)
    if inner.sum() < 3:
        return np.zeros(3)
    du = np.gradient(up, t_grid, axis=0)[inner]
    back = _conjugate(orientation[inner])
    s = _rotate(back, up[inner])
    rhs = _rotate(back, np.cross(up[inner], du)).sum(axis=0)
    normal = inner.sum() * np.eye(3) - s.T @ s
    bias: np.ndarray
    bias, *_ = np.linalg.lstsq(normal, rhs, rcond=BIAS_RCOND)
    return bias


def integrate_gyro(t_s: np.ndarray, gyro_rad_s: np.ndarray) -> np.ndarray:
    """Orientation at every sample from angular rates, as quaternions.

    Each interval turns by the mean of its two rates (the trapezoidal rule) as one exact
    rotation; the N - 1 rotations are composed by a blocked prefix product.

    Parameters
    ----------
    t_s : numpy.ndarray, shape (N,)
        Sample times [s].
    gyro_rad_s : numpy.ndarray, shape (N, 3)
        Angular rate [rad/s], phone axes.

    Returns
    -------
    numpy.ndarray, shape (N, 4)
        Unit quaternions (x, y, z, w), scalar last as
        :meth:`scipy.spatial.transform.Rotation.from_quat` takes them; the first is the
        identity, and the k-th takes a vector in the phone's axes at sample k to the
        first sample's.
    """
    gyro = np.asarray(gyro_rad_s, dtype=float)
    turn = 0.5 * (gyro[1:] + gyro[:-1]) * np.diff(np.asarray(t_s, dtype=float))[:, None]
    return _prefix_product(_rotvec_to_quat(turn), first=_IDENTITY)


_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def _rotvec_to_quat(rotvec: np.ndarray) -> np.ndarray:
    """Scalar-last quaternions of rotation vectors [rad]: (sin(θ/2) axis, cos(θ/2))."""
    angle = np.linalg.norm(rotvec, axis=-1)
    quat = np.empty((*rotvec.shape[:-1], 4))
    quat[..., :3] = rotvec * (0.5 * np.sinc(angle / (2.0 * np.pi)))[..., None]
    quat[..., 3] = np.cos(0.5 * angle)
    return quat


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b (apply b, then a) of scalar-last quaternions, broadcast."""
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def _conjugate(q: np.ndarray) -> np.ndarray:
    conjugate: np.ndarray = q * np.array([-1.0, -1.0, -1.0, 1.0])
    return conjugate


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectors v rotated by unit quaternions q: v + 2w (q⃗ × v) + 2 q⃗ × (q⃗ × v)."""
    qv = q[..., :3]
    twice = 2.0 * np.cross(qv, v)
    return v + q[..., 3:] * twice + np.cross(qv, twice)


def _align_to_z(up: np.ndarray) -> np.ndarray:
    """The least rotations taking unit vectors ``up`` to +z, as quaternions."""
    # half-way vector h = unit(up + z): the rotation is (up × h, up · h)
    half = _unit(up + np.array([0.0, 0.0, 1.0]))
    quat = np.empty((*up.shape[:-1], 4))
    quat[..., :3] = np.cross(up, half)
    quat[..., 3] = np.einsum("...i,...i->...", up, half)
    return quat


def _prefix_product(q: np.ndarray, first: np.ndarray) -> np.ndarray:
    """``first`` followed by the running products first ⊗ q[0] ⊗ … ⊗ q[k], shape (M+1, 4).

    A loop over M would cost M Python steps. Here the sequence is cut into about √M
    blocks of √M: one loop over the position in a block runs all blocks at once, the
    blocks' own products are prefixed the same way (recursively), and each block is
    then premultiplied by the product of all blocks before it: about 3M quaternion
    products in 2√M vectorised steps.
    """
    m = q.shape[0]
    if m <= 16:
        out = np.empty((m + 1, 4))
        out[0] = first
        for i in range(m):
            out[i + 1] = _quat_mul(out[i], q[i])
        return out
    size = int(np.ceil(np.sqrt(m)))
    n_blocks = -(-m // size)
    padded = np.broadcast_to(_IDENTITY, (n_blocks * size, 4)).copy()
    padded[:m] = q
    # (position in block, block, component): each step of the loop is one contiguous row
    blocks = np.ascontiguousarray(padded.reshape(n_blocks, size, 4).transpose(1, 0, 2))
    for i in range(1, size):
        blocks[i] = _quat_mul(blocks[i - 1], blocks[i])
    before = _prefix_product(blocks[-1], first)[:-1]
    out = _quat_mul(before[None, :, :], blocks).transpose(1, 0, 2).reshape(-1, 4)[:m]
    return np.concatenate([first[None, :], _unit(out)])


def _unit(v: np.ndarray) -> np.ndarray:
    unit: np.ndarray = v / np.linalg.norm(v, axis=-1, keepdims=True)
    return unit


# --- without a gyroscope ---------------------------------------------------------------


def tilt_without_gyro(
    acc_m_s2: np.ndarray,
    quiet: np.ndarray,
    sample_rate_hz: float,
    *,
    vertical: np.ndarray | None = None,
) -> Tilt:
    """Detect a tilt that breaks the fixed-axis assumption, from the accelerometer alone.

    A phone that keeps its orientation sees the specific force along one direction
    in its axes whatever the stack's vertical acceleration (a stack on rails has no
    lasting horizontal one), and the same direction at every rest. The angle of the
    low-passed specific force from the fixed vertical, and each rest's, measure how
    far the phone has tilted. A turn about the vertical cannot be seen, and does not
    matter to the projection. Needs three axes and gravity in the signal.

    Parameters
    ----------
    acc_m_s2 : numpy.ndarray, shape (N, 3)
        Specific force [m/s²] including gravity, phone axes.
    quiet : numpy.ndarray of bool, shape (N,)
        Samples where the stack is still (e.g. :func:`engine.rests.quiet_mask`).
    sample_rate_hz : float
        Sampling rate [Hz] of the uniform grid.
    vertical : numpy.ndarray, shape (3,), optional
        The fixed vertical [phone axes] the projection uses; by default the direction
        of the median specific force over the quiet samples (over all, if none).

    Returns
    -------
    Tilt
        The angle [deg] per sample and per rest.
    """
    acc = np.asarray(acc_m_s2, dtype=float)
    quiet = np.asarray(quiet, dtype=bool)
    if vertical is None:
        vertical = np.median(acc[quiet] if quiet.any() else acc, axis=0)
    return tilt_source(acc, quiet, sample_rate_hz).tilt(vertical)


@dataclass(frozen=True)
class TiltSource:
    """What :func:`tilt_without_gyro` needs of the samples, before the vertical is known: a
    few numbers per block of samples and per rest, so that an analysis can let the samples
    go (43 MB an hour at 500 Hz) before it has found its vertical.

    Attributes
    ----------
    smooth : numpy.ndarray, shape (M, 3)
        Block means of the specific force [m/s²], low-passed below :data:`TILT_LOWPASS_HZ`.
    block_centres : numpy.ndarray, shape (M,)
        The blocks' centres [sample numbers, float].
    gravity_m_s2 : float
        The median magnitude of the specific force over the quiet samples [m/s²].
    rest_directions : numpy.ndarray, shape (R, 3)
        Unit mean specific force of each rest (quiet run of at least :data:`MIN_REST_S`).
    n_samples : int
        Samples N.
    """

    smooth: np.ndarray
    block_centres: np.ndarray
    gravity_m_s2: float
    rest_directions: np.ndarray
    n_samples: int

    def tilt(self, vertical: np.ndarray) -> Tilt:
        """The tilt from the fixed ``vertical`` [phone axes]."""
        vertical = _unit(np.asarray(vertical, dtype=float))
        along = self.smooth @ vertical
        across = np.linalg.norm(self.smooth - along[:, None] * vertical, axis=1)
        angle = np.degrees(np.arctan2(across, along))
        angle[along < TILT_MIN_SUPPORT * self.gravity_m_s2] = np.nan
        rests = [
            np.degrees(np.arccos(np.clip(mean @ vertical, -1.0, 1.0)))
            for mean in self.rest_directions
        ]
        return Tilt(
            rest_angles_deg=np.asarray(rests),
            vertical=vertical,
            block_angle_deg=angle,
            block_centres=self.block_centres,
            n_samples=self.n_samples,
        )


def tilt_source(acc_m_s2: np.ndarray, quiet: np.ndarray, sample_rate_hz: float) -> TiltSource:
    """:class:`TiltSource` of the specific force [m/s²] (N, 3), its quiet samples (N,) and
    rate [Hz] (see :func:`tilt_without_gyro`)."""
    acc = np.asarray(acc_m_s2, dtype=float)
    quiet = np.asarray(quiet, dtype=bool)
    # the direction only matters below TILT_LOWPASS_HZ: filter block means, not every sample
    n = acc.shape[0]
    step = max(1, int(sample_rate_hz // TILT_RATE_HZ))
    starts = np.arange(0, n, step)
    smooth = np.add.reduceat(acc, starts, axis=0) / np.diff(np.append(starts, n))[:, None]
    rate = sample_rate_hz / step
    if 0.45 * rate > TILT_LOWPASS_HZ and smooth.shape[0] > 16:
        smooth = lowpass(smooth, rate, TILT_LOWPASS_HZ, order=2)
    gravity = float(np.median(_row_norms(acc, quiet))) if quiet.any() else G_M_S2
    centres = starts + 0.5 * (np.diff(np.append(starts, n)) - 1)
    min_len = max(1, round(MIN_REST_S * sample_rate_hz))
    rests = [_unit(acc[a:b].mean(axis=0)) for a, b in quiet_runs(quiet, min_len)]
    return TiltSource(
        smooth=smooth,
        block_centres=centres,
        gravity_m_s2=gravity,
        rest_directions=np.reshape(rests, (-1, 3)),
        n_samples=n,
    )


def _row_norms(acc: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(acc[rows], axis=1)`` to the bit (squares summed in axis order, as
    that reduction does), axis by axis: no (N, 3) copy and square of a long recording."""
    total: np.ndarray | None = None
    for column in acc.T:
        part = column[rows]
        part *= part
        total = part if total is None else total + part
    assert total is not None  # acc has columns
    norms: np.ndarray = np.sqrt(total)
    return norms


def magnitude_vertical_acceleration(acc_m_s2: np.ndarray, gravity_m_s2: float) -> np.ndarray:
    """Rotation-invariant vertical acceleration [m/s²]: ``|f| - g``.

    Exact for purely vertical motion at any orientation while the specific force
    points up (g + a > 0). Its limits:

    - a horizontal acceleration a_h adds about a_h² / (2g) (always upwards);
    - it folds where the specific force passes through zero: a stack falling
      faster than g (thrown at lock-out, a < -g) reads |g + a| - g = -2g - a
      instead of a;
    - an accelerometer offset β adds its projection on the current vertical, which
      changes as the phone turns (as with any method without calibration);
    - noise does not average to zero in a magnitude: it adds about σ²/g.

    Parameters
    ----------
    acc_m_s2 : numpy.ndarray, shape (N, 3)
        Specific force [m/s²] including gravity, phone axes.
    gravity_m_s2 : float
        Gravity as this accelerometer reads it [m/s²] (e.g. the median ``|f|`` at rest).

    Returns
    -------
    numpy.ndarray, shape (N,)
        Vertical acceleration [m/s²], up positive.
    """
    vertical: np.ndarray = np.linalg.norm(np.asarray(acc_m_s2, dtype=float), axis=1) - gravity_m_s2
    return vertical
