//! The sensor models of one SITL vehicle: built from the SITL parameters (`SIM_SENS_MODEL`,
//! `SIM_GPS_USED`, `SIM_BARO_OFF_P`, `SIM_MAG_OFFSET_*`; rebuilt when one of them changes),
//! seeded with the system id (each instance its own, reproducible noise), sampled once per tick
//! from the plant's true state before the flight software steps, with the injected sensor
//! failures applied. The samples go to the flight software as `Sensors.raw` and, the last of
//! each, to telemetry (HIGHRES_IMU, SCALED_PRESSURE, GPS_RAW_INT, ...).
//!
//! The vehicle boots accelerometer-calibrated: the CAL_ACC0_* parameters left at their defaults
//! (not in the parameter file, not given on the command line) are set to the six-point
//! calibration of its simulated IMU (`physics::sensors::calibration`), and all six are set again
//! whenever the models are rebuilt (other hardware). Zero offsets and unit scales (PARAM_SET) fly
//! it uncalibrated until the next boot. Like PX4's, the calibration is saved with the other
//! parameters that differ from the defaults.

use super::SimVehicle;
use crate::mavlink::bridge::sim_params::SimParams;
use crate::mavlink::geo::GeoOrigin;
use crate::physics::sensors::{SensorConfig, SensorModel, SensorSuite, Truth};
use firmware::params::ParamType;
use firmware::sensors::SensorFrame;
use firmware::Vec3;

/// Air density times gravity that turns `SIM_BARO_OFF_P` into an altitude, kg/(m^2 s^2) (ISA sea
/// level: 1.225 kg/m^3 x 9.80665 m/s^2; within 5 % up to 500 m AMSL).
const RHO_G: f64 = 1.225 * 9.806_65;

/// The sensor configuration the SITL parameters describe for vehicle `system_id` at `origin`.
pub fn sensor_config(sim: &SimParams, system_id: u8, origin: &GeoOrigin) -> SensorConfig {
    let model = if sim.noisy_sensors() {
        SensorModel::Px4Default
    } else {
        SensorModel::Ideal
    };
    let mut c = model.config(u64::from(system_id), origin.lat_deg, origin.lon_deg);
    c.gps.satellites = sim.gps_satellites();
    // A higher pressure reads lower: dh = -dp / (rho g).
    c.baro.offset_m = -sim.baro_offset_pa() / RHO_G;
    c.mag.hard_iron_frd_gauss = Vec3::from(sim.mag_offset_frd_gauss());
    c
}

impl SimVehicle {
    /// The sensor models.
    pub fn sensor_suite(&self) -> &SensorSuite {
        &self.sensors
    }

    /// Rebuilds the models when the SITL parameters describe another configuration (the injected
    /// faults are kept).
    pub(super) fn apply_sensor_params(&mut self) {
        let cfg = sensor_config(
            &self.bridge.sim_params,
            self.bridge.system_id,
            &self.bridge.origin,
        );
        if cfg != *self.sensors.config() {
            let faults = self.sensors.faults();
            self.sensors = SensorSuite::new(&cfg);
            self.sensors.set_faults(faults);
            for (name, value) in self.sensors.accel_calibration().params() {
                // In range for any plausible draw; a refused one keeps its previous value.
                let _ = self.vehicle.set_param(name, value, ParamType::F32);
            }
        }
    }

    /// The samples due at `now_s` of the current true state.
    pub(super) fn sense(&mut self, now_s: f64) -> SensorFrame {
        let truth = Truth {
            state: self.estimate(),
            accel_ned_m_s2: self.plant.accel_ned_m_s2(),
            gravity_m_s2: self.plant.params().gravity_m_s2,
            gear_height_m: self.plant.gear_height_m(),
        };
        let frame = self.sensors.step(now_s, &truth);
        if frame.gps.is_some() {
            self.gps_last_s = Some(now_s);
        }
        frame
    }
}
