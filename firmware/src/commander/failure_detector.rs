//! PX4-like failure detector: motor failure from ESC telemetry (a rotor's measured speed not
//! following its command) and attitude failure (roll past FD_FAIL_R or pitch past FD_FAIL_P for
//! FD_FAIL_R_TTRI / FD_FAIL_P_TTRI). It only detects; `firmware::vehicle::Vehicle` acts (masks the
//! rotor, terminates or disarms) and the decisions are in `docs/failure-detection.md`.
//!
//! # Motor failure (PX4: `FD_ACT_EN`, `FD_ACT_MOT_THR`, `FD_ACT_MOT_TOUT`; PX4 compares the ESC
//! current with the throttle, Octolink the ESC's measured speed with the command)
//! Rotor i is *off its command* at a step when the larger of its command `c_i` (the previous
//! step's, which the measurement answers) and its measurement `m_i` is above FD_ACT_MOT_THR x
//! w_max, and `|m_i - c_i| > OCT_FD_MOT_ERR x max(c_i, m_i)`. Off its command for
//! FD_ACT_MOT_TOUT without a break: failed (latched until reboot). This catches a rotor that
//! stopped (OFF) and one that is frozen while the command moves (STUCK, once the command has moved
//! by the threshold); one at half thrust (SLOW: speed x 0.71, 29 % off) stays under the default
//! 30 % and is flown around, not removed (`docs/failure-detection.md`).
//! The motor lag of a healthy rotor (tens of ms) stays well below FD_ACT_MOT_TOUT = 100 ms.
//!
//! # Attitude failure (PX4 `FailureDetector::updateAttitudeStatus`)
//! While the attitude is controlled (armed, motors not idling): ZYX roll `|phi| > FD_FAIL_R` or
//! pitch `|theta| > FD_FAIL_P` continuously for the trigger time sets the flag (hysteresis on the
//! rising edge only, as PX4's `systemlib::Hysteresis` with `set_hysteresis_time_from(false, t)`);
//! the flag clears at once when the angle is back.

use crate::airframe::MAX_ROTORS;
use crate::fastmath::{sin_cos, sqrt};
use crate::params::Params;
use crate::{Mat3, Real};
use nalgebra::ComplexField;

/// What the detector sees at one step.
#[derive(Clone, Copy, Debug)]
pub struct FailureDetectorInput<'a> {
    /// Time, s, monotonic.
    pub now_s: Real,
    /// Attitude R_b (FRD to NED).
    pub rot_frd_to_ned: &'a Mat3,
    /// The attitude is being controlled (armed, not idling): the attitude check runs.
    pub attitude_controlled: bool,
    /// The rotor commands of the previous step, rad/s, motor order (what `measured` answers).
    pub omega_cmd_rad_s: &'a [Real; MAX_ROTORS],
    /// Measured rotor speeds (ESC telemetry), rad/s; `None`: no motor check.
    pub measured_rad_s: Option<&'a [Real; MAX_ROTORS]>,
    /// Rotors of the airframe.
    pub rotor_count: usize,
    /// The airframe's w_max, rad/s.
    pub omega_max_rad_s: Real,
    /// The vehicle is armed (motor check only while armed).
    pub armed: bool,
}

/// New findings of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FailureReport {
    /// Rotors newly declared failed at this step (bit i = rotor i).
    pub new_motor_failures: u16,
    /// The attitude failure flag rose at this step.
    pub attitude_failure: bool,
}

/// Detector state (per-rotor timers, the attitude hysteresis, the latched motor failures).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FailureDetector {
    roll_since_s: Option<Real>,
    pitch_since_s: Option<Real>,
    attitude_flag: bool,
    off_since_s: [Option<Real>; MAX_ROTORS],
    failed_mask: u16,
    /// cos FD_FAIL_R and sin FD_FAIL_P of the limits they were formed for (formed again only
    /// when a limit changes); `None` before the first attitude check.
    limit_trig: Option<LimitTrig>,
}

