//! Scenario conversion: the plant parameters, environment and airframes a scenario describes,
//! and the derived rates and periods the runner uses.
//!
//! May use the siblings [`super::schema`], [`super::error`] and [`super::airframe_file`],
//! [`crate::physics`] (plant parameters, environment) and `firmware` only.

use firmware::airframe::Airframe;
use firmware::{Mat3, Vec3};

use crate::physics::environment::{BoxSurface, Environment, RotorEffects};
use crate::physics::plant::PlantParams;

use super::airframe_file::load_airframe;
use super::error::ScenarioError;
use super::schema::{EnvironmentConfig, Scenario};

impl EnvironmentConfig {
    /// The plant's [`crate::physics::environment::Environment`] for this table.
    pub fn to_environment(&self) -> Environment {
        Environment {
            ground: self.ground,
            ceiling_ned_m: self.ceiling_ned_m,
            boxes: self
                .boxes
                .iter()
                .map(|b| BoxSurface {
                    min_ned_m: b.min_ned_m.into(),
                    max_ned_m: b.max_ned_m.into(),
                })
                .collect(),
            friction_coefficient: self.friction_coefficient,
            rotor_effects: RotorEffects {
                enabled: self.rotor_effects,
                ceiling_k1: self.ceiling_k1,
                ceiling_k2_m: self.ceiling_k2_m,
                rotor_radius_m: self.rotor_radius_m,
            },
        }
    }
}

impl Scenario {
    /// The true plant (`[plant]`, falling back to `[vehicle]`) in the world of `[environment]`:
    /// airframe, mass (kg), principal inertia (body FRD, kg m^2), motor lag (s), constant force
    /// (world NED, N) and torque (body FRD, N m), gear and top heights (m).
    pub fn plant_params(&self) -> Result<PlantParams, ScenarioError> {
        let mut params = PlantParams::new(
            self.plant_airframe()?,
            self.plant_mass_kg(),
            Mat3::from_diagonal(&Vec3::from(self.plant_inertia_kgm2())),
        );
        params.motor_time_constant_s = self.plant.motor_time_constant_s;
        params.force_ned_n = Vec3::from(self.plant.force_ned_n);
        params.torque_frd_nm = Vec3::from(self.plant.torque_frd_nm);
        params.landing_gear_height_m = self.plant.landing_gear_height_m;
        params.top_height_m = self.plant.top_height_m;
        params.environment = self.environment.to_environment();
        params.drag_area_m2 = self.plant_drag_area_m2();
        Ok(params)
    }

    /// True body drag area, m^2: `plant.drag_area_m2`, else the presets' value when
    /// `[disturbance]` moves the air, else 0.
    pub fn plant_drag_area_m2(&self) -> f64 {
        self.plant
            .drag_area_m2
            .unwrap_or(if self.disturbance.has_air() {
                crate::physics::plant::DEFAULT_DRAG_AREA_M2
            } else {
                0.0
            })
    }

    /// The nominal airframe (`vehicle.airframe`).
    pub fn vehicle_airframe(&self) -> Result<Airframe, ScenarioError> {
        load_airframe(&self.vehicle.airframe, self.base_dir.as_deref())
            .map(|(_, a)| a)
            .map_err(|e| e.in_key("vehicle.airframe"))
    }

    /// The true airframe (`plant.airframe`, else `vehicle.airframe`).
    pub fn plant_airframe(&self) -> Result<Airframe, ScenarioError> {
        match &self.plant.airframe {
            Some(spec) => load_airframe(spec, self.base_dir.as_deref())
                .map(|(_, a)| a)
                .map_err(|e| e.in_key("plant.airframe")),
            None => self.vehicle_airframe(),
        }
    }

    /// True mass, kg (`plant.mass_kg`, else `vehicle.mass_kg`).
    pub fn plant_mass_kg(&self) -> f64 {
        self.plant.mass_kg.unwrap_or(self.vehicle.mass_kg)
    }

    /// True principal inertia, kg m^2 (`plant.inertia_kgm2`, else `vehicle.inertia_kgm2`).
    pub fn plant_inertia_kgm2(&self) -> [f64; 3] {
        self.plant.inertia_kgm2.unwrap_or(self.vehicle.inertia_kgm2)
    }

    /// Physics steps per controller step (`plant.physics_rate_hz / controller.rate_hz`, >= 1).
    pub fn physics_substeps(&self) -> u32 {
        (self.plant.physics_rate_hz / self.controller.rate_hz.max(1)).max(1)
    }

    /// Controller steps per recorded row (`controller.rate_hz / output.record_rate_hz`, >= 1).
    pub fn record_decimation(&self) -> usize {
        (self.controller.rate_hz / self.output.record_rate_hz.max(1)).max(1) as usize
    }

    /// Controller period, s.
    pub fn controller_dt_s(&self) -> f64 {
        1.0 / f64::from(self.controller.rate_hz.max(1))
    }

    /// Physics period, s.
    pub fn physics_dt_s(&self) -> f64 {
        1.0 / f64::from(self.plant.physics_rate_hz.max(1))
    }

    /// `name`, or "scenario" when there is none.
    pub fn display_name(&self) -> &str {
        self.name.as_deref().unwrap_or("scenario")
    }
}
