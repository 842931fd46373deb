//! The error-state EKF: nominal state, error covariance, the per-step driver and the alignment.
//!
//! Formulation: Solà, "Quaternion kinematics for the error-state Kalman filter" (2017), with the
//! *global* angular error (section 5.4: q_true = Exp(dtheta) (x) q_nominal, dtheta in world NED
//! axes), states and gating as PX4 EKF2 (Riseborough's derivation, `EKF/python/ekf_derivation`).
//! Error state (16): dtheta (0..3), dv NED (3..6), dp NED (6..9), gyro bias FRD (9..12), accel
//! bias FRD (12..15), baro offset (15). `docs/estimation.md` has the equations.

use super::buffer::DelayBuffer;
use super::status::{EstimatorStatus, Innovations};
use crate::fastmath::FastNorm;
use crate::params::Params;
use crate::sensors::SensorFrame;
use crate::state::VehicleState;
use crate::{Mat3, Real, Vec3};
use nalgebra::ComplexField;
use nalgebra::{SMatrix, SVector, UnitQuaternion};

/// Number of error states.
pub const N_STATES: usize = 16;
/// Error covariance, N_STATES x N_STATES.
pub type Cov = SMatrix<Real, N_STATES, N_STATES>;
/// An error-state vector (or a measurement Jacobian row).
pub type StateVec = SVector<Real, N_STATES>;

/// Index of dtheta (world axes, rad).
pub const I_TH: usize = 0;
/// Index of dv (NED, m/s).
pub const I_V: usize = 3;
/// Index of dp (NED, m).
pub const I_P: usize = 6;
/// Index of the gyro bias (FRD, rad/s).
pub const I_BG: usize = 9;
/// Index of the accelerometer bias (FRD, m/s^2).
pub const I_BA: usize = 12;
/// Index of the baro offset (m).
pub const I_BB: usize = 15;

/// Covariance prediction period, s (PX4 EKF2_PREDICT_US = 10 ms); the nominal state follows
/// every IMU sample.
pub const PREDICT_PERIOD_S: Real = 0.01;
/// Tilt alignment: accelerometer averaged over this long at rest, s.
pub const TILT_ALIGN_S: Real = 0.5;
/// GPS checks must pass this long before the GPS is used (PX4: 10 s).
pub const GPS_CHECK_PASS_S: Real = 10.0;
/// A sensor rejected (or silent) this long is reset to when it is accepted again (PX4
/// `reset_timeout_max`: 7 s; 5 s here, the horizontal no-aiding timeout EKF2_NOAID_TOUT).
pub const RESET_TIMEOUT_S: Real = 5.0;
/// Without horizontal aiding this long the horizontal position is no longer valid (EKF2_NOAID_TOUT).
pub const NOAID_TIMEOUT_S: Real = 5.0;
/// Invalid IMU samples in a row replaced by the last valid one (50 ms at 1 kHz).
pub const MAX_IMU_HOLD: u32 = 50;
/// Baro offset random walk: noise of its rate of change, m/s (PX4 convention, `predict`).
pub const BARO_OFFSET_NOISE: Real = 0.01;

/// The nominal (full) state.
#[derive(Clone, Copy, Debug)]
pub struct Nominal {
    /// Attitude, FRD body to NED world.
    pub q: UnitQuaternion<Real>,
    /// Velocity, NED, m/s.
    pub vel_ned_m_s: Vec3,
    /// Position relative to home, NED, m.
    pub pos_ned_m: Vec3,
    /// Gyro bias, FRD, rad/s (measured = true + bias).
    pub gyro_bias_rad_s: Vec3,
    /// Accelerometer bias, FRD, m/s^2 (measured = true + bias).
    pub accel_bias_m_s2: Vec3,
    /// Baro offset: baro altitude minus true altitude, m.
    pub baro_offset_m: Real,
}