/// The limits of the attitude check (rad) with the cosine / sine the comparisons use.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LimitTrig {
    roll_limit_rad: Real,
    cos_roll_limit: Real,
    pitch_limit_rad: Real,
    sin_pitch_limit: Real,
}

impl LimitTrig {
    /// For `roll_limit_rad`, `pitch_limit_rad` (one `fastmath::sin_cos` each).
    fn new(roll_limit_rad: Real, pitch_limit_rad: Real) -> Self {
        Self {
            roll_limit_rad,
            cos_roll_limit: sin_cos(roll_limit_rad).1,
            pitch_limit_rad,
            sin_pitch_limit: sin_cos(pitch_limit_rad).0,
        }
    }
}

impl Default for FailureDetector {
    fn default() -> Self {
        Self::new()
    }
}

impl FailureDetector {
    /// Nothing detected (a `const fn`: `Vehicle::empty`).
    pub const fn new() -> Self {
        Self {
            roll_since_s: None,
            pitch_since_s: None,
            attitude_flag: false,
            off_since_s: [None; MAX_ROTORS],
            failed_mask: 0,
            limit_trig: None,
        }
    }

    /// Rotors declared failed so far (bit i = rotor i), latched.
    pub fn failed_motor_mask(&self) -> u16 {
        self.failed_mask
    }

    /// The attitude failure flag (roll or pitch past its limit for its trigger time).
    pub fn attitude_failure(&self) -> bool {
        self.attitude_flag
    }

    /// One step; see the module documentation. Non-finite inputs never trigger.
    pub fn update(&mut self, input: &FailureDetectorInput, p: &Params) -> FailureReport {
        let mut report = FailureReport::default();
        let now = input.now_s;
        if !now.is_finite() {
            return report;
        }

        // Attitude.
        let was = self.attitude_flag;
        if input.attitude_controlled {
            let (r_lim, p_lim) = (p.fd_fail_r_rad(), p.fd_fail_p_rad());
            let trig = match self.limit_trig {
                Some(t) if t.roll_limit_rad == r_lim && t.pitch_limit_rad == p_lim => t,
                _ => *self.limit_trig.insert(LimitTrig::new(r_lim, p_lim)),
            };
            let rot = input.rot_frd_to_ned;
            let roll_bad = roll_beyond(rot, trig.roll_limit_rad, trig.cos_roll_limit);
            let pitch_bad = pitch_beyond(rot, trig.pitch_limit_rad, trig.sin_pitch_limit);
            let roll = hysteresis(&mut self.roll_since_s, roll_bad, now, p.fd_fail_r_ttri_s());
            let pitch = hysteresis(
                &mut self.pitch_since_s,
                pitch_bad,
                now,
                p.fd_fail_p_ttri_s(),
            );
            self.attitude_flag = roll || pitch;
        } else {
            self.roll_since_s = None;
            self.pitch_since_s = None;
            self.attitude_flag = false;
        }
        report.attitude_failure = self.attitude_flag && !was;

        // Motors.
        let measured = match input.measured_rad_s {
            Some(m) if input.armed && p.fd_act_en() => m,
            _ => {
                self.off_since_s = [None; MAX_ROTORS];
                return report;
            }
        };
        let limits = MotorLimits {
            active_above_rad_s: p.fd_act_mot_thr() * input.omega_max_rad_s,
            rel_err: p.oct_fd_mot_err(),
            timeout_s: p.fd_act_mot_tout_s(),
        };
        let cmd = input.omega_cmd_rad_s;
        // A constant rotor count for quad and octo, so that the per-rotor loop unrolls (on a
        // board its loop overhead was most of the detector's cost); at opt "s" the one loop.
        #[cfg(not(octolink_size))]
        let new_failures = match input.rotor_count {
            4 => self.check_motors::<4>(cmd, measured, now, &limits),
            8 => self.check_motors::<8>(cmd, measured, now, &limits),
            n => self.check_motors_n(n, cmd, measured, now, &limits),
        };
        #[cfg(octolink_size)]
        let new_failures = self.check_motors_n(input.rotor_count, cmd, measured, now, &limits);
        report.new_motor_failures = new_failures;
        report
    }

