//! Reboot and shutdown of one SITL vehicle (MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, accepted by the
//! bridge, `bridge::commands_sys`), performed after the tick's messages so the ACK is queued first.
//!
//! Reboot: the flight software restarts (`Vehicle::reboot`: new commander, estimator, no flight
//! termination; parameters and the mission kept, as PX4 keeps both in storage), the plant is put
//! back at rest at its spawn point with healthy rotors, the battery is full again, and the
//! bridge forgets its per-boot state (`Bridge::power_cycle`). The SITL parameters (SIM_*) stay
//! and are applied to the new plant. Simulation time goes on (HEARTBEAT time fields keep
//! counting); a client sees the heartbeat continue, as from a PX4 SITL that restarted quickly.
//!
//! Shutdown: the vehicle stops (no telemetry, inbound dropped); the real-time loop ends the
//! process once every vehicle in it is off, as PX4 SITL's `shutdown` ends `px4`.

use super::SimVehicle;
use crate::mavlink::bridge::commands_sys::PowerRequest;
use crate::physics::battery::Battery;
use crate::physics::plant::Plant;
use firmware::state::VehicleState;
use firmware::Vec3;

impl SimVehicle {
    /// The vehicle was shut down by MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN p1 2.
    pub fn powered_off(&self) -> bool {
        self.powered_off
    }

    /// Perform the reboot or shutdown the bridge accepted this tick, if any; true after a
    /// reboot (the state read before it is stale).
    pub(super) fn apply_power_request(&mut self) -> bool {
        match self.bridge.power_request.take() {
            Some(PowerRequest::Reboot) => {
                self.reboot();
                true
            }
            Some(PowerRequest::Shutdown) => {
                self.powered_off = true;
                false
            }
            None => false,
        }
    }

    fn reboot(&mut self) {
        self.vehicle.reboot();
        let start = VehicleState::at_rest(Vec3::new(0.0, 0.0, -self.gear_height_m));
        // The plant accepted these parameters at start, so a new one from them cannot fail;
        // if it ever did, the old plant is kept.
        if let Ok(p) = Plant::new(self.plant.params().clone(), start) {
            self.plant = p;
        }
        self.battery = Battery::default();
        self.last_output = None;
        self.bridge.power_cycle();
        // Re-apply the SITL parameters and the (now cleared) failures to the new plant.
        self.applied = (u64::MAX, u64::MAX);
    }
}
