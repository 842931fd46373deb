//! Scenario validation: [`Scenario::validate`] rejects values no run could use, naming the key,
//! and the per-value checks shared with the airframe files.
//!
//! May use the siblings [`super::schema`], [`super::error`] and [`super::airframe_file`] (to
//! resolve airframes), and `firmware` only.

use super::error::ScenarioError;
use super::schema::Scenario;

type Check = Result<(), ScenarioError>;

pub(super) fn finite(key: &str, v: f64) -> Check {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            key,
            format!("must be finite, got {v}"),
        ))
    }
}

pub(super) fn positive(key: &str, v: f64) -> Check {
    finite(key, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(key, format!("must be > 0, got {v}")))
    }
}

pub(super) fn non_negative(key: &str, v: f64) -> Check {
    finite(key, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::invalid(
            key,
            format!("must be >= 0, got {v}"),
        ))
    }
}

pub(super) fn each(key: &str, v: &[f64; 3], check: fn(&str, f64) -> Check) -> Check {
    for (i, x) in v.iter().enumerate() {
        check(&format!("{key}[{i}]"), *x)?;
    }
    Ok(())
}

/// Principal inertias: each > 0 and each no larger than the sum of the other two (any real body).
pub(super) fn inertia(key: &str, j: &[f64; 3]) -> Check {
    each(key, j, positive)?;
    let sum: f64 = j.iter().sum();
    for (i, x) in j.iter().enumerate() {
        let others = sum - x;
        if *x > others * (1.0 + 1e-9) {
            return Err(ScenarioError::invalid(
                format!("{key}[{i}]"),
                format!(
                    "= {x} exceeds the sum of the other two principal inertias ({others}); \
                     no rigid body has such an inertia"
                ),
            ));
        }
    }
    Ok(())
}

impl Scenario {
    /// Reject values no run could use, naming the key: non-finite numbers, non-positive mass,
    /// inertia, durations, rates, pole; rates that do not divide; order 0; unknown airframes;
    /// an initial position inside the ground or ceiling.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        positive("duration_s", self.duration_s)?;

        let v = &self.vehicle;
        positive("vehicle.mass_kg", v.mass_kg)?;
        inertia("vehicle.inertia_kgm2", &v.inertia_kgm2)?;
        let nominal = self.vehicle_airframe()?;

        let p = &self.plant;
        if let Some(m) = p.mass_kg {
            positive("plant.mass_kg", m)?;
        }
        if let Some(j) = &p.inertia_kgm2 {
            inertia("plant.inertia_kgm2", j)?;
        }
        let real = self.plant_airframe()?;
        if real.rotor_count() != nominal.rotor_count() && !p.ideal_actuators {
            return Err(ScenarioError::invalid(
                "plant.airframe",
                format!(
                    "has {} rotors but vehicle.airframe has {}; the controller's rotor commands \
                     drive the plant's rotors one to one (or set plant.ideal_actuators = true)",
                    real.rotor_count(),
                    nominal.rotor_count()
                ),
            ));
        }
        each("plant.force_ned_n", &p.force_ned_n, finite)?;
        each("plant.torque_frd_nm", &p.torque_frd_nm, finite)?;
        non_negative("plant.motor_time_constant_s", p.motor_time_constant_s)?;
        each(
            "plant.initial_position_error_ned_m",
            &p.initial_position_error_ned_m,
            finite,
        )?;
        each(
            "plant.initial_attitude_error_axis",
            &p.initial_attitude_error_axis,
            finite,
        )?;
        finite(
            "plant.initial_attitude_error_deg",
            p.initial_attitude_error_deg,
        )?;
        if p.initial_attitude_error_deg != 0.0
            && p.initial_attitude_error_axis.iter().all(|x| *x == 0.0)
        {
            return Err(ScenarioError::invalid(
                "plant.initial_attitude_error_axis",
                "must not be [0, 0, 0] when plant.initial_attitude_error_deg is not 0",
            ));
        }

        let c = &self.controller;
        if c.rate_hz == 0 {
            return Err(ScenarioError::invalid(
                "controller.rate_hz",
                "must be > 0, got 0",
            ));
        }
        if p.physics_rate_hz == 0 || !p.physics_rate_hz.is_multiple_of(c.rate_hz) {
            return Err(ScenarioError::invalid(
                "plant.physics_rate_hz",
                format!(
                    "must be a positive integer multiple of controller.rate_hz ({}), got {}",
                    c.rate_hz, p.physics_rate_hz
                ),
            ));
        }
        each("controller.kp", &c.kp, non_negative)?;
        each("controller.kv", &c.kv, non_negative)?;
        each("controller.kr", &c.kr, non_negative)?;
        each("controller.kw", &c.kw, non_negative)?;

        let e = &self.estimator;
        if e.order == 0 {
            return Err(ScenarioError::invalid(
                "estimator.order",
                "must be >= 1, got 0",
            ));
        }
        positive("estimator.pole", e.pole)?;
        if e.order as usize > firmware::control::estimator::MAX_ORDER {
            return Err(ScenarioError::invalid(
                "estimator.order",
                format!(
                    "must be <= {}, got {}",
                    firmware::control::estimator::MAX_ORDER,
                    e.order
                ),
            ));
        }
        if e.pole * self.controller_dt_s() >= 2.0 {
            return Err(ScenarioError::invalid(
                "estimator.pole",
                format!(
                    "must be < 2 controller.rate_hz = {} rad/s (the discrete recursion is \
                     unstable beyond), got {}",
                    2.0 / self.controller_dt_s(),
                    e.pole
                ),
            ));
        }

