//! JSON description of an airframe for `octolink airframe NAME|FILE` (contract in
//! `docs/architecture.md`): geometry per rotor, speed limits and the effectiveness matrix G
//! (4 rows [u_T, tau_x, tau_y, tau_z], one column per rotor, mapping w_i^2 to N and N m).

use firmware::airframe::Airframe;
use serde::{Deserialize, Serialize};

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
    }
}
