//! The run plots [`PLOT_FILES`] (and [`ENVIRONMENT_PLOT_FILE`] for runs with an environment):
//! the recorder's output rows turned into [`Chart`]s and drawn by [`crate::headless::plot`].
//!
//! May use the siblings [`super::recorder`], [`super::row`] and [`super::OutputError`], and
//! [`crate::headless::plot`] only.

use std::path::{Path, PathBuf};

use crate::headless::plot::{draw_figure, ensure_font, Chart, Line, PANEL_STYLE};

use super::recorder::Recorder;
use super::row::Row;
use super::OutputError;

/// Extra plot [`Recorder::write_plots`] writes when the rows carry [`super::EnvSample`]s: per-rotor
/// ground/ceiling-effect gains and the effect's thrust and moment.
pub const ENVIRONMENT_PLOT_FILE: &str = "ground_effect.png";

/// File names [`Recorder::write_plots`] writes, in order.
pub const PLOT_FILES: [&str; 9] = [
    "position.png",
    "position_error.png",
    "velocity_error.png",
    "attitude_error.png",
    "angular_velocity_error.png",
    "thrust.png",
    "torque.png",
    "rotor_speeds.png",
    "estimated_wrench.png",
];

impl Recorder {
    pub fn write_plots(&self, dir: impl AsRef<Path>) -> Result<Vec<PathBuf>, OutputError> {
        let dir = dir.as_ref();
        let rows: Vec<&Row> = self.output_rows().collect();
        if rows.is_empty() {
            return Err(OutputError::NoSamples);
        }
        ensure_font().map_err(|e| OutputError::Plot {
            path: dir.to_path_buf(),
            message: e.to_string(),
        })?;
        let t: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
        let xyz = |f: fn(&Row) -> [f64; 3], names: [&str; 3]| -> Vec<Series> {
            (0..3)
                .map(|k| Series {
                    label: names[k].to_string(),
                    values: rows.iter().map(|r| f(r)[k]).collect(),
                })
                .collect()
        };
        const NED: [&str; 3] = ["x (north)", "y (east)", "z (down)"];
        const FRD: [&str; 3] = ["x (forward)", "y (right)", "z (down)"];
        let mut position = xyz(|r| r.pos_ned_m, ["x", "y", "z"]);
        position.extend(xyz(
            |r| r.pos_des_ned_m,
            ["x desired", "y desired", "z desired"],
        ));
        let n_rot = self.rotor_columns();
        let rotors: Vec<Series> = (0..n_rot)
            .map(|i| Series {
                label: format!("rotor {}", i + 1),
                values: rows.iter().map(|r| r.rotor_omega_rad_s[i]).collect(),
            })
            .collect();
        let panels: [(&str, Vec<Chart>); 9] = [
            (
                PLOT_FILES[0],
                vec![chart(
                    &t,
                    "Position p_b and reference p_b,d (NED)",
                    "m",
                    position,
                )],
            ),
            (
                PLOT_FILES[1],
                vec![chart(
                    &t,
                    "Position error e_p = p_b - p_b,d (NED)",
                    "m",
                    xyz(|r| r.pos_err_m, NED),
                )],
            ),
            (
                PLOT_FILES[2],
                vec![chart(
                    &t,
                    "Velocity error e_v (NED)",
                    "m/s",
                    xyz(|r| r.vel_err_m_s, NED),
                )],
            ),
            (
                PLOT_FILES[3],
                vec![chart(
                    &t,
                    "Attitude error e_R = 1/2 vee(R_d^T R - R^T R_d)",
                    "e_R (-)",
                    xyz(|r| r.att_err, FRD),
                )],
            ),
            (
                PLOT_FILES[4],
                vec![chart(
                    &t,
                    "Angular velocity error e_w (FRD)",
                    "rad/s",
                    xyz(|r| r.rate_err_rad_s, FRD),
                )],
            ),
            (
                PLOT_FILES[5],
                vec![chart(
                    &t,
                    "Total thrust u_T",
                    "N",
                    vec![Series {
                        label: "u_T".to_string(),
                        values: rows.iter().map(|r| r.thrust_n).collect(),
                    }],
                )],
            ),
            (
                PLOT_FILES[6],
                vec![chart(
                    &t,
                    "Control torque tau_b (FRD)",
                    "N m",
                    xyz(|r| r.torque_frd_nm, FRD),
                )],
            ),
            (
                PLOT_FILES[7],
                vec![chart(&t, "Rotor speeds", "rad/s", rotors)],
            ),
            (
                PLOT_FILES[8],
                vec![
                    chart(
                        &t,
                        "Estimated external force f_e (NED)",
                        "N",
                        xyz(|r| r.est_force_n, NED),
                    ),
                    chart(
                        &t,
                        "Estimated external torque tau_e (generalized, roll/pitch/yaw)",
                        "N m",
                        xyz(|r| r.est_torque_nm, ["roll", "pitch", "yaw"]),
                    ),
                ],
            ),
        ];
        let mut written = Vec::with_capacity(panels.len() + 1);
        for (name, p) in panels.iter() {
            let path = dir.join(name);
            draw_panels(&path, &t, p)?;
            written.push(path);
        }
        if self.has_env() {
            let env = |r: &Row| r.env.unwrap_or_default();
            let gains: Vec<Series> = (0..n_rot)
                .map(|i| Series {
                    label: format!("rotor {}", i + 1),
                    values: rows.iter().map(|r| env(r).rotor_gain[i]).collect(),
                })
                .collect();
            let mut effect = xyz(|r| r.env.unwrap_or_default().effect_torque_frd_nm, FRD);
            effect.push(Series {
                label: "thrust added [N]".to_string(),
                values: rows.iter().map(|r| env(r).effect_thrust_n).collect(),
            });
            let panels = vec![
                chart(
                    &t,
                    "Ground/ceiling-effect thrust gain per rotor",
                    "k_i (-)",
                    gains,
                ),
                chart(
                    &t,
                    "Moment M_ge of the effect (FRD) and thrust it adds",
                    "N m / N",
                    effect,
                ),
            ];
            let path = dir.join(ENVIRONMENT_PLOT_FILE);
            draw_panels(&path, &t, &panels)?;
            written.push(path);
        }
        Ok(written)
    }
}

/// One named signal of a panel, sampled at the rows' times.
struct Series {
    label: String,
    values: Vec<f64>,
}

/// A panel against time `t` (s) with the series' colours of the plot module.
fn chart(t: &[f64], title: &str, y_desc: &str, series: Vec<Series>) -> Chart {
    Chart {
        title: title.to_string(),
        y_label: y_desc.to_string(),
        lines: series
            .into_iter()
            .map(|s| Line {
                label: s.label,
                points: t.iter().copied().zip(s.values).collect(),
                ..Line::default()
            })
            .collect(),
        y_range: None,
    }
}

/// Draw `panels` stacked in one column into `path`, over the time span of `t` (s).
fn draw_panels(path: &Path, t: &[f64], panels: &[Chart]) -> Result<(), OutputError> {
    let t0 = t.first().copied().unwrap_or(0.0);
    let mut t1 = t.last().copied().unwrap_or(1.0);
    if t1 <= t0 {
        t1 = t0 + 1.0;
    }
    draw_figure(
        path,
        panels,
        1,
        (t0, t1),
        "time [s]",
        &PANEL_STYLE,
        usize::MAX,
    )
    .map_err(|e| OutputError::Plot {
        path: e.path,
        message: e.message,
    })
}