        let t = &self.trajectory;
        each("trajectory.start_ned_m", &t.start_ned_m, finite)?;
        each("trajectory.end_ned_m", &t.end_ned_m, finite)?;
        finite("trajectory.start_yaw_deg", t.start_yaw_deg)?;
        finite("trajectory.end_yaw_deg", t.end_yaw_deg)?;
        positive("trajectory.duration_s", t.duration_s)?;

        let env = &self.environment;
        let z0 = t.start_ned_m[2] + p.initial_position_error_ned_m[2];
        if let Some(zc) = env.ceiling_ned_m {
            finite("environment.ceiling_ned_m", zc)?;
            if env.ground && zc >= 0.0 {
                return Err(ScenarioError::invalid(
                    "environment.ceiling_ned_m",
                    format!("must be < 0 (above the ground plane z = 0), got {zc}"),
                ));
            }
            if z0 < zc {
                return Err(ScenarioError::invalid(
                    "trajectory.start_ned_m",
                    format!(
                        "puts the vehicle above the ceiling (initial z = {z0} m < \
                         environment.ceiling_ned_m = {zc} m; NED z is down)"
                    ),
                ));
            }
        }
        if env.ground && z0 > 0.0 {
            return Err(ScenarioError::invalid(
                "trajectory.start_ned_m",
                format!(
                    "puts the vehicle below the ground (initial z = {z0} m > 0 with \
                     environment.ground = true; NED z is down, altitude = -z)"
                ),
            ));
        }
        non_negative("plant.landing_gear_height_m", p.landing_gear_height_m)?;
        non_negative("plant.top_height_m", p.top_height_m)?;
        if env.ground && z0 + p.landing_gear_height_m > 1e-9 {
            return Err(ScenarioError::invalid(
                "trajectory.start_ned_m",
                format!(
                    "puts the landing gear below the ground (initial z = {z0} m plus \
                     plant.landing_gear_height_m = {} m > 0; NED z is down)",
                    p.landing_gear_height_m
                ),
            ));
        }
        self.validate_environment_extras(z0)?;
        self.validate_disturbance()?;
        self.validate_sensors()?;

        let o = &self.output;
        if o.record_rate_hz == 0 || !c.rate_hz.is_multiple_of(o.record_rate_hz) {
            return Err(ScenarioError::invalid(
                "output.record_rate_hz",
                format!(
                    "must be a positive divisor of controller.rate_hz ({}), got {}",
                    c.rate_hz, o.record_rate_hz
                ),
            ));
        }
        Ok(())
    }

    /// Boxes, rotor-effect parameters, friction; the start inside a box; ideal actuators with
    /// rotor effects.
    fn validate_environment_extras(&self, z0: f64) -> Check {
        let env = &self.environment;
        for (i, b) in env.boxes.iter().enumerate() {
            let key = format!("environment.box[{i}]");
            each(&format!("{key}.min_ned_m"), &b.min_ned_m, finite)?;
            each(&format!("{key}.max_ned_m"), &b.max_ned_m, finite)?;
            for k in 0..3 {
                if b.max_ned_m[k] <= b.min_ned_m[k] {
                    return Err(ScenarioError::invalid(
                        format!("{key}.max_ned_m[{k}]"),
                        format!(
                            "must be > {key}.min_ned_m[{k}] ({}), got {}",
                            b.min_ned_m[k], b.max_ned_m[k]
                        ),
                    ));
                }
            }
            let t = &self.trajectory;
            let p = &self.plant;
            let start = [
                t.start_ned_m[0] + p.initial_position_error_ned_m[0],
                t.start_ned_m[1] + p.initial_position_error_ned_m[1],
                z0,
            ];
            if (0..3).all(|k| start[k] > b.min_ned_m[k] && start[k] < b.max_ned_m[k]) {
                return Err(ScenarioError::invalid(
                    "trajectory.start_ned_m",
                    format!("puts the vehicle inside {key} (initial position {start:?})"),
                ));
            }
        }
        if let Some(r) = env.rotor_radius_m {
            positive("environment.rotor_radius_m", r)?;
        }
        positive("environment.ceiling_k1", env.ceiling_k1)?;
        if let Some(k2) = env.ceiling_k2_m {
            non_negative("environment.ceiling_k2_m", k2)?;
        }
        non_negative("environment.friction_coefficient", env.friction_coefficient)?;
        let surfaces = env.ground || env.ceiling_ned_m.is_some() || !env.boxes.is_empty();
        if self.plant.ideal_actuators && env.rotor_effects && surfaces {
            return Err(ScenarioError::invalid(
                "plant.ideal_actuators",
                "= true bypasses the rotors, so the ground and ceiling effect of [environment] \
                 cannot act; set environment.rotor_effects = false (contact only) or use rotors",
            ));
        }
        Ok(())
    }
}