impl Nominal {
    /// Level, at home, at rest, no biases (a `const`: `Ekf::new`).
    pub const NEW: Self = Self {
        q: UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0)),
        vel_ned_m_s: crate::const_zeros(),
        pos_ned_m: crate::const_zeros(),
        gyro_bias_rad_s: crate::const_zeros(),
        accel_bias_m_s2: crate::const_zeros(),
        baro_offset_m: 0.0,
    };
}

impl Default for Nominal {
    fn default() -> Self {
        Self::NEW
    }
}

/// Timers (filter time, s) and latches of the aiding logic.
#[derive(Clone, Copy, Debug)]
pub(super) struct Aiding {
    /// Filter time of the last fusion of each source (None = never).
    pub gps_pos_s: Option<Real>,
    pub gps_vel_s: Option<Real>,
    pub baro_s: Option<Real>,
    pub gps_hgt_s: Option<Real>,
    pub mag_s: Option<Real>,
    pub rng_s: Option<Real>,
    /// Filter time GPS checks started passing (None = failing now).
    pub gps_pass_since_s: Option<Real>,
    /// GPS fusion started (checks passed long enough).
    pub gps_started: bool,
    /// The last GPS sample failed the checks: bit per check (docs).
    pub gps_fail: u8,
    /// Fake-position fusion (constant position mode) active.
    pub const_pos: bool,
    /// Position held by the constant-position mode, NED, m.
    pub const_pos_ned_m: Vec3,
    /// Last fake-position fusion time.
    pub const_pos_s: Real,
    /// Last time a fake position passed its gate (or the mode was reset).
    pub const_pos_pass_s: Real,
}

impl Aiding {
    /// Nothing fused yet (a `const`: `Ekf::new`).
    pub(super) const NEW: Self = Self {
        gps_pos_s: None,
        gps_vel_s: None,
        baro_s: None,
        gps_hgt_s: None,
        mag_s: None,
        rng_s: None,
        gps_pass_since_s: None,
        gps_started: false,
        gps_fail: 0,
        const_pos: false,
        const_pos_ned_m: crate::const_zeros(),
        const_pos_s: 0.0,
        const_pos_pass_s: 0.0,
    };
}

impl Default for Aiding {
    fn default() -> Self {
        Self::NEW
    }
}

/// The filter.
#[derive(Clone, Debug)]
pub struct Ekf {
    pub(super) x: Nominal,
    pub(super) p: Cov,
    /// Filter time, s: the sum of the IMU sample intervals.
    pub(super) t_s: Real,
    /// IMU time accumulated since the last covariance prediction, s.
    pub(super) acc_dt_s: Real,
    /// Specific force rotated to NED, integrated since the last covariance prediction, m/s.
    pub(super) acc_dv_ned: Vec3,
    /// Last bias-corrected rate, FRD, rad/s.
    pub(super) rate_frd_rad_s: Vec3,
    /// Tilt alignment: accelerometer sum and time.
    pub(super) align_sum: Vec3,
    pub(super) align_t_s: Real,
    pub(super) tilt_aligned: bool,
    pub(super) yaw_aligned: bool,
    /// Last valid IMU sample and how many invalid ones it has stood in for since.
    pub(super) last_imu: Option<(crate::sensors::ImuSample, u32)>,
    /// Interval of the last IMU sample accepted, s.
    pub(super) last_dt_s: Real,
    /// Time of the last IMU sample accepted.
    pub(super) last_imu_s: Option<Real>,
    /// Earth field reference: declination from the board (rad), else EKF2_MAG_DECL.
    pub(super) decl_rad: Option<Real>,
    /// Earth field from the board, NED, gauss (latched; the 3-axis magnetometer reference).
    pub(super) mag_ref_ned: Option<Vec3>,
    pub(super) aid: Aiding,
    pub(super) buffer: DelayBuffer,
    pub(super) status: EstimatorStatus,
    pub(super) innov: Innovations,
    /// Low-passed innovations for the pre-flight checks: heading rad, horizontal vel m/s,
    /// vertical vel m/s, horizontal pos m, height m (PX4 PreFlightChecker).
    pub(super) preflight_lpf: [Real; 5],
}

