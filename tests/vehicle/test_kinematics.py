import math

import numpy as np
import pytest

from parkzero.vehicle import VehicleParams, advance, advance_scalar, arc_samples, wrap_angle


def test_default_vehicle_matches_design():
    v = VehicleParams()
    assert v.length_m == pytest.approx(4.689)
    assert v.min_turning_radius_m == pytest.approx(2.8 / math.tan(0.75))
    assert 2.9 < v.min_turning_radius_m < 3.1


@pytest.mark.parametrize(
    "field, value",
    [
        ("wheelbase_m", 0.0),
        ("width_m", -1.0),
        ("max_steer_rad", 2.0),
        ("rear_overhang_m", float("nan")),
    ],
)
def test_invalid_vehicle_is_refused_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"vehicle.{field}"):
        VehicleParams(**{field: value})


def test_wrap_angle_range(rng):
    a = rng.uniform(-50, 50, 10_000)
    w = wrap_angle(a)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    assert np.allclose(np.cos(w), np.cos(a)) and np.allclose(np.sin(w), np.sin(a))
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    # nextafter(pi, 4) is where np.mod rounds up to 2*pi and a naive wrap returns -pi.
    edges = np.array([math.pi, 3 * math.pi, -3 * math.pi, -1e-17, np.nextafter(math.pi, 4.0)])
    w = wrap_angle(edges)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(edges), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(edges), atol=1e-12)
    assert wrap_angle(0.5) == 0.5


def test_zero_steering_drives_a_straight_line_of_length_d(rng):
    poses = np.column_stack(
        [rng.uniform(-10, 10, 500), rng.uniform(-10, 10, 500), rng.uniform(-math.pi, math.pi, 500)]
    )
    d = rng.uniform(-3, 3, 500)
    out = advance(poses, np.zeros(500), d)
    moved = out[:, :2] - poses[:, :2]
    assert np.allclose(np.hypot(moved[:, 0], moved[:, 1]), np.abs(d))
    heading = np.column_stack([np.cos(poses[:, 2]), np.sin(poses[:, 2])])
    assert np.allclose((moved * heading).sum(axis=1), d)  # along the heading, signed by gear
    assert np.allclose(wrap_angle(out[:, 2] - poses[:, 2]), 0.0)


def test_constant_steering_keeps_radius_L_over_tan_delta(rng):
    v = VehicleParams()
    for steer in (0.2, -0.5, 0.75):
        radius = v.wheelbase_m / math.tan(steer)
        pose = np.array([1.0, 2.0, 0.3])
        centre = pose[:2] + radius * np.array([-math.sin(0.3), math.cos(0.3)])
        ds = np.linspace(-8, 8, 41)
        out = advance(np.broadcast_to(pose, (41, 3)), math.tan(steer) / v.wheelbase_m, ds)
        assert np.allclose(np.hypot(*(out[:, :2] - centre).T), abs(radius))
        assert np.allclose(
            wrap_angle(out[:, 2] - 0.3 - ds * math.tan(steer) / v.wheelbase_m), 0, atol=1e-9
        )


def test_vectorised_equals_scalar_reference(rng):
    n = 2_000
    poses = np.column_stack(
        [rng.uniform(-20, 20, n), rng.uniform(-20, 20, n), rng.uniform(-4, 4, n)]
    )
    kappa = rng.uniform(-0.4, 0.4, n)
    kappa[::10] = 0.0
    d = rng.uniform(-5, 5, n)
    out = advance(poses, kappa, d)
    ref = np.array([advance_scalar(p, k, s) for p, k, s in zip(poses, kappa, d, strict=True)])
    assert np.allclose(out[:, :2], ref[:, :2], atol=1e-9)
    assert np.allclose(wrap_angle(out[:, 2] - ref[:, 2]), 0, atol=1e-9)


def test_two_half_steps_equal_one_step(rng):
    poses = np.column_stack(
        [rng.uniform(-5, 5, 100), rng.uniform(-5, 5, 100), rng.uniform(-3, 3, 100)]
    )
    kappa, d = rng.uniform(-0.3, 0.3, 100), rng.uniform(-2, 2, 100)
    once = advance(poses, kappa, d)
    twice = advance(advance(poses, kappa, d / 2), kappa, d / 2)
    assert np.allclose(once[:, :2], twice[:, :2], atol=1e-9)


def test_arc_samples_spacing_and_endpoint(rng):
    poses = np.column_stack(
        [rng.uniform(-5, 5, 50), rng.uniform(-5, 5, 50), rng.uniform(-3, 3, 50)]
    )
    kappa, d = rng.uniform(-0.35, 0.35, 50), rng.uniform(-1.6, 1.6, 50)
    samples = arc_samples(poses, kappa, d, max_spacing_m=0.1)
    assert samples.shape[1] == math.ceil(1.6 / 0.1) or samples.shape[1] == math.ceil(
        np.abs(d).max() / 0.1
    )
    assert np.allclose(samples[:, -1], advance(poses, kappa, d))
    chain = np.concatenate([poses[:, None, :2], samples[:, :, :2]], axis=1)
    steps = np.hypot(*np.moveaxis(np.diff(chain, axis=1), -1, 0))
    assert np.all(steps <= 0.1 + 1e-9)
