//! The onboard estimator in the headless loop (`[sensors]`, issue 18): the plant's seeded sensor
//! models sampled once per controller step, the firmware's [`Estimation`] (EKF2_EN = 1) fed with
//! them, and its estimate handed to the controller in place of the true state.
//!
//! Before t = 0 the vehicle sits still at its initial pose (the plant does not step) while the
//! filter aligns and the GPS checks pass, as a PX4 user waits for "ready to arm": the pre-flight
//! lasts until the estimator reports converged with no pre-flight failure (at most
//! [`MAX_PREFLIGHT_S`]; past it the run starts anyway and the summary says so). Sensor time runs
//! on from the pre-flight, so the sensor clock at run time t is `preflight_s + t`.
//!
//! May use [`crate::physics`], [`crate::headless::scenario`], [`crate::headless::output`] and
//! `firmware` only. Frames: world NED relative to home, body FRD; SI units.

use crate::headless::output::EstimationSummary;
use crate::headless::scenario::Scenario;
use crate::physics::plant::Plant;
use crate::physics::sensors::{SensorSuite, Truth, PX4_HOME_LAT_LON_DEG};
use firmware::estimation::Estimation;
use firmware::params::{ParamType, Params};
use firmware::so3::{euler_zyx, wrap_pi};
use firmware::state::VehicleState;
use firmware::Vec3;

/// Longest pre-flight wait for the estimator, s (PX4 SITL is ready after ~11 s).
pub const MAX_PREFLIGHT_S: f64 = 60.0;

/// The sensors, the filter, and the running estimate-versus-truth statistics.
pub struct Onboard {
    sensors: SensorSuite,
    est: Estimation,
    params: Params,
    /// Sensor clock at run time 0, s.
    preflight_s: f64,
    converged_at_start: bool,
    n: usize,
    sum_sq_h: f64,
    sum_sq_v: f64,
    sum_sq_rpy: [f64; 3],
    max_pos_err: f64,
    /// The estimate at every controller step (the estimator output of the determinism test).
    trace: Vec<VehicleState>,
}

/// The truth the sensors see: `state` with the plant's acceleration (zero while held).
fn truth(plant: &Plant, state: VehicleState, held: bool) -> Truth {
    Truth {
        state,
        accel_ned_m_s2: if held {
            Vec3::zeros()
        } else {
            plant.accel_ned_m_s2()
        },
        gravity_m_s2: plant.params().gravity_m_s2,
        gear_height_m: plant.gear_height_m(),
    }
}

impl Onboard {
    /// The onboard estimator of `sc` (`None` unless `sensors.ekf`), after its pre-flight at the
    /// plant's initial state, stepping every `dt_s`.
    pub fn new(sc: &Scenario, plant: &Plant, dt_s: f64, steps: usize) -> Option<Self> {
        let s = &sc.sensors;
        if !s.ekf {
            return None;
        }
        let (lat, lon) = PX4_HOME_LAT_LON_DEG;
        let cfg = s.model.model().config(s.seed, lat, lon);
        let mut params = Params::new();
        // EKF2_EN is a valid PX4 parameter with range [0, 1]: setting it cannot fail.
        let _ = params.set("EKF2_EN", 1.0, ParamType::I32);
        let sensors = SensorSuite::new(&cfg);
        if s.calibrated {
            sensors.accel_calibration().fill(&mut params);
        }
        let mut me = Self {
            sensors,
            est: Estimation::new(),
            params,
            preflight_s: 0.0,
            converged_at_start: false,
            n: 0,
            sum_sq_h: 0.0,
            sum_sq_v: 0.0,
            sum_sq_rpy: [0.0; 3],
            max_pos_err: 0.0,
            trace: Vec::with_capacity(steps + 1),
        };
        me.preflight(plant, dt_s);
        Some(me)
    }

    /// Hold the vehicle at its initial pose until the estimator is ready to arm.
    fn preflight(&mut self, plant: &Plant, dt_s: f64) {
        let x0 = VehicleState {
            vel_ned_m_s: Vec3::zeros(),
            rate_frd_rad_s: Vec3::zeros(),
            ..plant.state()
        };
        let t = truth(plant, x0, true);
        let max_steps = (MAX_PREFLIGHT_S / dt_s).ceil() as usize;
        for k in 0..max_steps {
            let now = k as f64 * dt_s;
            let raw = self.sensors.step(now, &t);
            self.est.step(&x0, &raw, &self.params, true);
            self.preflight_s = now + dt_s;
            if self.est.status().converged && self.est.preflight_fail().is_none() {
                self.converged_at_start = true;
                break;
            }
        }
    }

    /// One controller step at run time `t_s` on the plant's current state: sample the sensors,
    /// step the filter, record its error, and return the estimate the controller flies on.
    pub fn step(&mut self, t_s: f64, plant: &Plant) -> VehicleState {
        let x = plant.state();
        let raw = self
            .sensors
            .step(self.preflight_s + t_s, &truth(plant, x, false));
        self.est.step(&x, &raw, &self.params, false);
        let e = *self.est.estimate();
        let d = e.pos_ned_m - x.pos_ned_m;
        self.sum_sq_h += d.x * d.x + d.y * d.y;
        self.sum_sq_v += d.z * d.z;
        self.max_pos_err = self.max_pos_err.max(d.norm());
        let (a, b) = (euler_zyx(&e.rot_frd_to_ned), euler_zyx(&x.rot_frd_to_ned));
        for (k, s) in self.sum_sq_rpy.iter_mut().enumerate() {
            let da = wrap_pi(a[k] - b[k]);
            *s += da * da;
        }
        self.n += 1;
        self.trace.push(e);
        e
    }

    /// The estimate at every step so far.
    pub fn trace(&self) -> &[VehicleState] {
        &self.trace
    }

    /// The estimate at every step, taking it out of the run.
    pub fn into_trace(self) -> Vec<VehicleState> {
        self.trace
    }

    /// The `summary.json` block.
    pub fn summary(&self, sc: &Scenario) -> EstimationSummary {
        let n = self.n.max(1) as f64;
        let rpy = self.sum_sq_rpy.map(|s| (s / n).sqrt().to_degrees());
        EstimationSummary {
            sensor_model: sc.sensors.model.name().to_string(),
            seed: sc.sensors.seed,
            preflight_s: self.preflight_s,
            converged_at_start: self.converged_at_start,
            rms_horizontal_error_m: (self.sum_sq_h / n).sqrt(),
            rms_vertical_error_m: (self.sum_sq_v / n).sqrt(),
            max_position_error_m: self.max_pos_err,
            rms_attitude_error_deg: rpy.iter().map(|v| v * v).sum::<f64>().sqrt(),
            rms_roll_pitch_yaw_error_deg: rpy,
            accel_calibrated: sc.sensors.calibrated,
        }
    }
}