impl Default for Ekf {
    fn default() -> Self {
        Self::new()
    }
}

impl Ekf {
    /// Not aligned, at home, at rest (a `const fn`: `Vehicle::empty`).
    pub const fn new() -> Self {
        Self {
            x: Nominal::NEW,
            p: crate::const_zeros(),
            t_s: 0.0,
            acc_dt_s: 0.0,
            acc_dv_ned: crate::const_zeros(),
            rate_frd_rad_s: crate::const_zeros(),
            align_sum: crate::const_zeros(),
            align_t_s: 0.0,
            tilt_aligned: false,
            yaw_aligned: false,
            last_imu: None,
            last_dt_s: 0.0,
            last_imu_s: None,
            decl_rad: None,
            mag_ref_ned: None,
            aid: Aiding::NEW,
            buffer: DelayBuffer::new(),
            status: EstimatorStatus::NEW,
            innov: Innovations::NEW,
            preflight_lpf: [0.0; 5],
        }
    }

    /// One control step: predict with the IMU sample (if any), fuse the other samples. `landed`
    /// (the commander's land detector) selects the constant-position noise when not aided.
    ///
    /// Out of line: inlined into the step (whole-program LTO, docs/embedded.md "Flash") its
    /// ~4 kB frame joined the stack of every step, EKF on or off.
    #[inline(never)]
    pub fn update(&mut self, frame: &SensorFrame, p: &Params, landed: bool) {
        if let Some(r) = frame.mag_ref_ned_gauss {
            if r.iter().all(|c| c.is_finite()) && r.xy().fast_norm() > 1e-3 {
                self.decl_rad = Some(crate::fastmath::atan2(r.y, r.x));
                self.mag_ref_ned = Some(r);
            }
        }
        let Some(imu) = self.imu_or_hold(frame.imu) else {
            self.update_status();
            return;
        };
        if !self.tilt_aligned {
            self.align(&imu, p);
            self.update_status();
            return;
        }
        self.predict_nominal(&imu);
        if self.acc_dt_s >= PREDICT_PERIOD_S - 1e-6 {
            self.predict_covariance(p);
            self.buffer
                .push(self.t_s, &self.x.pos_ned_m, &self.x.vel_ned_m_s);
        }
        if !self.yaw_aligned {
            if let Some(m) = frame.mag {
                self.align_yaw(&m, p);
            }
        }
        if let Some(m) = frame.mag {
            self.fuse_mag(&m, p, landed);
        }
        if let Some(g) = frame.gps {
            self.fuse_gps(&g, p);
        }
        if let Some(b) = frame.baro {
            self.fuse_baro(&b, p);
        }
        if let Some(r) = frame.range {
            self.fuse_range(&r, p);
        }
        self.fuse_const_pos(landed);
        self.update_status();
    }

