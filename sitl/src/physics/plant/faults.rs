//! True rotor failures of the plant (what `MAV_CMD_INJECT_FAILURE` with `FAILURE_UNIT_SYSTEM_MOTOR`
//! breaks): a rotor off, stuck at its speed, or slow (half thrust).
//!
//! Owns [`RotorFault`] and the map from a rotor's speed command to the speed the faulty motor
//! really targets. The plant's rotor speeds are the true ones, so an ESC reading
//! ([`Plant::rotor_speeds_rad_s`]) shows the fault: the firmware can learn it from the speed not
//! following the command. May use `firmware` (rotor count) only.
//!
//! - `Off`: the ESC stops driving the motor; it spins down to 0 rad/s through the motor lag.
//! - `Stuck`: the speed is frozen at the true speed at the time of the fault.
//! - `Slow`: the motor reaches only `w_cmd / sqrt(2)` of the (clamped) command: half the thrust
//!   `c_T w^2` and half the drag torque.
//! - `Healthy`: the command clamped to `[omega_min, omega_max]`.

use firmware::airframe::MAX_ROTORS;

use super::params::PlantError;
use super::Plant;

/// The true state of one rotor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RotorFault {
    /// Follows its command.
    #[default]
    Healthy,
    /// Not driven: spins down to 0 rad/s (no thrust, no torque).
    Off,
    /// Frozen at the speed it had when the fault was set.
    Stuck,
    /// Half thrust: reaches `1/sqrt(2)` of the commanded speed.
    Slow,
}

impl Plant {
    /// Sets the true state of rotor `rotor` (0-based motor index, < the rotor count); the plant is
    /// unchanged on error ([`PlantError::RotorIndex`]). `Stuck` freezes the rotor at its current
    /// true speed; `Healthy` restores it (it follows its command from the next step).
    pub fn set_rotor_fault(&mut self, rotor: usize, f: RotorFault) -> Result<(), PlantError> {
        if rotor >= self.params.airframe.rotor_count() {
            return Err(PlantError::RotorIndex);
        }
        if f == RotorFault::Stuck && self.rotor_faults[rotor] != RotorFault::Stuck {
            self.stuck_speed_rad_s[rotor] = self.omega_rad_s[rotor];
        }
        self.rotor_faults[rotor] = f;
        Ok(())
    }

    /// The true state of every rotor slot (slots at and beyond the rotor count are `Healthy`).
    pub fn rotor_faults(&self) -> [RotorFault; MAX_ROTORS] {
        self.rotor_faults
    }

    /// The speeds the motors target for the clamped commands `clamped` (rad/s) given the faults.
    pub(super) fn faulty_targets(&self, mut clamped: [f64; MAX_ROTORS]) -> [f64; MAX_ROTORS] {
        for (i, w) in clamped.iter_mut().enumerate() {
            match self.rotor_faults[i] {
                RotorFault::Healthy => {}
                RotorFault::Off => *w = 0.0,
                RotorFault::Stuck => *w = self.stuck_speed_rad_s[i],
                RotorFault::Slow => *w *= core::f64::consts::FRAC_1_SQRT_2,
            }
        }
        clamped
    }

    /// True speeds `w` (rad/s) clamped into the speed limits after a parameter change: a healthy
    /// rotor into `[omega_min, omega_max]`, a failed one into `[0, omega_max]`.
    pub(super) fn clamp_true_speeds(&self, mut w: [f64; MAX_ROTORS]) -> [f64; MAX_ROTORS] {
        let (lo, hi) = (
            self.params.airframe.omega_min_rad_s,
            self.params.airframe.omega_max_rad_s,
        );
        for (i, wi) in w.iter_mut().enumerate() {
            let lo_i = if self.rotor_faults[i] == RotorFault::Healthy {
                lo
            } else {
                0.0
            };
            *wi = if wi.is_finite() {
                wi.clamp(lo_i, hi)
            } else {
                lo_i
            };
        }
        w
    }
}
