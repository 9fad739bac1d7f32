"""Integration accuracy, invariance and smoothness in the stretch factors.

The reference is scipy's DOP853 at rtol 1e-12 on the equations of SPEC section 1, written
out here independently of ``ompl_spc.core.integration``:

- car:    x' = cos(th) v, y' = sin(th) v, th' = omega v
- segway: x' = cos(th) v, y' = sin(th) v, th' = omega
- needle: R' = R hat(w), p' = R (0, 0, v), w = (curvature v, 0, omega)
- all:    v' = a, omega' = rho

A piece stretched by c is, by definition, the piece with controls / c applied for d * c.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.polynomial import chebyshev
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from ompl_spc.app.generate import random_trajectory, system_by_name
from ompl_spc.core import kernels
from ompl_spc.core.lie import SE2, SE3
from ompl_spc.core.registry import make_system
from ompl_spc.core.trajectory import StretchModel, Trajectory

NAMES = ("car", "segway", "needle")
RTOL, ATOL = 1e-12, 1e-13
PIECE_TOL = 1e-7  # per unit of travel
TRAJECTORY_TOL = 1e-6  # over ~10 units of travel


# --- reference -------------------------------------------------------------------------------
def _skew(w):
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def reference_piece(system, fibre, base, control, duration):
    """World (fibre, base) after one piece, by DOP853 on the SPEC ODEs."""
    a, rho = control
    if system.group is SE2:
        turn_with_speed = system.name == "car"

        def rhs(_t, s):
            _, _, th, v, w = s
            return [np.cos(th) * v, np.sin(th) * v, w * v if turn_with_speed else w, a, rho]

        y0 = np.concatenate([np.asarray(fibre.params, float), base])
        y = solve_ivp(rhs, (0.0, duration), y0, method="DOP853", rtol=RTOL, atol=ATOL).y[:, -1]
        return SE2(y[:3]), y[3:]
    kappa = system.params["curvature"]

    def rhs(_t, s):
        rot, v, w = s[:9].reshape(3, 3), s[12], s[13]
        return np.concatenate([(rot @ _skew([kappa * v, 0.0, w])).ravel(), rot[:, 2] * v,
                               [a, rho]])

    y0 = np.concatenate([np.asarray(fibre.rotation, float).ravel(), fibre.translation, base])
    y = solve_ivp(rhs, (0.0, duration), y0, method="DOP853", rtol=RTOL, atol=ATOL).y[:, -1]
    return SE3(y[:9].reshape(3, 3), y[9:12]), y[12:]


def reference_knots(system, fibre, base, controls, durations):
    """World fibre poses and base states at every piece boundary, piece by piece."""
    fibres, bases = [fibre], [np.asarray(base, float)]
    for control, duration in zip(controls, durations, strict=True):
        fibre, base = reference_piece(system, fibre, bases[-1], control, duration)
        fibres.append(fibre)
        bases.append(base)
    return fibres, np.array(bases)


def identity(system):
    return system.group.identity()


def travel(v0, a, duration):
    """Integral of |v0 + a t| over [0, duration] (the distance the reference point moves)."""
    v0, a, duration = np.broadcast_arrays(*(np.asarray(x, float) for x in (v0, a, duration)))
    v1 = v0 + a * duration
    crosses = v0 * v1 < 0
    with np.errstate(divide="ignore", invalid="ignore"):
        split = np.where(crosses, 0.5 * (v0 * v0 + v1 * v1) / np.abs(a), 0.0)
    return np.where(crosses, split, 0.5 * np.abs(v0 + v1) * duration)


def errors(system, g, h):
    """(position error, orientation error) between single elements."""
    pos, ang = system.group.distance(g, h)
    return float(pos), float(ang)


def random_pieces(system, rng, count):
    low_z, high_z = system.limits.base_bounds()
    low_u, high_u = system.limits.control_bounds()
    base0 = rng.uniform(low_z, high_z, size=(count, 2))
    controls = rng.uniform(low_u, high_u, size=(count, 2))
    durations = rng.uniform(0.05, 1.2, size=count)
    return base0, controls, durations


def stretch_factors(system, controls, rng):
    """Factors in [0.5, 2] that keep the stretched controls within their limits."""
    low = np.maximum(0.5, system.limits.min_stretch(controls))
    return rng.uniform(low, 2.0)


# --- single pieces -----------------------------------------------------------------------------
@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("seed", [0, 1])
def test_pieces_match_reference(name, seed):
    rng = np.random.default_rng(seed)
    count = 40
    system = system_by_name(name, rng)
    base0, controls, durations = random_pieces(system, rng, count)
    factors = stretch_factors(system, controls, rng)
    substeps = system.substeps(base0, controls, durations)
    plain = system.pieces(base0, controls, durations, substeps, stretch=None)[0]
    stretched = system.pieces(base0, controls, durations, substeps, stretch=factors)[0]
    worst = 0.0
    for i in range(count):
        for c, result in ((1.0, plain), (factors[i], stretched)):
            ref, _ = reference_piece(system, identity(system), base0[i], controls[i] / c,
                                     durations[i] * c)
            pos, ang = errors(system, result[i], ref)
            dist = float(travel(base0[i, 0], controls[i, 0] / c, durations[i] * c))
            worst = max(worst, pos / dist, ang / dist)
            assert pos <= PIECE_TOL * dist + 1e-12, (i, c, pos, dist)
            assert ang <= PIECE_TOL * dist + 1e-12, (i, c, ang, dist)
    assert worst > 0.0  # the comparison ran


@pytest.mark.parametrize("name", NAMES)
def test_builtin_stretch_is_stretched_controls(name):
    """Stretching by c inside the integrator equals integrating controls / c for d * c."""
    rng = np.random.default_rng(5)
    system = system_by_name(name, rng)
    base0, controls, durations = random_pieces(system, rng, 30)
    factors = rng.uniform(0.5, 2.0, size=30)
    substeps = system.substeps(base0, controls, durations)
    built_in = system.pieces(base0, controls, durations, substeps, stretch=factors)[0]
    direct = system.pieces(base0, controls / factors[:, None], durations * factors, substeps)[0]
    np.testing.assert_allclose(built_in.matrix(), direct.matrix(), rtol=0, atol=1e-12)


def test_needle_pure_roll_is_exact():
    """With v = 0 the needle only rolls about its axis: R = Rz(omega0 t + rho t^2 / 2)."""
    system = make_system("needle", curvature=0.7)
    base0, controls, durations = np.array([[0.0, 0.4]]), np.array([[0.0, 1.3]]), np.array([0.9])
    g = system.pieces(base0, controls, durations, system.substeps(base0, controls, durations))[0]
    angle = 0.4 * 0.9 + 1.3 * 0.9**2 / 2
    np.testing.assert_allclose(g.rotation[0], Rotation.from_rotvec([0, 0, angle]).as_matrix(),
                               atol=1e-14)
    np.testing.assert_allclose(g.translation[0], 0.0, atol=1e-15)


def test_zero_duration_pieces_are_identity():
    for name in NAMES:
        system = system_by_name(name)
        base0, controls, durations = np.array([[1.0, 0.3]]), np.array([[0.5, -0.5]]), np.zeros(1)
        g = system.pieces(base0, controls, durations, system.substeps(base0, controls, durations))
        np.testing.assert_allclose(g[0].matrix()[0], np.eye(system.group.dim // 3 + 2), atol=0)


# --- whole trajectories ----------------------------------------------------------------------
def ten_unit_trajectory(name, seed):
    """A random trajectory (random start) whose reference point travels about 10 units."""
    rng = np.random.default_rng(seed)
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=40, duration=(0.05, 1.2))
    dist = np.cumsum(travel(trajectory.base_knots[:-1, 0], trajectory.controls[:, 0],
                            trajectory.durations))
    stop = int(np.searchsorted(dist, 10.0)) + 1
    trajectory = Trajectory.create(system, trajectory.start_fibre, trajectory.start_base,
                                   trajectory.controls[:stop], trajectory.durations[:stop])
    return trajectory, float(dist[stop - 1])


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("seed", [10, 11])
def test_trajectory_matches_reference(name, seed):
    trajectory, dist = ten_unit_trajectory(name, seed)
    assert 10.0 <= dist <= 12.5
    system = trajectory.system
    fibres, bases = reference_knots(system, trajectory.start_fibre, trajectory.start_base,
                                    trajectory.controls, trajectory.durations)
    knots = trajectory.knots
    for k, ref in enumerate(fibres):
        pos, ang = errors(system, knots[k], ref)
        assert pos <= TRAJECTORY_TOL and ang <= TRAJECTORY_TOL, (k, pos, ang)
    pos, ang = errors(system, trajectory.final_fibre, fibres[-1])
    assert pos <= TRAJECTORY_TOL and ang <= TRAJECTORY_TOL
    np.testing.assert_allclose(trajectory.base_knots, bases, rtol=0, atol=1e-10)
    np.testing.assert_allclose(trajectory.final_base, bases[-1], rtol=0, atol=1e-10)


@st.composite
def start_fibres(draw, group):
    f = st.floats(-3, 3, allow_nan=False)
    t = st.floats(-10, 10, allow_nan=False)
    if group is SE2:
        return SE2(np.array([draw(t), draw(t), draw(f)]))
    rotvec = np.array([draw(f), draw(f), draw(f)])
    return SE3(Rotation.from_rotvec(rotvec).as_matrix(), np.array([draw(t), draw(t), draw(t)]))


@settings(deadline=None, max_examples=30, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(NAMES), st.integers(0, 2**32 - 1), st.data())
def test_invariance(name, seed, data):
    """Paper eq. 6: the flow from g0 is g0 composed with the flow from the identity."""
    rng = np.random.default_rng(seed)
    system = system_by_name(name, rng)
    plan = random_trajectory(system, rng, pieces=int(rng.integers(1, 12)), duration=(0.05, 1.2))
    g0 = data.draw(start_fibres(system.group))
    moved = Trajectory.create(system, g0, plan.start_base, plan.controls, plan.durations)
    at_identity = Trajectory.create(system, identity(system), plan.start_base, plan.controls,
                                    plan.durations)
    expected = g0.compose(at_identity.knots)
    np.testing.assert_allclose(moved.knots.matrix(), expected.matrix(), rtol=0, atol=1e-9)
    np.testing.assert_allclose(moved.final_fibre.matrix(),
                               g0.compose(at_identity.final_fibre).matrix(), rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", NAMES)
def test_invariance_of_the_reference_flow(name):
    """The same property for the reference ODE itself (so eq. 6 holds for the real system)."""
    rng = np.random.default_rng(21)
    system = system_by_name(name, rng)
    plan = random_trajectory(system, rng, pieces=4, duration=(0.05, 1.2))
    g0 = plan.start_fibre.compose(system.group.exp(rng.uniform(-2, 2, system.group.dim)))
    ref_moved, _ = reference_knots(system, g0, plan.start_base, plan.controls, plan.durations)
    ref_id, _ = reference_knots(system, identity(system), plan.start_base, plan.controls,
                                plan.durations)
    moved = Trajectory.create(system, g0, plan.start_base, plan.controls, plan.durations)
    pos, ang = errors(system, ref_moved[-1], g0.compose(ref_id[-1]))
    assert pos <= 1e-10 and ang <= 1e-10
    pos, ang = errors(system, moved.final_fibre, ref_moved[-1])
    assert pos <= 1e-7 and ang <= 1e-7


# --- smoothness in the stretch factor --------------------------------------------------------
def pose_vector(fibre):
    m = np.asarray(fibre.matrix())
    return m[..., :-1, :].reshape(-1)


@pytest.mark.parametrize("name", NAMES)
def test_final_pose_is_smooth_in_stretch(name):
    rng = np.random.default_rng(30)
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=12, duration=(0.05, 1.2))
    index = int(np.argmax(trajectory.substeps))  # most sub-steps: most chances to jump
    grid = np.linspace(0.9, 1.1, 401)
    poses = []
    for c in grid:
        stretched = trajectory.stretched([index], [c])
        np.testing.assert_array_equal(stretched.substeps, trajectory.substeps)
        poses.append(pose_vector(stretched.final_fibre))
    poses = np.array(poses)
    # second differences ~ f''(c) h^2: small, nearly constant over a 10% range, no spikes
    second = np.linalg.norm(np.diff(poses, 2, axis=0), axis=1)
    step = grid[1] - grid[0]
    assert second.max() <= 50.0 * step**2 * max(1.0, np.abs(poses).max())
    assert second.max() <= 2.0 * np.median(second)
    assert second.min() >= 0.5 * np.median(second)
    # much more sensitive: an analytic function of c is fitted to rounding error (relative
    # residual ~4e-14 here) by a Chebyshev series.  Recomputing the needle's sub-step
    # count for every c instead (17 -> 16..19 sub-steps over this grid) leaves jumps of the
    # size of the integration error and a relative residual of ~6e-13, caught here.
    x = (grid - 1.0) / 0.1
    fit = chebyshev.chebval(x, chebyshev.chebfit(x, poses, 24)).T
    assert np.abs(fit - poses).max() <= 2e-13 * max(1.0, np.abs(poses).max())


# --- derivatives -------------------------------------------------------------------------------
def body_derivative(group, minus, plus, centre, step):
    """vee(F^-1 dF/dc) by central differences of homogeneous matrices."""
    derivative = (plus - minus) / (2.0 * step)
    return group.vee(np.linalg.inv(centre) @ derivative)


@pytest.mark.parametrize("name", NAMES)
def test_stretch_twists_match_finite_differences(name):
    rng = np.random.default_rng(40)
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=15, duration=(0.05, 1.2))
    prepared, n, h = trajectory.prepared, trajectory.n_pieces, 1e-5
    centre = prepared.transforms(np.ones(n))[0].matrix()
    plus = prepared.transforms(np.full(n, 1.0 + h))[0].matrix()
    minus = prepared.transforms(np.full(n, 1.0 - h))[0].matrix()
    expected = body_derivative(system.group, minus, plus, centre, h)
    twists = trajectory.stretch_twists
    assert twists.shape == (n, system.group.dim)
    np.testing.assert_allclose(twists, expected, rtol=0, atol=1e-8 * max(1, np.abs(twists).max()))
    # the twists come with the same transforms as the cached ones
    values, _ = prepared.transforms(derivative=True)
    np.testing.assert_allclose(values.matrix(), trajectory.transforms.matrix(), atol=1e-14)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("at_one", [True, False])
def test_stretch_model_final_and_jacobian(name, at_one):
    rng = np.random.default_rng(50 + at_one)
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=15, duration=(0.05, 1.2))
    indices = np.array([9, 2, 3, 14])  # unsorted, two neighbours, the last piece
    factors = np.ones(4) if at_one else rng.uniform(0.8, 1.25, size=4)
    model = StretchModel(trajectory, indices)
    final, jacobian = model.final_and_jacobian(factors)
    assert jacobian.shape == (system.group.dim, 4)
    expected_final = trajectory.stretched(indices, factors).final_fibre.matrix()
    np.testing.assert_allclose(model.final(factors), expected_final, rtol=0, atol=1e-10)
    np.testing.assert_allclose(final, expected_final, rtol=0, atol=1e-10)
    np.testing.assert_allclose(trajectory.final_after_stretch(indices, factors), expected_final,
                               rtol=0, atol=1e-10)
    h = 1e-5
    for j in range(4):
        step = np.zeros(4)
        step[j] = h
        column = body_derivative(system.group, model.final(factors - step),
                                 model.final(factors + step), final, h)
        np.testing.assert_allclose(jacobian[:, j], column, rtol=0,
                                   atol=1e-7 * max(1.0, np.abs(column).max()))


def test_stretch_model_rejects_repeated_pieces():
    rng = np.random.default_rng(55)
    trajectory = random_trajectory(system_by_name("car"), rng, pieces=5)
    with pytest.raises(ValueError):
        StretchModel(trajectory, [1, 1])


@pytest.mark.parametrize("name", ["car", "segway", "needle"])
@pytest.mark.parametrize("seed", range(4))
def test_chain_stretch_model_matches_stretched_and_matrix_path(name, seed):
    """SE(2) evaluates the chain in complex numbers, SE(3) in one compiled call (when numba
    is there): same final pose as the stretched trajectory, and same pose and Jacobian as
    the generic matrix path."""
    rng = np.random.default_rng(60 + seed)
    trajectory = random_trajectory(system_by_name(name, rng), rng, pieces=300,
                                   duration=(0.05, 1.2))
    n = trajectory.n_pieces
    ends = [[0], [n - 1], [0, n - 1], []][seed]
    middle = rng.choice(np.arange(1, n - 1), size=int(rng.integers(1, 8)), replace=False)
    indices = rng.permutation(np.concatenate([middle, ends])).astype(int)  # unsorted
    factors = rng.uniform(0.5, 2.0, size=len(indices))
    model = StretchModel(trajectory, indices)
    matrices = StretchModel(trajectory, indices, fast=False)
    compiled = name != "needle" or kernels.compiled_chain() is not None
    assert (model.fast is not None) == compiled and matrices.fast is None
    expected = trajectory.stretched(indices, factors).final_fibre.matrix()
    scale = max(1.0, float(np.abs(expected).max()))
    np.testing.assert_allclose(model.final(factors), expected, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(trajectory.final_after_stretch(indices, factors), expected,
                               rtol=0, atol=1e-11 * scale)
    final, jacobian = model.final_and_jacobian(factors)
    matrix_final, matrix_jacobian = matrices.final_and_jacobian(factors)
    np.testing.assert_allclose(final, matrix_final, rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(jacobian, matrix_jacobian, rtol=0,
                               atol=1e-12 * max(1.0, float(np.abs(matrix_jacobian).max())))


# --- dense states and editing ------------------------------------------------------------------
def assert_same_state(system, fibre, base, other_fibre, other_base, tol=1e-9):
    pos, ang = errors(system, fibre, other_fibre)
    assert pos <= tol and ang <= tol, (pos, ang)
    np.testing.assert_allclose(base, other_base, rtol=0, atol=tol)


@pytest.mark.parametrize("name", NAMES)
def test_sample_and_state_at(name):
    rng = np.random.default_rng(60)
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=10, duration=(0.05, 1.2))
    samples = trajectory.sample(0.1)
    times, fibres, bases, pieces = samples.times, samples.fibre, samples.base, samples.piece
    assert times[0] == 0.0 and np.all(np.diff(times) > 0) and np.all(np.diff(times) <= 0.1 + 1e-12)
    np.testing.assert_allclose(times[-1], trajectory.duration, rtol=1e-14)
    assert pieces.shape == times.shape and len(fibres) == len(times) == len(bases)
    assert_same_state(system, fibres[0], bases[0], trajectory.start_fibre, trajectory.start_base,
                      0.0)
    assert_same_state(system, fibres[-1], bases[-1], trajectory.final_fibre,
                      trajectory.final_base)
    # piece boundaries are among the samples
    ends = np.cumsum(trajectory.durations)
    for k, end in enumerate(ends):
        j = int(np.argmin(np.abs(times - end)))
        assert abs(times[j] - end) <= 1e-12
        assert_same_state(system, fibres[j], bases[j], trajectory.knots[k + 1],
                          trajectory.base_knots[k + 1])
    for j in range(0, len(times), 7):
        fibre, base = trajectory.state_at(times[j])
        assert_same_state(system, fibre, base, fibres[j], bases[j])
    # against the reference inside a piece
    k, offset = 4, 0.37 * trajectory.durations[4]
    fibre, base = trajectory.state_at(ends[3] + offset)
    ref, ref_base = reference_piece(system, trajectory.knots[4], trajectory.base_knots[4],
                                    trajectory.controls[4], offset)
    assert_same_state(system, fibre, base, ref, ref_base, 1e-7)
    # clamped outside the trajectory
    assert_same_state(system, *trajectory.state_at(-1.0), trajectory.start_fibre,
                      trajectory.start_base, 0.0)
    assert_same_state(system, *trajectory.state_at(trajectory.duration + 5.0),
                      trajectory.final_fibre, trajectory.final_base)


@pytest.mark.parametrize("name", NAMES)
def test_split_refined_merged_keep_final_state(name):
    rng = np.random.default_rng(70)
    system = system_by_name(name, rng)
    trajectory = random_trajectory(system, rng, pieces=10, duration=(0.05, 1.2))
    final = (trajectory.final_fibre, trajectory.final_base)

    split = trajectory.split(3, 0.4 * trajectory.durations[3])
    assert split.n_pieces == trajectory.n_pieces + 1
    np.testing.assert_allclose(split.durations.sum(), trajectory.duration, rtol=1e-14)
    assert_same_state(system, split.final_fibre, split.final_base, *final)
    pos, ang = errors(system, split.knots[4], trajectory.knots[3].compose(
        system.pieces(trajectory.base_knots[3][None], trajectory.controls[3][None],
                      [0.4 * trajectory.durations[3]], [trajectory.substeps[3]])[0][0]))
    assert pos <= 1e-9 and ang <= 1e-9

    refined, owner = trajectory.refined(0.2)
    assert np.all(refined.durations <= 0.2 + 1e-12)
    np.testing.assert_array_equal(np.unique(owner), np.arange(trajectory.n_pieces))
    np.testing.assert_array_equal(refined.controls, trajectory.controls[owner])
    assert_same_state(system, refined.final_fibre, refined.final_base, *final)

    merged, first = refined.merged(owner)
    assert merged.n_pieces == trajectory.n_pieces
    np.testing.assert_array_equal(owner[first], np.arange(trajectory.n_pieces))
    np.testing.assert_array_equal(merged.controls, trajectory.controls)
    np.testing.assert_allclose(merged.durations, trajectory.durations, rtol=1e-14)
    assert np.all(merged.substeps >= trajectory.substeps)
    assert_same_state(system, merged.final_fibre, merged.final_base, *final)


def test_needle_piece_with_reversing_turn_rate():
    """A short needle piece whose roll rate reverses (omega -0.52 -> 0.62, rho = 2.37).

    The sub-step count must account for how fast the twist turns, not only its size:
    without that, 2 sub-steps gave 3e-8 rad over 0.14 units of travel.
    """
    system = make_system("needle", curvature=0.5462)
    base0, controls, durations = [[0.2828, -0.518]], [[0.0503, 2.3678]], [0.4813]
    substeps = system.substeps(np.array(base0), np.array(controls), np.array(durations))
    g = system.pieces(base0, controls, durations, substeps)[0][0]
    ref, _ = reference_piece(system, identity(system), np.array(base0[0]), controls[0],
                             durations[0])
    dist = float(travel(base0[0][0], controls[0][0], durations[0]))
    pos, ang = errors(system, g, ref)
    assert pos <= PIECE_TOL * dist and ang <= PIECE_TOL * dist, (substeps, pos, ang, dist)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("cached", [("transforms",), ("stretch_twists",),
                                    ("transforms", "stretch_twists"), ()])
def test_stretched_caches_match_a_fresh_trajectory(name, cached):
    """Caches carried over by ``stretched`` equal those of the same pieces built afresh."""
    rng = np.random.default_rng(71)
    system = system_by_name(name, rng)
    drawn = random_trajectory(system, rng, pieces=12, duration=(0.05, 1.2))
    durations = drawn.durations.copy()
    durations[4] = 0.0  # a zero-duration piece among the stretched ones
    trajectory = Trajectory.create(system, drawn.start_fibre, drawn.start_base, drawn.controls,
                                   durations)
    for attribute in cached:
        getattr(trajectory, attribute)
    indices = np.array([4, 0, 7, 11])
    out = trajectory.stretched(indices, stretch_factors(system, trajectory.controls[indices], rng))
    fresh = Trajectory(system, out.start_fibre, out.start_base, out.controls, out.durations,
                       out.substeps)
    np.testing.assert_allclose(out.base_knots, fresh.base_knots, atol=1e-12)
    np.testing.assert_allclose(out.knots.matrix(), fresh.knots.matrix(), atol=1e-12)
    np.testing.assert_allclose(out.stretch_twists, fresh.stretch_twists, atol=1e-12)
    again = out.stretched(np.array([], dtype=np.int64), np.array([]))  # nothing stretched
    np.testing.assert_allclose(again.knots.matrix(), fresh.knots.matrix(), atol=1e-12)


@pytest.mark.parametrize("derivative", [False, True])
def test_compiled_needle_kernel_matches_numpy(derivative, monkeypatch):
    """The compiled needle integration and the NumPy one agree to rounding."""
    from ompl_spc.core import kernels

    if kernels.compiled_magnus() is None:
        pytest.skip("numba is not available")
    system = make_system("needle", curvature=0.8)
    rng = np.random.default_rng(3)
    base0, controls, durations = random_pieces(system, rng, 12)
    substeps = system.substeps(base0, controls, durations)
    stretch = rng.uniform(0.5, 2.0, 12)
    compiled = system.prepare(base0, controls, durations, substeps).transforms(stretch,
                                                                             derivative)
    monkeypatch.setattr(kernels, "compiled_magnus", lambda: None)  # the NumPy path
    plain = system.prepare(base0, controls, durations, substeps).transforms(stretch,
                                                                          derivative)
    assert np.allclose(compiled[0].rotation, plain[0].rotation, atol=1e-13)
    assert np.allclose(compiled[0].translation, plain[0].translation, atol=1e-13)
    if derivative:
        assert np.allclose(compiled[1], plain[1], atol=1e-10)