    /// [`Self::check_motors_n`] for a constant count `N`.
    #[cfg(not(octolink_size))]
    #[inline(always)]
    fn check_motors<const N: usize>(
        &mut self,
        cmd: &[Real; MAX_ROTORS],
        measured: &[Real; MAX_ROTORS],
        now_s: Real,
        limits: &MotorLimits,
    ) -> u16 {
        self.check_motors_n(N, cmd, measured, now_s, limits)
    }

    /// The motor check of the first `n` rotors (at most [`MAX_ROTORS`]): a healthy rotor whose
    /// measured speed is off its command for the timeout is declared failed (latched). Returns
    /// the new failures (bit i = rotor i).
    #[cfg_attr(not(octolink_size), inline(always))]
    fn check_motors_n(
        &mut self,
        n: usize,
        cmd: &[Real; MAX_ROTORS],
        measured: &[Real; MAX_ROTORS],
        now_s: Real,
        limits: &MotorLimits,
    ) -> u16 {
        let mut new_failures = 0;
        let rotors = cmd.iter().zip(measured).zip(self.off_since_s.iter_mut());
        // n <= MAX_ROTORS = 12 < 16: the bit never leaves the mask.
        let mut bit: u16 = 1;
        for ((&c, &m), since) in rotors.take(n) {
            if self.failed_mask & bit == 0 {
                let off = c.is_finite() && m.is_finite() && {
                    let reference = crate::fastmath::max(c, m);
                    reference > limits.active_above_rad_s
                        && ComplexField::abs(m - c) > limits.rel_err * reference
                };
                if hysteresis(since, off, now_s, limits.timeout_s) {
                    self.failed_mask |= bit;
                    new_failures |= bit;
                }
            }
            bit <<= 1;
        }
        new_failures
    }
}

/// The motor check's parameters of this step.
struct MotorLimits {
    /// FD_ACT_MOT_THR times w_max, rad/s: a rotor is checked only above it.
    active_above_rad_s: Real,
    /// OCT_FD_MOT_ERR: largest relative error |measured - command| / max(command, measured).
    rel_err: Real,
    /// FD_ACT_MOT_TOUT, s.
    timeout_s: Real,
}

/// |ZYX roll| of `rot` > `limit_rad` (limit in [0, pi]): `|atan2(R32, R33)| > limit` without the
/// atan2, as `cos(roll) = R33 / hypot(R32, R33) < cos(limit)` (cos decreases on [0, pi]; the
/// same verdict as [`crate::so3::euler_zyx`]'s roll but within rounding at the limit itself).
/// Never at a limit >= pi (|roll| <= pi); non-finite entries: false. `cos_limit` = cos(limit).
fn roll_beyond(rot: &Mat3, limit_rad: Real, cos_limit: Real) -> bool {
    if !limit_rad.is_finite() || limit_rad >= core::f64::consts::PI as Real {
        return false;
    }
    let h = sqrt(rot.m32 * rot.m32 + rot.m33 * rot.m33);
    rot.m33 < cos_limit * h
}

/// |ZYX pitch| of `rot` > `limit_rad` (limit in [0, pi/2]): `|asin(-R31)| > limit` without the
/// asin, as `|R31| > sin(limit)` (asin increases; [`crate::so3::euler_zyx`] clamps -R31 into
/// [-1, 1] first). Never at a limit >= pi/2; non-finite entries: false. `sin_limit` = sin(limit).
fn pitch_beyond(rot: &Mat3, limit_rad: Real, sin_limit: Real) -> bool {
    if !limit_rad.is_finite() || limit_rad >= core::f64::consts::FRAC_PI_2 as Real {
        return false;
    }
    // |R31| > 1 (clamped to 1 by `euler_zyx`: pitch pi/2) is beyond too; NaN compares false.
    ComplexField::abs(rot.m31) > sin_limit
}

