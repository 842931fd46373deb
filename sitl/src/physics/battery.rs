//! A simple battery: 4S LiPo whose charge drains with the electrical power the rotors need.
//!
//! Current I = I_idle + I_hover (T / T_hover)^1.5 while armed (momentum theory: power ~ T^1.5);
//! open-circuit voltage falls linearly from 4.2 V to 3.5 V per cell with the state of charge, minus
//! an internal-resistance drop. `drain_factor` > 1 speeds the drain up for failsafe tests.

/// Battery model state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Battery {
    /// Capacity, mAh, > 0.
    pub capacity_mah: f64,
    /// Cells in series.
    pub cells: u8,
    /// Current at hover thrust, A.
    pub hover_current_a: f64,
    /// Current when armed at idle or disarmed electronics, A.
    pub idle_current_a: f64,
    /// Internal resistance, ohm.
    pub internal_resistance_ohm: f64,
    /// Multiplier on the drain (1 = physical).
    pub drain_factor: f64,
    consumed_mah: f64,
    current_a: f64,
}

impl Default for Battery {
    fn default() -> Self {
        Self {
            capacity_mah: 5000.0,
            cells: 4,
            hover_current_a: 14.0,
            idle_current_a: 0.4,
            internal_resistance_ohm: 0.02,
            drain_factor: 1.0,
            consumed_mah: 0.0,
            current_a: 0.0,
        }
    }
}

impl Battery {
    /// Advance by `dt_s` with total rotor thrust `thrust_n` and hover thrust `hover_thrust_n`.
    pub fn step(&mut self, dt_s: f64, thrust_n: f64, hover_thrust_n: f64) {
        let ratio = if hover_thrust_n > 0.0 {
            (thrust_n / hover_thrust_n).max(0.0)
        } else {
            0.0
        };
        self.current_a = self.idle_current_a + self.hover_current_a * ratio.powf(1.5);
        let used = self.current_a * dt_s / 3.6 * self.drain_factor;
        if used.is_finite() {
            self.consumed_mah = (self.consumed_mah + used).min(self.capacity_mah);
        }
    }

    /// The `drain_factor` with which a hovering vehicle empties a full pack in `seconds`
    /// (SIM_BAT_DRAIN); `seconds` <= 0 or not finite: 1 (physical).
    pub fn drain_factor_for_hover_time(&self, seconds: f64) -> f64 {
        if !(seconds.is_finite() && seconds > 0.0) {
            return 1.0;
        }
        let hover_a = self.idle_current_a + self.hover_current_a;
        self.capacity_mah * 3.6 / (hover_a * seconds)
    }

    /// Remaining charge, 0..1.
    pub fn remaining(&self) -> f64 {
        (1.0 - self.consumed_mah / self.capacity_mah).clamp(0.0, 1.0)
    }

    /// Terminal voltage, V.
    pub fn voltage_v(&self) -> f64 {
        let cell = 3.5 + 0.7 * self.remaining();
        (f64::from(self.cells) * cell - self.current_a * self.internal_resistance_ohm).max(0.0)
    }

    /// Current drawn, A.
    pub fn current_a(&self) -> f64 {
        self.current_a
    }

    /// Charge consumed, mAh.
    pub fn consumed_mah(&self) -> f64 {
        self.consumed_mah
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drains_with_thrust() {
        let mut b = Battery::default();
        assert_eq!(b.remaining(), 1.0);
        b.step(60.0, 14.7, 14.7);
        let one_min = 1.0 - b.remaining();
        // 14.4 A for a minute of a 5 Ah pack: 0.24 Ah = 4.8 %.
        assert!((one_min - 0.048).abs() < 1e-3, "{one_min}");
        let mut c = Battery::default();
        c.step(60.0, 0.0, 14.7);
        assert!(c.remaining() > b.remaining());
        assert!(b.voltage_v() < 16.8 && b.voltage_v() > 14.0);
    }
}
