"""Actuation and odometry noise: the alpha formula's moments, exactness without noise, seeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from homenav.errors import InvalidParameterError
from homenav.local.robot import RobotConfig, RobotState, step
from homenav.perception.odometry import (
    MOTION_NOISE_PRESETS,
    MotionNoise,
    MotionNoiseConfig,
    Odometry,
    WheelEncoders,
)

ALPHAS = (0.01, 0.002, 0.004, 0.03, 0.0005, 0.001)
N = 20_000


def _draws(v: float, w: float, alphas=ALPHAS, seed: int = 0) -> np.ndarray:
    noise = MotionNoise(MotionNoiseConfig(*alphas), seed)
    return np.array([noise.execute(v, w, 0.1) for _ in range(N)])


def _check_moments(sample: np.ndarray, mean: float, var: float) -> None:
    """Mean and variance of a Gaussian sample against the formula, within 4 standard errors."""
    n = len(sample)
    assert abs(sample.mean() - mean) < 4.0 * math.sqrt(var / n)
    assert abs(sample.var(ddof=1) - var) < 4.0 * var * math.sqrt(2.0 / (n - 1))


@pytest.mark.parametrize("v, w", [(0.3, 0.0), (0.0, 1.2), (0.25, -0.8)])
def test_the_executed_velocities_have_the_alpha_formulas_moments(v, w):
    a1, a2, a3, a4, a5, a6 = ALPHAS
    d = _draws(v, w)
    var_v = a1 * v * v + a2 * w * w
    var_w = a3 * v * v + a4 * w * w
    var_g = a5 * v * v + a6 * w * w
    _check_moments(d[:, 0], v, var_v)
    _check_moments(d[:, 1], w, var_w)
    _check_moments(d[:, 2], 0.0, var_g)
    # the three perturbations are independent
    for i, j in ((0, 1), (0, 2), (1, 2)):
        assert abs(np.corrcoef(d[:, i], d[:, j])[0, 1]) < 4.0 / math.sqrt(N)


def test_each_alpha_scales_its_own_term_only():
    # alpha2 alone: the speed wobbles when turning in place, nothing else moves
    d = _draws(0.0, 1.0, (0.0, 0.01, 0.0, 0.0, 0.0, 0.0))
    _check_moments(d[:, 0], 0.0, 0.01)
    assert (d[:, 1] == 1.0).all() and (d[:, 2] == 0.0).all()
    # alpha3 alone: driving straight bends the turn rate
    d = _draws(0.5, 0.0, (0.0, 0.0, 0.02, 0.0, 0.0, 0.0))
    _check_moments(d[:, 1], 0.0, 0.02 * 0.25)
    assert (d[:, 0] == 0.5).all()


def test_zero_noise_is_exact():
    robot = RobotConfig()
    noise = MotionNoise("none", 0, robot)
    enc = WheelEncoders("none", 0)
    s_noisy = s_exact = RobotState(1.0, 2.0, 0.3)
    odo = Odometry((1.0, 2.0, 0.3))
    rng = np.random.default_rng(4)
    for _ in range(200):
        v, w = rng.uniform(0.0, 0.8), rng.uniform(-0.5, 0.5)
        s_noisy, ex = noise.step(s_noisy, v, w, 0.1)
        assert (ex.v_mps, ex.omega_radps, ex.gamma_radps) == (v, w, 0.0)
        s_exact = step(s_exact, v, w, 0.1)
        assert (s_noisy.x_m, s_noisy.y_m, s_noisy.theta_rad) == (s_exact.x_m, s_exact.y_m, s_exact.theta_rad)
        est = odo.update(*enc.measure(ex.v_mps, ex.omega_radps), 0.1)
        assert est == (s_exact.x_m, s_exact.y_m, s_exact.theta_rad)


def test_same_seed_same_result():
    def run(seed: int) -> list[tuple[float, float, float]]:
        rng = np.random.default_rng(seed)
        noise, enc = MotionNoise("typical", rng, RobotConfig()), WheelEncoders("typical", rng)
        odo, s = Odometry((0.0, 0.0, 0.0)), RobotState(0.0, 0.0, 0.0)
        out = []
        for k in range(100):
            s, ex = noise.step(s, 0.3, 0.2 * math.sin(0.1 * k), 0.1)
            out.append(odo.update(*enc.measure(ex.v_mps, ex.omega_radps), 0.1))
        return out

    assert run(3) == run(3)
    assert run(3) != run(4)


def test_latency_is_a_fifo_of_whole_control_periods():
    noise = MotionNoise(MotionNoiseConfig(latency_s=0.3), 0)
    cmds = [(0.1 * k, -0.05 * k) for k in range(1, 8)]
    out = [noise.execute(v, w, 0.1)[:2] for v, w in cmds]
    assert out == [(0.0, 0.0)] * 3 + cmds[:4]
    # 0.24 s at dt 0.1 rounds to 2 periods; reset empties the FIFO
    noise = MotionNoise(MotionNoiseConfig(latency_s=0.24), 0)
    assert [noise.execute(v, w, 0.1)[0] for v, w in cmds[:4]] == [0.0, 0.0, 0.1, 0.2]
    noise.reset()
    assert noise.execute(0.5, 0.0, 0.1)[0] == 0.0


def test_the_first_order_response_and_the_robots_bounds():
    tau, dt = 0.4, 0.1
    noise = MotionNoise(MotionNoiseConfig(tau_s=tau), 0)
    v = [noise.execute(0.5, 1.0, dt) for _ in range(20)]
    for k, ex in enumerate(v, start=1):  # a step response: 1 - exp(-t / tau) at the period ends
        assert ex.v_mps == pytest.approx(0.5 * (1.0 - math.exp(-k * dt / tau)), rel=1e-12)
        assert ex.omega_radps == pytest.approx(1.0 * (1.0 - math.exp(-k * dt / tau)), rel=1e-12)
    robot = RobotConfig(v_max_mps=0.3, omega_max_radps=0.5)
    bounded = MotionNoise("none", 0, robot)
    assert bounded.execute(0.8, -2.0, dt)[:2] == (0.3, -0.5)
    assert bounded.execute(-0.8, 2.0, dt)[:2] == (-0.3, 0.5)  # backing up is allowed, up to v_max


def test_encoder_noise_and_calibration_errors():
    sigma, b = 0.01, 0.2
    cfg = MotionNoiseConfig(wheel_separation_m=b, encoder_sigma_mps=sigma)
    enc = WheelEncoders(cfg, 1)
    m = np.array([enc.measure(0.2, 0.5) for _ in range(N)])
    # two wheels with independent white noise: v = mean of the wheels, omega = difference / b
    _check_moments(m[:, 0], 0.2, sigma * sigma / 2.0)
    _check_moments(m[:, 1], 0.5, 2.0 * sigma * sigma / (b * b))
    # fixed errors drawn once per robot scale each wheel's reading and the separation the odometry assumes
    cal = WheelEncoders(MotionNoiseConfig(wheel_scale_sigma=0.01, track_scale_sigma=0.02), 5)
    v, w = cal.measure(0.4, 0.0)
    assert v == pytest.approx(0.2 * (cal.left_scale + cal.right_scale))
    assert w == pytest.approx(0.4 * (cal.right_scale - cal.left_scale) / (0.16 * cal.track_scale))
    assert cal.measure(0.4, 0.0) == (v, w)  # no white noise: the same every period
    cfg = MotionNoiseConfig(wheel_scale_sigma=0.01, track_scale_sigma=0.02)
    scales = np.array([[e.left_scale, e.right_scale, e.track_scale]
                       for e in (WheelEncoders(cfg, s) for s in range(2000))])
    assert scales[:, :2].std() == pytest.approx(0.01, rel=0.1)
    assert scales[:, 2].std() == pytest.approx(0.02, rel=0.1)


def test_dead_reckoning_drifts_with_the_typical_noise_and_much_less_with_low():
    def final_error(preset: str, seed: int, seconds: float) -> float:
        rng = np.random.default_rng(seed)
        noise, enc = MotionNoise(preset, rng, RobotConfig()), WheelEncoders(preset, rng)
        s, odo = RobotState(0.0, 0.0, 0.0), Odometry((0.0, 0.0, 0.0))
        for k in range(int(round(seconds / 0.1))):
            s, ex = noise.step(s, 0.25, 0.4 * math.sin(0.05 * k), 0.1)
            est = odo.update(*enc.measure(ex.v_mps, ex.omega_radps), 0.1)
        return math.hypot(est[0] - s.x_m, est[1] - s.y_m)

    early = np.mean([final_error("typical", s, 10.0) for s in range(20)])
    late = np.mean([final_error("typical", s, 60.0) for s in range(20)])
    low = np.mean([final_error("low", s, 60.0) for s in range(20)])
    assert late > 3.0 * early and late > 0.05
    assert low < 0.5 * late


def test_presets():
    assert set(MOTION_NOISE_PRESETS) == {"none", "low", "typical"}
    for name, cfg in MOTION_NOISE_PRESETS.items():
        assert cfg.name == name and MotionNoiseConfig.preset(name) == cfg
    none = MotionNoiseConfig.preset("none")
    assert none.alphas == (0.0,) * 6 and none.latency_s == none.tau_s == 0.0
    typical = MotionNoiseConfig.preset("typical")
    assert typical.alphas == (0.01, 1e-4, 0.0025, 0.01, 1e-4, 1e-4) and typical.wheel_separation_m == 0.16
    low = MotionNoiseConfig.preset("low")
    assert all(lo <= ty for lo, ty in zip(low.alphas, typical.alphas, strict=True))
    assert MotionNoiseConfig.preset("typical", latency_s=0.0).latency_s == 0.0


@pytest.mark.parametrize("make, match", [
    (lambda: MotionNoiseConfig(alpha1=-0.1), "alpha1"),
    (lambda: MotionNoiseConfig(alpha6=2.0), "alpha6"),
    (lambda: MotionNoiseConfig(latency_s=1.5), "latency_s"),
    (lambda: MotionNoiseConfig(tau_s=math.nan), "tau_s"),
    (lambda: MotionNoiseConfig(wheel_separation_m=0.0), "wheel_separation_m"),
    (lambda: MotionNoiseConfig(encoder_sigma_mps=-1.0), "encoder_sigma_mps"),
    (lambda: MotionNoiseConfig.preset("bumpy"), "valid motion noise preset names: low, none, typical"),
    (lambda: MotionNoiseConfig.preset("low", alpha7=0.1), "no field 'alpha7'"),
    (lambda: MotionNoise("none", 0).execute(math.nan, 0.0, 0.1), "cmd_v"),
    (lambda: MotionNoise("none", 0).execute(0.1, math.inf, 0.1), "cmd_w"),
    (lambda: MotionNoise("none", 0).execute(0.1, 0.0, 0.0), "dt"),
    (lambda: MotionNoise("none", 0, robot="fast"), "robot"),
    (lambda: MotionNoise(0.1, 0), "config"),
    (lambda: WheelEncoders("none", 0).measure(math.nan, 0.0), "v_mps"),
    (lambda: Odometry((0.0, math.nan, 0.0)), "start_pose"),
    (lambda: Odometry((0.0, 0.0, 0.0)).update(0.1, 0.0, -0.1), "dt"),
])
def test_bad_input_names_the_field(make, match):
    with pytest.raises(InvalidParameterError, match=match):
        make()
