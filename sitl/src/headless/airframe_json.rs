//! JSON description of an airframe for `octolink airframe NAME|FILE` (contract in
//! `docs/architecture.md`): geometry per rotor, speed limits and the effectiveness matrix G
//! (4 rows [u_T, tau_x, tau_y, tau_z], one column per rotor, mapping w_i^2 to N and N m).
//! Extensions (issue 13): `max_torque_frd_nm` (the torque check of
//! [`crate::headless::stability`]) and, for a preset, `vehicle` (its consistent mass, inertia,
//! motor lag, gear and drag area, [`crate::physics::plant::presets`]).

use firmware::airframe::Airframe;
use serde::{Deserialize, Serialize};

use crate::headless::stability::max_torque_frd_nm;
use crate::physics::plant::presets::preset;

/// The preset vehicle of a preset airframe, as printed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VehicleJson {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Principal inertia diag(Ixx, Iyy, Izz), body FRD, kg m^2.
    pub inertia_kgm2: [f64; 3],
    /// Motor time constant, s.
    pub motor_time_constant_s: f64,
    /// Centre of mass above the landing gear, m.
    pub landing_gear_height_m: f64,
    /// Body drag area Cd A, m^2.
    pub drag_area_m2: f64,
    /// Hover thrust over `max_thrust_n`, [0, 1].
    pub hover_thrust_fraction: f64,
}

/// One rotor as printed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RotorJson {
    /// Hub position relative to the centre of mass, body FRD, m.
    pub position_frd_m: [f64; 3],
    /// +1 counterclockwise seen from above, -1 clockwise.
    pub spin: i8,
    /// Thrust coefficient, N/(rad/s)^2.
    pub c_t: f64,
    /// Drag-torque coefficient, N m/(rad/s)^2.
    pub c_q: f64,
    /// Propeller radius, m.
    pub radius_m: f64,
}

/// The whole document printed by `octolink airframe`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AirframeJson {
    /// Preset name, the file's `name`, or the file stem.
    pub name: String,
    /// Number of rotors n.
    pub rotor_count: usize,
    /// The rotors in motor order.
    pub rotors: Vec<RotorJson>,
    /// Lowest armed rotor speed, rad/s.
    pub omega_min_rad_s: f64,
    /// Highest rotor speed, rad/s.
    pub omega_max_rad_s: f64,
    /// Thrust with every rotor at omega_max_rad_s, N.
    pub max_thrust_n: f64,
    /// G: 4 rows ([u_T, tau_x, tau_y, tau_z]) of n entries; G w^2 = wrench.
    pub effectiveness: Vec<Vec<f64>>,
    /// Most torque about each body axis FRD around mid thrust, N m (half the range).
    pub max_torque_frd_nm: [f64; 3],
    /// The preset vehicle (presets only; absent for airframe files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<VehicleJson>,
}

impl AirframeJson {
    /// Describe `airframe` under `name`.
    pub fn new(name: &str, airframe: &Airframe) -> Self {
        let n = airframe.rotor_count();
        let g = airframe.effectiveness();
        Self {
            name: name.to_string(),
            rotor_count: n,
            rotors: airframe
                .rotors()
                .iter()
                .map(|r| RotorJson {
                    position_frd_m: r.position_frd_m,
                    spin: r.spin,
                    c_t: r.c_t,
                    c_q: r.c_q,
                    radius_m: r.radius_m,
                })
                .collect(),
            omega_min_rad_s: airframe.omega_min_rad_s,
            omega_max_rad_s: airframe.omega_max_rad_s,
            max_thrust_n: airframe.max_thrust_n(),
            effectiveness: (0..4)
                .map(|i| (0..n).map(|j| g[(i, j)]).collect())
                .collect(),
            max_torque_frd_nm: max_torque_frd_nm(airframe).into(),
            vehicle: preset(name).filter(|v| v.airframe == *airframe).map(|v| {
                let p = v.plant_params();
                VehicleJson {
                    mass_kg: v.mass_kg,
                    inertia_kgm2: v.inertia_frd_kgm2.diagonal().into(),
                    motor_time_constant_s: v.motor_time_constant_s,
                    landing_gear_height_m: v.landing_gear_height_m,
                    drag_area_m2: p.drag_area_m2,
                    hover_thrust_fraction: v.mass_kg * p.gravity_m_s2 / airframe.max_thrust_n(),
                }
            }),
        }
    }

    /// Pretty JSON text.
    pub fn to_json_pretty(&self) -> String {
        // Numbers, strings and arrays only: serialization cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

/// Pretty JSON for `airframe` under `name` (what `octolink airframe` prints).
pub fn airframe_json(name: &str, airframe: &Airframe) -> String {
    AirframeJson::new(name, airframe).to_json_pretty()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octo_x_shape_and_g() {
        let a = Airframe::preset("octo-x").unwrap();
        let j = AirframeJson::new("octo-x", &a);
        assert_eq!(j.rotors.len(), 8);
        assert_eq!(j.effectiveness.len(), 4);
        assert!(j.effectiveness.iter().all(|r| r.len() == 8));
        let g = a.effectiveness();
        assert_eq!(j.effectiveness[3][0], g[(3, 0)]);
        // Rotor 1 on the +x arm spinning clockwise (spin -1).
        assert_eq!(j.rotors[0].spin, -1);
        assert!(j.rotors[0].position_frd_m[0] > 0.0);
        let v: serde_json::Value = serde_json::from_str(&j.to_json_pretty()).unwrap();
        assert_eq!(v["rotors"][0]["c_t"], a.rotors()[0].c_t);
        // The preset vehicle: the octo's own mass, not the quad's.
        assert_eq!(v["vehicle"]["mass_kg"], 2.54);
        assert!(v["max_torque_frd_nm"][0].as_f64().unwrap() > 0.0);
    }

    #[test]
    fn airframe_files_have_no_preset_vehicle() {
        let quad = AirframeJson::new("quad-x", &Airframe::quad_x());
        let v = quad.vehicle.expect("preset");
        assert_eq!(
            (v.mass_kg, v.inertia_kgm2),
            (1.5, [0.029125, 0.029125, 0.055225])
        );
        assert!((0.5..0.55).contains(&v.hover_thrust_fraction));
        let custom = AirframeJson::new("my-frame", &Airframe::quad_x());
        assert!(custom.vehicle.is_none());
        assert!(!custom.to_json_pretty().contains("\"vehicle\""));
    }
}