/// Rising-edge hysteresis: true once `bad` has held for `time_s` (`since` keeps the start).
#[cfg_attr(octolink_size, inline(never))]
fn hysteresis(since: &mut Option<Real>, bad: bool, now_s: Real, time_s: Real) -> bool {
    if !bad {
        *since = None;
        return false;
    }
    let t0 = *since.get_or_insert(now_s);
    now_s - t0 >= time_s - 1e-9
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamId;
    use crate::so3::rot_from_euler_zyx;

    fn input<'a>(
        now_s: Real,
        rot: &'a Mat3,
        cmd: &'a [Real; MAX_ROTORS],
        meas: Option<&'a [Real; MAX_ROTORS]>,
    ) -> FailureDetectorInput<'a> {
        FailureDetectorInput {
            now_s,
            rot_frd_to_ned: rot,
            attitude_controlled: true,
            omega_cmd_rad_s: cmd,
            measured_rad_s: meas,
            rotor_count: 4,
            omega_max_rad_s: 1100.0,
            armed: true,
        }
    }

    #[test]
    fn attitude_failure_after_trigger_time_only() {
        let p = Params::new();
        let mut fd = FailureDetector::new();
        let cmd = [600.0; MAX_ROTORS];
        let tilted = rot_from_euler_zyx(61f64.to_radians() as Real, 0.0, 0.0);
        let level = Mat3::identity();
        // A short excursion (0.2 s < 0.3 s) does not trigger.
        for k in 0..=20 {
            let r = fd.update(&input(k as Real * 0.01, &tilted, &cmd, None), &p);
            assert!(!r.attitude_failure);
        }
        fd.update(&input(0.21, &level, &cmd, None), &p);
        let mut fired = None;
        for k in 0..100 {
            let t = 1.0 + k as Real * 0.01;
            if fd
                .update(&input(t, &tilted, &cmd, None), &p)
                .attitude_failure
            {
                fired = Some(t);
                break;
            }
        }
        let t = fired.expect("fires");
        assert!((t - 1.3).abs() < 0.011, "fired at {t}");
        // Pitch past 60 deg too (with roll 0).
        let mut fd = FailureDetector::new();
        let pitched = rot_from_euler_zyx(0.0, -65f64.to_radians() as Real, 0.3);
        fd.update(&input(0.0, &pitched, &cmd, None), &p);
        assert!(
            fd.update(&input(0.31, &pitched, &cmd, None), &p)
                .attitude_failure
        );
    }

    #[test]
    fn attitude_limits_give_the_euler_angle_verdict() {
        // The trigonometry-free comparisons against |roll|, |pitch| of `euler_zyx` over a grid
        // of attitudes and the whole FD_FAIL_* range (60..180 deg), away from the limit itself.
        let mut checked = 0;
        for i in -36..=36 {
            for j in -18..=18 {
                let (roll, pitch) = (i as Real * 0.0873, j as Real * 0.0872);
                let rot = rot_from_euler_zyx(roll, pitch, 0.7);
                let eta = crate::so3::euler_zyx(&rot);
                for deg in [0.0, 30.0, 60.0, 75.0, 89.0, 90.0, 120.0, 179.0, 180.0] {
                    let limit = (deg as Real).to_radians();
                    let t = LimitTrig::new(limit, limit);
                    let (r, q) = (ComplexField::abs(eta.x), ComplexField::abs(eta.y));
                    if ComplexField::abs(r - limit) > 1e-4 {
                        assert_eq!(
                            roll_beyond(&rot, limit, t.cos_roll_limit),
                            r > limit,
                            "{eta} {deg}"
                        );
                        checked += 1;
                    }
                    if ComplexField::abs(q - limit) > 1e-4 {
                        assert_eq!(
                            pitch_beyond(&rot, limit, t.sin_pitch_limit),
                            q > limit,
                            "{eta} {deg}"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > 40_000, "{checked}");
        let mut nan = Mat3::identity();
        nan.m31 = Real::NAN;
        nan.m33 = Real::NAN;
        let t = LimitTrig::new(1.0, 1.0);
        assert!(!roll_beyond(&nan, 1.0, t.cos_roll_limit));
        assert!(!pitch_beyond(&nan, 1.0, t.sin_pitch_limit));
    }

    #[test]
    fn a_changed_limit_applies_at_the_next_step() {
        // The cached cos/sin of the limits follow FD_FAIL_R changes.
        let mut p = Params::new();
        let mut fd = FailureDetector::new();
        let cmd = [600.0; MAX_ROTORS];
        let tilted = rot_from_euler_zyx(70f64.to_radians() as Real, 0.0, 0.0);
        fd.update(&input(0.0, &tilted, &cmd, None), &p);
        p.set_id(ParamId::FdFailR, 80.0).unwrap();
        for k in 1..100 {
            let r = fd.update(&input(k as Real * 0.01, &tilted, &cmd, None), &p);
            assert!(!r.attitude_failure, "70 deg is within 80 deg");
        }
        p.set_id(ParamId::FdFailR, 60.0).unwrap();
        fd.update(&input(1.0, &tilted, &cmd, None), &p);
        assert!(
            fd.update(&input(1.31, &tilted, &cmd, None), &p)
                .attitude_failure
        );
    }

    #[test]
    fn stopped_rotor_is_failed_after_timeout_and_lag_is_not() {
        let p = Params::new();
        let mut fd = FailureDetector::new();
        let rot = Mat3::identity();
        let cmd = [700.0, 700.0, 700.0, 700.0, 0., 0., 0., 0., 0., 0., 0., 0.];
        // Rotor 2 stopped; rotor 0 lags for 50 ms.
        let mut meas = cmd;
        meas[2] = 0.0;
        meas[0] = 400.0;
        let dt = 0.004;
        let mut failed_at = None;
        for k in 0..100 {
            let t = k as Real * dt;
            if k as Real * dt > 0.05 {
                meas[0] = 690.0;
            }
            let r = fd.update(&input(t, &rot, &cmd, Some(&meas)), &p);
            if r.new_motor_failures != 0 {
                assert_eq!(r.new_motor_failures, 1 << 2);
                failed_at = Some(t);
            }
        }
        let t = failed_at.expect("rotor 2 detected");
        assert!((t - 0.1).abs() <= dt + 1e-9, "detected at {t}");
        assert_eq!(fd.failed_motor_mask(), 1 << 2);
        // Below FD_ACT_MOT_THR nothing is checked (idle on the ground).
        let mut fd = FailureDetector::new();
        let idle = [150.0; MAX_ROTORS];
        let zero = [0.0; MAX_ROTORS];
        for k in 0..100 {
            let r = fd.update(&input(k as Real * dt, &rot, &idle, Some(&zero)), &p);
            assert_eq!(r.new_motor_failures, 0);
        }
    }

    #[test]
    fn disabled_or_without_telemetry_never_fails_a_motor() {
        let mut p = Params::new();
        p.set_id(ParamId::FdActEn, 0.0).unwrap();
        let mut fd = FailureDetector::new();
        let rot = Mat3::identity();
        let cmd = [700.0; MAX_ROTORS];
        let zero = [0.0; MAX_ROTORS];
        let nan = [Real::NAN; MAX_ROTORS];
        for k in 0..100 {
            let t = k as Real * 0.01;
            assert_eq!(
                fd.update(&input(t, &rot, &cmd, Some(&zero)), &p),
                FailureReport::default()
            );
            let q = Params::new();
            assert_eq!(
                fd.update(&input(t, &rot, &cmd, None), &q),
                FailureReport::default()
            );
            assert_eq!(
                fd.update(&input(t, &rot, &cmd, Some(&nan)), &q),
                FailureReport::default()
            );
        }
    }
}
