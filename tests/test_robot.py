"""Robot model: exact arcs against fine integration, angle wrapping, configuration checks."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from homenav.errors import InvalidParameterError
from homenav.local.robot import RobotConfig, RobotState, arc_step, step, wrap_angle


@settings(max_examples=100, deadline=None)
@given(st.floats(-3, 3), st.floats(0, 1), st.floats(-1, 1), st.floats(0.01, 1.0))
def test_arc_step_matches_fine_euler_integration(theta, v, omega, dt):
    x, y, th = 1.0, -2.0, theta
    n = 4000
    h = dt / n
    for _ in range(n):
        mid = th + omega * h / 2  # midpoint rule: second order, so 4,000 steps reach ~1e-8
        x, y, th = x + v * h * math.cos(mid), y + v * h * math.sin(mid), th + omega * h
    ax, ay, ath = arc_step(1.0, -2.0, theta, v, omega, dt)
    assert ax == pytest.approx(x, abs=1e-7) and ay == pytest.approx(y, abs=1e-7)
    assert abs(wrap_angle(ath - th)) < 1e-9


@given(st.floats(-100, 100))
def test_wrap_angle_range(a):
    w = wrap_angle(a)
    assert -math.pi <= w < math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)


def test_step_carries_command_and_straight_line():
    s = step(RobotState(0.0, 0.0, 0.0), 0.5, 0.0, 2.0)
    assert (s.x_m, s.y_m, s.theta_rad, s.v_mps, s.omega_radps) == (1.0, 0.0, 0.0, 0.5, 0.0)
    q = step(RobotState(0.0, 0.0, 0.0), 1.0, math.pi / 2, 1.0)  # quarter circle, radius 2/pi
    assert q.x_m == pytest.approx(2 / math.pi) and q.y_m == pytest.approx(2 / math.pi)


def test_defaults_are_table_3():
    rb = RobotConfig()
    assert (rb.v_max_mps, rb.accel_max_mps2, rb.dt_s, rb.v_min_mps) == (0.8, 0.8, 0.1, 0.0)
    assert rb.omega_max_radps == pytest.approx(math.radians(30))
    assert rb.angular_accel_max_radps2 == pytest.approx(math.radians(30))


def test_nan_state_refused():
    for kw in ("x_m", "y_m", "theta_rad", "v_mps", "omega_radps"):
        args = dict(x_m=0.0, y_m=0.0, theta_rad=0.0)
        args[kw] = float("nan")
        with pytest.raises(InvalidParameterError, match=kw):
            RobotState(**args)


@pytest.mark.parametrize("kwargs, what", [
    (dict(v_max_mps=0.0), "v_max_mps"), (dict(v_max_mps=-0.8), "v_max_mps"),
    (dict(v_max_mps=math.nan), "v_max_mps"), (dict(v_max_mps=math.inf), "v_max_mps"),
    (dict(v_min_mps=math.nan), "v_min_mps"), (dict(v_min_mps=1.0), "v_min_mps"),
    (dict(omega_max_radps=0.0), "omega_max_radps"), (dict(omega_max_radps=math.nan), "omega_max_radps"),
    (dict(accel_max_mps2=-1.0), "accel_max_mps2"), (dict(accel_max_mps2=math.nan), "accel_max_mps2"),
    (dict(angular_accel_max_radps2=0.0), "angular_accel_max_radps2"),
    (dict(dt_s=0.0), "dt_s"), (dict(dt_s=-0.1), "dt_s"), (dict(dt_s=math.nan), "dt_s"),
    (dict(radius_m=-0.01), "radius_m"), (dict(radius_m=math.nan), "radius_m"),
])
def test_bad_limits_are_refused_naming_the_field(kwargs, what):
    with pytest.raises(InvalidParameterError, match=what):
        RobotConfig(**kwargs)


@pytest.mark.parametrize("dt", [0.0, -0.1, math.nan, math.inf])
def test_step_refuses_a_non_positive_or_nan_dt(dt):
    with pytest.raises(InvalidParameterError, match="dt"):
        step(RobotState(0.0, 0.0, 0.0), 0.5, 0.1, dt)


def test_step_refuses_a_nan_command():
    with pytest.raises(InvalidParameterError, match="command v"):
        step(RobotState(0.0, 0.0, 0.0), math.nan, 0.1, 0.1)
    with pytest.raises(InvalidParameterError, match="command omega"):
        step(RobotState(0.0, 0.0, 0.0), 0.5, math.inf, 0.1)