    /// Tilt from the averaged accelerometer (specific force at rest = -g R^T e3), then the
    /// initial covariance (PX4 EKF2 initialisation).
    fn align(&mut self, imu: &crate::sensors::ImuSample, p: &Params) {
        self.t_s += imu.dt_s;
        self.last_dt_s = imu.dt_s;
        self.last_imu_s = Some(self.t_s);
        self.align_sum += imu.accel_frd_m_s2 * imu.dt_s;
        self.align_t_s += imu.dt_s;
        if self.align_t_s < TILT_ALIGN_S {
            return;
        }
        let f = self.align_sum / self.align_t_s;
        self.align_sum = Vec3::zeros();
        self.align_t_s = 0.0;
        let g = f.fast_norm();
        if !(g > 0.8 * crate::GRAVITY_M_S2 && g < 1.2 * crate::GRAVITY_M_S2) {
            return; // moving or bad accelerometer: try again
        }
        let roll = crate::fastmath::atan2(-f.y, -f.z);
        let pitch = crate::fastmath::atan2(f.x, crate::fastmath::sqrt_cold(f.y * f.y + f.z * f.z));
        self.x = Nominal {
            q: crate::so3::quat_from_roll_pitch(roll, pitch),
            ..Nominal::default()
        };
        let mut d = StateVec::zeros();
        let set = |d: &mut StateVec, i: usize, n: usize, v: Real| {
            for k in i..i + n {
                d[k] = v;
            }
        };
        set(&mut d, I_TH, 2, 0.1 * 0.1);
        d[I_TH + 2] = 1.0; // heading unknown until the mag aligns it
        set(&mut d, I_V, 3, 0.5 * 0.5);
        set(&mut d, I_P, 2, 0.5 * 0.5);
        d[I_P + 2] = p.ekf2_baro_noise_m().powi(2);
        set(&mut d, I_BG, 3, 0.1 * 0.1); // EKF2_GBIAS_INIT 0.1 rad/s
        set(&mut d, I_BA, 3, 0.2 * 0.2); // EKF2_ABIAS_INIT 0.2 m/s^2
        d[I_BB] = p.ekf2_baro_noise_m().powi(2);
        self.p = Cov::from_diagonal(&d);
        self.tilt_aligned = true;
        self.acc_dt_s = 0.0;
        self.acc_dv_ned = Vec3::zeros();
        self.aid.const_pos = true;
        self.aid.const_pos_ned_m = self.x.pos_ned_m;
        self.aid.const_pos_pass_s = self.t_s;
        self.buffer
            .push(self.t_s, &self.x.pos_ned_m, &self.x.vel_ned_m_s);
    }

    /// The sample to integrate: `imu` if valid; an invalid one (non-finite, out of range) is
    /// replaced by the last valid sample for up to [`MAX_IMU_HOLD`] steps (a glitch must not
    /// stop the integration of a moving vehicle); `None` when there is nothing to integrate.
    fn imu_or_hold(
        &mut self,
        imu: Option<crate::sensors::ImuSample>,
    ) -> Option<crate::sensors::ImuSample> {
        let imu = imu?;
        if super::predict::imu_valid(&imu) {
            self.last_imu = Some((imu, 0));
            return Some(imu);
        }
        match self.last_imu.as_mut() {
            Some((last, held)) if *held < MAX_IMU_HOLD => {
                *held += 1;
                Some(*last)
            }
            _ => None,
        }
    }

    /// Declination in use, rad.
    pub(super) fn declination_rad(&self, p: &Params) -> Real {
        self.decl_rad.unwrap_or(p.ekf2_mag_decl_rad())
    }

    /// Rotation of the nominal attitude.
    pub(super) fn rot(&self) -> Mat3 {
        *self.x.q.to_rotation_matrix().matrix()
    }

    /// The estimate as the controller sees it (rate: gyro minus its bias).
    pub fn state(&self) -> VehicleState {
        VehicleState {
            pos_ned_m: self.x.pos_ned_m,
            vel_ned_m_s: self.x.vel_ned_m_s,
            rot_frd_to_ned: self.rot(),
            rate_frd_rad_s: self.rate_frd_rad_s,
        }
    }

    /// The nominal state (biases, baro offset), for logs and tests.
    pub fn nominal(&self) -> &Nominal {
        &self.x
    }

    /// The error covariance (16 x 16, index constants `I_*`).
    pub fn covariance(&self) -> &Cov {
        &self.p
    }

    /// Health and test ratios.
    pub fn status(&self) -> &EstimatorStatus {
        &self.status
    }

    /// Tilt aligned.
    pub fn tilt_aligned(&self) -> bool {
        self.tilt_aligned
    }

    /// Heading aligned.
    pub fn yaw_aligned(&self) -> bool {
        self.yaw_aligned
    }

    /// GPS fusion started and fused within the no-aiding timeout: the horizontal position is aided.
    pub fn horizontal_aided(&self) -> bool {
        self.aid.gps_started
            && self
                .aid
                .gps_pos_s
                .is_some_and(|t| self.t_s - t < NOAID_TIMEOUT_S)
    }

    /// Filter time, s (sum of the IMU intervals).
    pub fn time_s(&self) -> Real {
        self.t_s
    }
}
