"""The estimator in the SITL loop, over real UDP with pymavlink: a quad-x hovers in Hold, gets a
disturbance through the SITL parameters (SIM_PAYLOAD_KG = 0.3, SIM_WIND_N = 4), and its steady
position error is measured without (OCT_EST_COMP 0) and with (OCT_EST_COMP 1) compensation of the
estimated wrench. The estimate goes out as DEBUG_VECT EST_F / EST_T and NAMED_VALUE_FLOAT
EST_MASS at 10 Hz; EST_MASS must come within 1 % of the true mass.

Figures (printed, and recorded in docs/flight-stack.md): steady error without / with
compensation and their ratio (aim 100x), EST_MASS against the true mass.
"""

import math
import statistics
import time

from conftest import TRUE_STATE, mav

SPEED = 4.0
TAKEOFF_ALT_M = 2.5
QUAD_MASS_KG = 1.5  # physics::plant::presets quad-x
PAYLOAD_KG = 0.3
WIND_N_M_S = 4.0


def hover_error(c, target, settle_s: float, measure_s: float):
    """Mean 3D distance of LOCAL_POSITION_NED to `target` over `measure_s` after `settle_s`
    (simulated seconds), and the mean of the last EST_MASS / EST_F values seen."""
    c.pump(settle_s / SPEED)
    errs, masses, forces = [], [], []

    def hook(m):
        t = m.get_type()
        if t == "NAMED_VALUE_FLOAT" and m.name == "EST_MASS":
            masses.append(m.value)
        elif t == "DEBUG_VECT" and m.name == "EST_F":
            forces.append((m.x, m.y, m.z))

    c.hooks.append(hook)
    deadline = time.monotonic() + measure_s / SPEED
    while time.monotonic() < deadline:
        lp = c.recv("LOCAL_POSITION_NED", 2.0)
        errs.append(math.dist((lp.x, lp.y, lp.z), target))
    c.hooks.remove(hook)
    assert masses and forces, "no EST_MASS / EST_F while the estimator runs"
    return statistics.fmean(errs), statistics.fmean(masses[-5:]), forces[-1]


def fly_disturbed(c, name: str, value: float):
    """Hover, set `name` = value, measure without and with compensation; return the figures."""
    c.arm_and_takeoff(expect_alt=TAKEOFF_ALT_M, tol=0.3)
    lp = c.local_position()
    # Hold's target: where the takeoff ended (x, y of the spawn point, z = -takeoff altitude).
    target = (0.0, 0.0, -TAKEOFF_ALT_M)
    assert math.dist((lp.x, lp.y, lp.z), target) < 0.3, (lp.x, lp.y, lp.z)
    for p, v in (("OCT_EST_EN", 1), ("OCT_EST_COMP", 0)):
        c.param_set(p, v, mav.MAV_PARAM_TYPE_INT32)
        assert c.param_value(p) == v, p
    r = c.param_set(name, value)
    assert abs(r.param_value - value) < 1e-6, f"{name} echo {r.param_value}"
    err_off, mass_off, f_off = hover_error(c, target, settle_s=8.0, measure_s=3.0)
    c.param_set("OCT_EST_COMP", 1, mav.MAV_PARAM_TYPE_INT32)
    err_on, mass_on, f_on = hover_error(c, target, settle_s=10.0, measure_s=3.0)
    return err_off, err_on, mass_on, f_on


# LOCAL_POSITION_NED is float32: at |z| = 2.5 m one step is 2.4e-7 m; smaller errors read 0.
F32_STEP_M = 2.4e-7


def ratio_text(err_off, err_on):
    if err_on <= F32_STEP_M:
        return f"ratio > {err_off / F32_STEP_M:.0f}x (error below the float32 step of LOCAL_POSITION_NED)"
    return f"ratio {err_off / err_on:.0f}x"


def test_payload_hover_error_with_and_without_compensation(sitl_factory, client_factory):
    # On the true state: micrometre errors with the compensation are far below the EKF's noise
    # (the estimator on the EKF is measured headless, docs/estimation.md).
    s = sitl_factory(speed_factor=SPEED, params=TRUE_STATE)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    err_off, err_on, mass, f = fly_disturbed(c, "SIM_PAYLOAD_KG", PAYLOAD_KG)
    true_mass = QUAD_MASS_KG + PAYLOAD_KG
    print(f"payload +{PAYLOAD_KG} kg: steady error {err_off * 1000:.2f} mm without compensation, "
          f"{err_on * 1e6:.3f} um with ({ratio_text(err_off, err_on)}); EST_MASS {mass:.4f} kg vs {true_mass} kg "
          f"({(mass - true_mass) / true_mass * 100:+.2f} %); EST_F {f}")
    # Without compensation the payload pulls it down by about m g / k_z (0.3 * 9.81 / 9 = 0.33 m).
    assert err_off > 0.1, f"the payload did not disturb the hover: {err_off} m"
    assert abs(mass - true_mass) / true_mass < 0.01, f"EST_MASS {mass} vs {true_mass}"
    assert err_on < err_off / 100, f"compensation: {err_on} m vs {err_off} m"


def test_wind_hover_error_with_and_without_compensation(sitl_factory, client_factory):
    # On the true state: micrometre errors with the compensation are far below the EKF's noise
    # (the estimator on the EKF is measured headless, docs/estimation.md).
    s = sitl_factory(speed_factor=SPEED, params=TRUE_STATE)
    c = client_factory(s.api_pymavlink, name="api")
    c.wait_heartbeat()
    err_off, err_on, mass, f = fly_disturbed(c, "SIM_WIND_N", WIND_N_M_S)
    print(f"wind {WIND_N_M_S} m/s north: steady error {err_off * 1000:.2f} mm without compensation, "
          f"{err_on * 1e6:.3f} um with ({ratio_text(err_off, err_on)}); EST_F {f} N; EST_MASS {mass:.4f} kg")
    # Drag 0.5 rho CdA v^2 = 0.49 N north: EST_F x about +0.49 N, a steady error of ~0.08 m.
    assert 0.3 < f[0] < 0.7, f"EST_F {f}"
    assert err_off > 0.03, f"the wind did not disturb the hover: {err_off} m"
    assert err_on < err_off / 100, f"compensation: {err_on} m vs {err_off} m"
