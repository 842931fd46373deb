//! Results of a headless run: the per-sample [`Recorder`], the time-series CSV, PNG plots like the
//! seed's figures, and `summary.json` ([`Summary`], contract in `docs/design.md`).
//!
//! The runner pushes one [`Row`] per controller step. Statistics (max, RMS, final, hover thrust)
//! use every pushed row; the CSV and the plots use every `decimation`-th row (plus the last one).

use std::collections::VecDeque;
use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use firmware::airframe::MAX_ROTORS;
use serde::{Deserialize, Serialize};

/// Window over which `hover_thrust_n` averages the commanded thrust, s (design.md).
pub const HOVER_WINDOW_S: f64 = 2.0;

/// Extra plot [`Recorder::write_plots`] writes when the rows carry [`EnvSample`]s: per-rotor
/// ground/ceiling-effect gains and the effect's thrust and moment.
pub const ENVIRONMENT_PLOT_FILE: &str = "ground_effect.png";

/// Ground/ceiling effect and contact at one sample (rows of runs with an `[environment]`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnvSample {
    /// Per-rotor ground/ceiling-effect thrust gain k_i (motor order; `rotor_count` valid).
    pub rotor_gain: [f64; MAX_ROTORS],
    /// Thrust the effect adds to the rotor thrust, N.
    pub effect_thrust_n: f64,
    /// Moment the effect produces (M_ge of seed Ex. 3), body FRD, N m.
    pub effect_torque_frd_nm: [f64; 3],
    /// Height of the landing gear above the support surface below, m; `None` = no surface below.
    pub gear_height_m: Option<f64>,
    /// The gear rests on a surface carrying load.
    pub on_ground: bool,
}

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

/// One sample of a run (one controller step). Frames and units are in the names; errors follow
/// the seed's geometric controller: e_p = p - p_d, e_v = v - v_d (world NED),
/// e_R = 1/2 vee(R_d^T R - R^T R_d), e_w = w - R^T R_d w_d (body FRD).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Row {
    /// Simulated time, s.
    pub time_s: f64,
    /// Position, world NED, m.
    pub pos_ned_m: [f64; 3],
    /// Desired position, world NED, m.
    pub pos_des_ned_m: [f64; 3],
    /// Position error e_p, world NED, m.
    pub pos_err_m: [f64; 3],
    /// Velocity error e_v, world NED, m/s.
    pub vel_err_m_s: [f64; 3],
    /// ZYX Euler angles [roll, pitch, yaw], rad.
    pub euler_rpy_rad: [f64; 3],
    /// Attitude error e_R (dimensionless, ||e_R|| = sin of the error angle about one axis).
    pub att_err: [f64; 3],
    /// Angular velocity, body FRD, rad/s.
    pub rate_frd_rad_s: [f64; 3],
    /// Angular-velocity error e_w, body FRD, rad/s.
    pub rate_err_rad_s: [f64; 3],
    /// Commanded total thrust u_T, N.
    pub thrust_n: f64,
    /// Commanded torque tau_b, body FRD, N m.
    pub torque_frd_nm: [f64; 3],
    /// Rotor speeds in motor order, rad/s; entries at and beyond `rotor_count` are ignored.
    pub rotor_omega_rad_s: [f64; MAX_ROTORS],
    /// Number of valid entries in `rotor_omega_rad_s` (0 with ideal actuators).
    pub rotor_count: usize,
    /// Estimated external force, world NED, N.
    pub est_force_n: [f64; 3],
    /// Estimated external torque: the estimator's generalized torque conjugate to the ZYX angles
    /// [roll, pitch, yaw] (seed eq. 17; a body torque tau_b appears as Q^T tau_b), N m.
    pub est_torque_nm: [f64; 3],
    /// Ground/ceiling effect and contact (runs with an environment); `None` = no such columns.
    pub env: Option<EnvSample>,
}

impl Row {
    fn all_finite(&self) -> bool {
        let n = self.rotor_count.min(MAX_ROTORS);
        core::iter::once(self.time_s)
            .chain(self.pos_ned_m)
            .chain(self.pos_des_ned_m)
            .chain(self.pos_err_m)
            .chain(self.vel_err_m_s)
            .chain(self.euler_rpy_rad)
            .chain(self.att_err)
            .chain(self.rate_frd_rad_s)
            .chain(self.rate_err_rad_s)
            .chain(core::iter::once(self.thrust_n))
            .chain(self.torque_frd_nm)
            .chain(self.rotor_omega_rad_s[..n].iter().copied())
            .chain(self.est_force_n)
            .chain(self.est_torque_nm)
            .all(f64::is_finite)
            && self.env.is_none_or(|e| {
                e.rotor_gain[..n]
                    .iter()
                    .copied()
                    .chain(core::iter::once(e.effect_thrust_n))
                    .chain(e.effect_torque_frd_nm)
                    .chain(e.gear_height_m)
                    .all(f64::is_finite)
            })
    }
}

/// `summary.json` extras of a run with an environment (ground/ceiling effect, contact).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnvironmentSummary {
    /// Per-rotor effect gain, mean over the last 2 s (the `hover_thrust_n` window).
    pub mean_rotor_thrust_gain: Vec<f64>,
    /// Per-rotor effect gain at the last sample.
    pub final_rotor_thrust_gain: Vec<f64>,
    /// Thrust the effect adds, mean over the last 2 s, N.
    pub mean_effect_thrust_n: f64,
    /// Moment of the effect, body FRD, mean over the last 2 s, N m.
    pub mean_effect_torque_frd_nm: [f64; 3],
    /// max_t ||moment of the effect||, N m.
    pub max_effect_torque_nm: f64,
    /// Gear height above the surface below at the last sample, m (null: no surface below).
    pub final_gear_height_m: Option<f64>,
    /// Resting on a surface at the last sample.
    pub final_on_ground: bool,
}

fn norm(v: &[f64; 3]) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// What the caller knows that the rows do not: passed to [`Recorder::summary`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RunInfo {
    /// Scenario name for `summary.json`.
    pub scenario: String,
    /// Wall-clock duration of the run, s.
    pub wall_time_s: f64,
    /// The runner stopped the run because it diverged (forces `stable = false`).
    pub diverged: bool,
    /// Final estimated external force, world NED, N (`None` = no estimator -> JSON null).
    pub estimated_force_n: Option<[f64; 3]>,
    /// Final estimated external torque, generalized RPY coordinates (seed eq. 17), N m.
    pub estimated_torque_nm: Option<[f64; 3]>,
    /// Mass implied by the estimate, kg.
    pub estimated_mass_kg: Option<f64>,
    /// Time after which the estimate stays in its settling band, s
    /// (see [`Recorder::estimator_settling_time_s`]).
    pub estimator_settling_time_s: Option<f64>,
}

/// `summary.json`. The fields up to `stable` are the design.md contract; the rest are extras.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scenario name.
    pub scenario: String,
    /// max_t ||e_p||, m.
    pub max_position_error_m: f64,
    /// sqrt(mean_t ||e_p||^2), m.
    pub rms_position_error_m: f64,
    /// ||e_p|| at the last sample, m.
    pub final_position_error_m: f64,
    /// max_t ||e_R|| (seed eq. 57), dimensionless.
    pub max_attitude_error: f64,
    /// max_t ||e_v||, m/s.
    pub max_velocity_error_m_s: f64,
    /// Final estimated external force, world NED, N; null without estimator.
    pub estimated_force_n: Option<[f64; 3]>,
    /// Final estimated external torque, generalized RPY coordinates (seed eq. 17, 38), N m; null
    /// without estimator.
    pub estimated_torque_nm: Option<[f64; 3]>,
    /// Mass implied by the estimate, kg; null when not computed.
    pub estimated_mass_kg: Option<f64>,
    /// Estimator settling time, s; null when not computed or never settled.
    pub estimator_settling_time_s: Option<f64>,
    /// Simulated time covered (time of the last sample), s.
    pub sim_time_s: f64,
    /// Wall-clock time of the run, s.
    pub wall_time_s: f64,
    /// sim_time_s / wall_time_s; null when the wall time is 0.
    pub real_time_factor: Option<f64>,
    /// Mean commanded u_T over the last 2 s of the run, N.
    pub hover_thrust_n: f64,
    /// false when the run diverged (runner said so, or a non-finite value was recorded).
    pub stable: bool,
    /// max_t ||e_w||, rad/s.
    pub max_angular_velocity_error_rad_s: f64,
    /// Position at the last sample, world NED, m.
    pub final_position_ned_m: [f64; 3],
    /// Commanded u_T at the last sample, N.
    pub final_thrust_n: f64,
    /// Rows pushed (controller steps recorded).
    pub samples: usize,
    /// Ground/ceiling effect and contact (runs with an `[environment]` surface); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub environment: Option<EnvironmentSummary>,
}

impl Summary {
    /// Pretty JSON (the form written to `summary.json` and printed by `octolink run`).
    pub fn to_json_pretty(&self) -> String {
        // Plain numbers, strings, bools and options: serialization cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// Write pretty JSON plus a newline to `path`.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<(), OutputError> {
        let path = path.as_ref();
        std::fs::write(path, self.to_json_pretty() + "\n").map_err(|e| OutputError::io(path, e))
    }
}

/// Why writing results failed.
#[derive(Debug)]
pub enum OutputError {
    /// Creating or writing a file failed.
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Drawing a plot failed.
    Plot {
        /// The PNG file.
        path: PathBuf,
        /// What plotters reported.
        message: String,
    },
    /// Nothing was recorded, so there is nothing to plot.
    NoSamples,
}

impl OutputError {
    fn io(path: &Path, source: std::io::Error) -> Self {
        Self::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, source } => write!(f, "{}: {source}", path.display()),
            Self::Plot { path, message } => {
                write!(f, "{}: cannot draw plot: {message}", path.display())
            }
            Self::NoSamples => write!(f, "no samples recorded"),
        }
    }
}

impl std::error::Error for OutputError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Collects rows; keeps every `decimation`-th for CSV and plots, and running statistics of all.
#[derive(Clone, Debug)]
pub struct Recorder {
    decimation: usize,
    rows: Vec<Row>,
    pushed: usize,
    last: Option<Row>,
    last_stored: bool,
    all_finite: bool,
    sum_sq_pos_err: f64,
    max_pos_err: f64,
    max_vel_err: f64,
    max_att_err: f64,
    max_rate_err: f64,
    /// (time_s, thrust_n) of the rows within HOVER_WINDOW_S of the latest.
    thrust_window: VecDeque<(f64, f64)>,
    /// (time_s, sample) of the rows with an environment sample within HOVER_WINDOW_S.
    env_window: VecDeque<(f64, EnvSample)>,
    max_effect_torque: f64,
}

impl Default for Recorder {
    fn default() -> Self {
        Self::new(1)
    }
}

fn nan_max(acc: f64, v: f64) -> f64 {
    if v.is_nan() {
        acc
    } else {
        acc.max(v)
    }
}

impl Recorder {
    /// Keep one row in `decimation` (>= 1; 0 is treated as 1) for CSV and plots.
    pub fn new(decimation: usize) -> Self {
        Self {
            decimation: decimation.max(1),
            rows: Vec::new(),
            pushed: 0,
            last: None,
            last_stored: false,
            all_finite: true,
            sum_sq_pos_err: 0.0,
            max_pos_err: 0.0,
            max_vel_err: 0.0,
            max_att_err: 0.0,
            max_rate_err: 0.0,
            thrust_window: VecDeque::new(),
            env_window: VecDeque::new(),
            max_effect_torque: 0.0,
        }
    }

    /// Record one sample (call once per controller step, in time order).
    pub fn push(&mut self, row: Row) {
        let e_p = norm(&row.pos_err_m);
        if row.all_finite() {
            self.sum_sq_pos_err += e_p * e_p;
        } else {
            self.all_finite = false;
        }
        self.max_pos_err = nan_max(self.max_pos_err, e_p);
        self.max_vel_err = nan_max(self.max_vel_err, norm(&row.vel_err_m_s));
        self.max_att_err = nan_max(self.max_att_err, norm(&row.att_err));
        self.max_rate_err = nan_max(self.max_rate_err, norm(&row.rate_err_rad_s));
        self.thrust_window.push_back((row.time_s, row.thrust_n));
        while let Some(&(t0, _)) = self.thrust_window.front() {
            if t0 < row.time_s - HOVER_WINDOW_S - 1e-9 {
                self.thrust_window.pop_front();
            } else {
                break;
            }
        }
        if let Some(e) = row.env {
            self.max_effect_torque = nan_max(self.max_effect_torque, norm(&e.effect_torque_frd_nm));
            self.env_window.push_back((row.time_s, e));
            while let Some(&(t0, _)) = self.env_window.front() {
                if t0 < row.time_s - HOVER_WINDOW_S - 1e-9 {
                    self.env_window.pop_front();
                } else {
                    break;
                }
            }
        }
        self.last_stored = self.pushed.is_multiple_of(self.decimation);
        if self.last_stored {
            self.rows.push(row);
        }
        self.last = Some(row);
        self.pushed += 1;
    }

    /// Rows kept for CSV and plots (every `decimation`-th pushed row, starting with the first).
    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    /// Kept rows followed by the last pushed row when it was not kept.
    pub fn output_rows(&self) -> impl Iterator<Item = &Row> {
        let extra = match (&self.last, self.last_stored) {
            (Some(r), false) => Some(r),
            _ => None,
        };
        self.rows.iter().chain(extra)
    }

    /// The last pushed row.
    pub fn last(&self) -> Option<&Row> {
        self.last.as_ref()
    }

    /// Number of rows pushed.
    pub fn len(&self) -> usize {
        self.pushed
    }

    /// No row pushed yet.
    pub fn is_empty(&self) -> bool {
        self.pushed == 0
    }

    /// Every pushed value was finite.
    pub fn all_finite(&self) -> bool {
        self.all_finite
    }

    /// Statistics of all pushed rows combined with what the caller knows.
    /// `stable` = not `info.diverged`, at least one row, and no non-finite value recorded.
    pub fn summary(&self, info: &RunInfo) -> Summary {
        let last = self.last.unwrap_or_default();
        let n = self.pushed;
        let rms = if n > 0 {
            (self.sum_sq_pos_err / n as f64).sqrt()
        } else {
            0.0
        };
        let hover = if self.thrust_window.is_empty() {
            0.0
        } else {
            self.thrust_window.iter().map(|(_, u)| u).sum::<f64>() / self.thrust_window.len() as f64
        };
        let sim_time_s = last.time_s;
        let real_time_factor = (info.wall_time_s > 0.0).then(|| sim_time_s / info.wall_time_s);
        Summary {
            scenario: info.scenario.clone(),
            max_position_error_m: self.max_pos_err,
            rms_position_error_m: rms,
            final_position_error_m: norm(&last.pos_err_m),
            max_attitude_error: self.max_att_err,
            max_velocity_error_m_s: self.max_vel_err,
            estimated_force_n: info.estimated_force_n,
            estimated_torque_nm: info.estimated_torque_nm,
            estimated_mass_kg: info.estimated_mass_kg,
            estimator_settling_time_s: info.estimator_settling_time_s,
            sim_time_s,
            wall_time_s: info.wall_time_s,
            real_time_factor,
            hover_thrust_n: hover,
            stable: !info.diverged && self.all_finite && n > 0,
            max_angular_velocity_error_rad_s: self.max_rate_err,
            final_position_ned_m: last.pos_ned_m,
            final_thrust_n: last.thrust_n,
            samples: n,
            environment: self.environment_summary(&last),
        }
    }

    fn environment_summary(&self, last: &Row) -> Option<EnvironmentSummary> {
        let fin = last.env?;
        let rotors = last.rotor_count.min(MAX_ROTORS);
        let k = self.env_window.len().max(1) as f64;
        let mut gain = vec![0.0; rotors];
        let mut thrust = 0.0;
        let mut torque = [0.0; 3];
        for (_, e) in &self.env_window {
            for (g, v) in gain.iter_mut().zip(&e.rotor_gain[..rotors]) {
                *g += v / k;
            }
            thrust += e.effect_thrust_n / k;
            for (t, v) in torque.iter_mut().zip(e.effect_torque_frd_nm) {
                *t += v / k;
            }
        }
        Some(EnvironmentSummary {
            mean_rotor_thrust_gain: gain,
            final_rotor_thrust_gain: fin.rotor_gain[..rotors].to_vec(),
            mean_effect_thrust_n: thrust,
            mean_effect_torque_frd_nm: torque,
            max_effect_torque_nm: self.max_effect_torque,
            final_gear_height_m: fin.gear_height_m,
            final_on_ground: fin.on_ground,
        })
    }

    /// The output rows carry environment samples (extra CSV columns and plot).
    fn has_env(&self) -> bool {
        self.output_rows().any(|r| r.env.is_some())
    }

    /// Earliest recorded time after which all six estimate components (`est_force_n`,
    /// `est_torque_nm`) stay within a band around their final values: component k's band is
    /// max(`rel_band` * |final_k|, `abs_band_force_n` or `abs_band_torque_nm`). Uses the kept
    /// rows plus the last one. `None` when nothing was recorded.
    /// E.g. `estimator_settling_time_s(0.05, 0.01, 0.01)` is a 5 % band with 10 mN / 10 mN m floors.
    pub fn estimator_settling_time_s(
        &self,
        rel_band: f64,
        abs_band_force_n: f64,
        abs_band_torque_nm: f64,
    ) -> Option<f64> {
        let last = self.last?;
        let fin = est6(&last);
        let band: Vec<f64> = fin
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let floor = if k < 3 {
                    abs_band_force_n
                } else {
                    abs_band_torque_nm
                };
                (rel_band * f.abs()).max(floor)
            })
            .collect();
        let rows: Vec<&Row> = self.output_rows().collect();
        let mut settled_at = last.time_s;
        for r in rows.iter().rev() {
            let inside = est6(r)
                .iter()
                .zip(fin.iter())
                .zip(band.iter())
                .all(|((v, f), b)| (v - f).abs() <= *b);
            if !inside {
                break;
            }
            settled_at = r.time_s;
        }
        Some(settled_at)
    }

    /// Rotor columns in the CSV: the largest `rotor_count` among the output rows.
    fn rotor_columns(&self) -> usize {
        self.output_rows()
            .map(|r| r.rotor_count.min(MAX_ROTORS))
            .max()
            .unwrap_or(0)
    }

    /// CSV header: one name per column, unit in the name (NED components n/e/d, FRD x/y/z).
    pub fn csv_header(&self) -> String {
        csv_header(self.rotor_columns(), self.has_env())
    }

    /// Write the time series as CSV (header line, then one line per output row).
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), OutputError> {
        let path = path.as_ref();
        let file = File::create(path).map_err(|e| OutputError::io(path, e))?;
        let mut w = BufWriter::new(file);
        let n = self.rotor_columns();
        let env = self.has_env();
        let io = |e| OutputError::io(path, e);
        writeln!(w, "{}", csv_header(n, env)).map_err(io)?;
        let mut line = String::with_capacity(1024);
        for r in self.output_rows() {
            line.clear();
            csv_line(&mut line, r, n, env);
            writeln!(w, "{line}").map_err(io)?;
        }
        w.flush().map_err(io)
    }

    /// Write [`PLOT_FILES`] into `dir` (which must exist); returns the paths written.
    pub fn write_plots(&self, dir: impl AsRef<Path>) -> Result<Vec<PathBuf>, OutputError> {
        let dir = dir.as_ref();
        let rows: Vec<&Row> = self.output_rows().collect();
        if rows.is_empty() {
            return Err(OutputError::NoSamples);
        }
        ensure_font().map_err(|message| OutputError::Plot {
            path: dir.to_path_buf(),
            message,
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
        let panels: [(&str, Vec<Panel>); 9] = [
            (
                PLOT_FILES[0],
                vec![Panel::new(
                    "Position p_b and reference p_b,d (NED)",
                    "m",
                    position,
                )],
            ),
            (
                PLOT_FILES[1],
                vec![Panel::new(
                    "Position error e_p = p_b - p_b,d (NED)",
                    "m",
                    xyz(|r| r.pos_err_m, NED),
                )],
            ),
            (
                PLOT_FILES[2],
                vec![Panel::new(
                    "Velocity error e_v (NED)",
                    "m/s",
                    xyz(|r| r.vel_err_m_s, NED),
                )],
            ),
            (
                PLOT_FILES[3],
                vec![Panel::new(
                    "Attitude error e_R = 1/2 vee(R_d^T R - R^T R_d)",
                    "e_R (-)",
                    xyz(|r| r.att_err, FRD),
                )],
            ),
            (
                PLOT_FILES[4],
                vec![Panel::new(
                    "Angular velocity error e_w (FRD)",
                    "rad/s",
                    xyz(|r| r.rate_err_rad_s, FRD),
                )],
            ),
            (
                PLOT_FILES[5],
                vec![Panel::new(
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
                vec![Panel::new(
                    "Control torque tau_b (FRD)",
                    "N m",
                    xyz(|r| r.torque_frd_nm, FRD),
                )],
            ),
            (
                PLOT_FILES[7],
                vec![Panel::new("Rotor speeds", "rad/s", rotors)],
            ),
            (
                PLOT_FILES[8],
                vec![
                    Panel::new(
                        "Estimated external force f_e (NED)",
                        "N",
                        xyz(|r| r.est_force_n, NED),
                    ),
                    Panel::new(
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
            draw_png(&path, &t, p).map_err(|message| OutputError::Plot {
                path: path.clone(),
                message,
            })?;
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
                Panel::new(
                    "Ground/ceiling-effect thrust gain per rotor",
                    "k_i (-)",
                    gains,
                ),
                Panel::new(
                    "Moment M_ge of the effect (FRD) and thrust it adds",
                    "N m / N",
                    effect,
                ),
            ];
            let path = dir.join(ENVIRONMENT_PLOT_FILE);
            draw_png(&path, &t, &panels).map_err(|message| OutputError::Plot {
                path: path.clone(),
                message,
            })?;
            written.push(path);
        }
        Ok(written)
    }
}

fn est6(r: &Row) -> [f64; 6] {
    [
        r.est_force_n[0],
        r.est_force_n[1],
        r.est_force_n[2],
        r.est_torque_nm[0],
        r.est_torque_nm[1],
        r.est_torque_nm[2],
    ]
}

fn csv_header(rotors: usize, env: bool) -> String {
    const NED: [&str; 3] = ["n", "e", "d"];
    const FRD: [&str; 3] = ["x", "y", "z"];
    fn group(cols: &mut Vec<String>, prefix: &str, axes: &[&str; 3], unit: &str) {
        for a in axes {
            cols.push(if unit.is_empty() {
                format!("{prefix}_{a}")
            } else {
                format!("{prefix}_{a}_{unit}")
            });
        }
    }
    let mut cols: Vec<String> = vec!["time_s".into()];
    group(&mut cols, "pos", &NED, "m");
    group(&mut cols, "pos_des", &NED, "m");
    group(&mut cols, "pos_err", &NED, "m");
    group(&mut cols, "vel_err", &NED, "m_s");
    cols.extend(["roll_rad".into(), "pitch_rad".into(), "yaw_rad".into()]);
    group(&mut cols, "att_err", &FRD, "");
    group(&mut cols, "rate", &FRD, "rad_s");
    group(&mut cols, "rate_err", &FRD, "rad_s");
    cols.push("thrust_n".into());
    group(&mut cols, "torque", &FRD, "nm");
    for i in 0..rotors {
        cols.push(format!("rotor{}_omega_rad_s", i + 1));
    }
    group(&mut cols, "est_force", &NED, "n");
    group(&mut cols, "est_torque", &FRD, "nm");
    if env {
        for i in 0..rotors {
            cols.push(format!("rotor{}_thrust_gain", i + 1));
        }
        cols.push("effect_thrust_n".into());
        group(&mut cols, "effect_torque", &FRD, "nm");
        cols.push("gear_height_m".into());
        cols.push("on_ground".into());
    }
    cols.join(",")
}

fn csv_line(out: &mut String, r: &Row, rotors: usize, env: bool) {
    use std::fmt::Write as _;
    let mut first = true;
    let mut put = |v: f64| {
        if !first {
            out.push(',');
        }
        first = false;
        // Shortest representation that round-trips, in exponent form for tiny and huge
        // magnitudes (`{}` alone never uses an exponent). Writing to a String cannot fail.
        let a = v.abs();
        let _ = if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
            write!(out, "{v}")
        } else {
            write!(out, "{v:e}")
        };
    };
    put(r.time_s);
    for a in [
        r.pos_ned_m,
        r.pos_des_ned_m,
        r.pos_err_m,
        r.vel_err_m_s,
        r.euler_rpy_rad,
        r.att_err,
        r.rate_frd_rad_s,
        r.rate_err_rad_s,
    ] {
        a.into_iter().for_each(&mut put);
    }
    put(r.thrust_n);
    r.torque_frd_nm.into_iter().for_each(&mut put);
    for i in 0..rotors {
        let v = if i < r.rotor_count {
            r.rotor_omega_rad_s[i]
        } else {
            f64::NAN
        };
        put(v);
    }
    r.est_force_n.into_iter().for_each(&mut put);
    r.est_torque_nm.into_iter().for_each(&mut put);
    if env {
        let e = r.env.unwrap_or_default();
        for i in 0..rotors {
            put(if i < r.rotor_count && r.env.is_some() {
                e.rotor_gain[i]
            } else {
                f64::NAN
            });
        }
        put(e.effect_thrust_n);
        e.effect_torque_frd_nm.into_iter().for_each(&mut put);
        // No surface below: NaN, as for missing rotor columns.
        put(e.gear_height_m.unwrap_or(f64::NAN));
        put(if e.on_ground { 1.0 } else { 0.0 });
    }
}

// ---------------------------------------------------------------------------------------------
// Plots

/// The embedded font (no system fonts are needed or used).
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
/// Font family registered by [`ensure_font`] (the embedded DejaVu Sans).
pub(crate) const FONT: &str = "sans-serif";

/// Register the embedded font with plotters (once per process).
pub(crate) fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, plotters::style::FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "the embedded font DejaVuSans.ttf was rejected".to_string())
        })
        .clone()
}

struct Series {
    label: String,
    values: Vec<f64>,
}

struct Panel {
    title: String,
    y_desc: String,
    series: Vec<Series>,
}

impl Panel {
    fn new(title: &str, y_desc: &str, series: Vec<Series>) -> Self {
        Self {
            title: title.to_string(),
            y_desc: y_desc.to_string(),
            series,
        }
    }
}

/// y range over the finite values, padded by 5 %; a flat or empty signal gets a small band.
fn y_range(series: &[Series]) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in series.iter().flat_map(|s| s.values.iter()) {
        if v.is_finite() {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let mag = lo.abs().max(hi.abs());
    if span <= mag * 1e-12 || span == 0.0 {
        let pad = if mag > 0.0 { mag * 0.05 } else { 1.0 };
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// Tick label text suited to the axis range: scientific for tiny or huge values, otherwise enough
/// decimals for a tenth of the span with trailing zeros dropped; values that are zero to within
/// rounding print as "0".
fn tick_format(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let mag = lo.abs().max(hi.abs());
    let span = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let sci = !(1e-2..1e5).contains(&mag);
    let decimals = ((-(span / 10.0).log10()).ceil() + 1.0).clamp(0.0, 8.0) as usize;
    move |v: &f64| {
        if v.abs() <= span * 1e-9 {
            "0".to_string()
        } else if sci {
            format!("{v:.2e}")
        } else {
            let text = format!("{v:.decimals$}");
            if text.contains('.') {
                text.trim_end_matches('0').trim_end_matches('.').to_string()
            } else {
                text
            }
        }
    }
}

const SERIES_COLORS: [plotters::style::RGBColor; 6] = [
    plotters::style::RGBColor(214, 39, 40),
    plotters::style::RGBColor(44, 160, 44),
    plotters::style::RGBColor(31, 119, 180),
    plotters::style::RGBColor(255, 127, 14),
    plotters::style::RGBColor(148, 103, 189),
    plotters::style::RGBColor(23, 190, 207),
];

fn series_color(i: usize, n: usize) -> plotters::style::RGBColor {
    use plotters::style::{Color, Palette, Palette99};
    if n <= SERIES_COLORS.len() {
        SERIES_COLORS[i]
    } else {
        let (r, g, b) = Palette99::pick(i).to_rgba().rgb();
        plotters::style::RGBColor(r, g, b)
    }
}

fn draw_png(path: &Path, t: &[f64], panels: &[Panel]) -> Result<(), String> {
    use plotters::prelude::*;
    let height = 560 * panels.len() as u32;
    let root = BitMapBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((panels.len(), 1));
    let t0 = t.first().copied().unwrap_or(0.0);
    let mut t1 = t.last().copied().unwrap_or(1.0);
    if t1 <= t0 {
        t1 = t0 + 1.0;
    }
    for (area, panel) in areas.iter().zip(panels) {
        let (lo, hi) = y_range(&panel.series);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FONT, 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(96)
            .build_cartesian_2d(t0..t1, lo..hi)
            .map_err(|e| e.to_string())?;
        let fmt = tick_format(lo, hi);
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc(panel.y_desc.as_str())
            .label_style((FONT, 15))
            .axis_desc_style((FONT, 18))
            .y_label_formatter(&fmt)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| e.to_string())?;
        let n = panel.series.len();
        for (i, s) in panel.series.iter().enumerate() {
            let color = series_color(i, n);
            // Non-finite samples break the line instead of poisoning the whole series.
            let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for (x, y) in t.iter().zip(&s.values) {
                if y.is_finite() {
                    if let Some(seg) = segments.last_mut() {
                        seg.push((*x, *y));
                    }
                } else if segments.last().is_some_and(|seg| !seg.is_empty()) {
                    segments.push(Vec::new());
                }
            }
            let mut labelled = false;
            for seg in segments.into_iter().filter(|s| !s.is_empty()) {
                let drawn = chart
                    .draw_series(LineSeries::new(seg, color.stroke_width(2)))
                    .map_err(|e| e.to_string())?;
                if !labelled {
                    drawn.label(s.label.as_str()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
                    });
                    labelled = true;
                }
            }
        }
        if n > 0 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FONT, 15))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }
    }
    root.present().map_err(|e| e.to_string())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, e: f64, thrust: f64) -> Row {
        Row {
            time_s: t,
            pos_err_m: [e, 0.0, 0.0],
            vel_err_m_s: [0.0, 2.0 * e, 0.0],
            att_err: [0.0, 0.0, 3.0 * e],
            rate_err_rad_s: [4.0 * e, 0.0, 0.0],
            thrust_n: thrust,
            pos_ned_m: [t, 0.0, -1.0],
            rotor_count: 4,
            rotor_omega_rad_s: [500.0; MAX_ROTORS],
            ..Row::default()
        }
    }

    /// 10 s at 100 Hz: e_p ramps 0 -> 1 over the first 5 s then holds 0.5; thrust 20 N for
    /// t < 8 s and 14.715 N after.
    fn synthetic(decimation: usize) -> Recorder {
        let mut rec = Recorder::new(decimation);
        for k in 0..=1000 {
            let t = k as f64 * 0.01;
            let e = if t <= 5.0 { t / 5.0 } else { 0.5 };
            let u = if t < 8.0 - 1e-9 { 20.0 } else { 14.715 };
            rec.push(row(t, e, u));
        }
        rec
    }

    #[test]
    fn statistics_of_synthetic_rows() {
        let rec = synthetic(10);
        let s = rec.summary(&RunInfo {
            scenario: "synthetic".into(),
            wall_time_s: 0.5,
            ..RunInfo::default()
        });
        assert_eq!(s.samples, 1001);
        assert!((s.max_position_error_m - 1.0).abs() < 1e-12);
        assert!((s.max_velocity_error_m_s - 2.0).abs() < 1e-12);
        assert!((s.max_attitude_error - 3.0).abs() < 1e-12);
        assert!((s.max_angular_velocity_error_rad_s - 4.0).abs() < 1e-12);
        assert!((s.final_position_error_m - 0.5).abs() < 1e-12);
        // RMS by direct computation.
        let mut sum = 0.0;
        for k in 0..=1000 {
            let t = k as f64 * 0.01;
            let e: f64 = if t <= 5.0 { t / 5.0 } else { 0.5 };
            sum += e * e;
        }
        let rms = (sum / 1001.0).sqrt();
        assert!((s.rms_position_error_m - rms).abs() < 1e-12);
        // Last 2 s (t in [8, 10]) all at 14.715 N.
        assert!(
            (s.hover_thrust_n - 14.715).abs() < 1e-9,
            "hover {}",
            s.hover_thrust_n
        );
        assert!((s.sim_time_s - 10.0).abs() < 1e-12);
        assert!((s.real_time_factor.unwrap() - 20.0).abs() < 1e-9);
        assert!(s.stable);
        assert_eq!(s.final_position_ned_m, [10.0, 0.0, -1.0]);
        assert_eq!(s.final_thrust_n, 14.715);
        // Decimation: rows 0, 10, ..., 1000 kept (the last one is kept by the rule).
        assert_eq!(rec.rows().len(), 101);
        assert_eq!(rec.output_rows().count(), 101);
    }

    #[test]
    fn last_row_is_output_even_when_not_kept() {
        let mut rec = Recorder::new(10);
        for k in 0..15 {
            rec.push(row(k as f64, 0.0, 1.0));
        }
        assert_eq!(rec.rows().len(), 2);
        let out: Vec<f64> = rec.output_rows().map(|r| r.time_s).collect();
        assert_eq!(out, vec![0.0, 10.0, 14.0]);
    }

    #[test]
    fn divergence_and_nan_make_unstable_and_json_null() {
        let mut rec = synthetic(1);
        assert!(
            !rec.summary(&RunInfo {
                diverged: true,
                ..RunInfo::default()
            })
            .stable
        );
        rec.push(row(10.01, f64::NAN, 14.0));
        let s = rec.summary(&RunInfo::default());
        assert!(!s.stable);
        // NaN does not poison the maximum.
        assert!((s.max_position_error_m - 1.0).abs() < 1e-12);
        assert_eq!(s.real_time_factor, None);
        let json: serde_json::Value = serde_json::from_str(&s.to_json_pretty()).unwrap();
        for key in [
            "estimated_force_n",
            "estimated_torque_nm",
            "estimated_mass_kg",
            "estimator_settling_time_s",
            "real_time_factor",
        ] {
            assert!(json[key].is_null(), "{key}");
        }
    }

    #[test]
    fn summary_json_has_contract_fields() {
        let s = synthetic(1).summary(&RunInfo {
            estimated_force_n: Some([0.5, 0.5, 0.0]),
            estimated_torque_nm: Some([0.0, 0.0, 0.2]),
            estimated_mass_kg: Some(1.25),
            estimator_settling_time_s: Some(0.1),
            wall_time_s: 1.0,
            ..RunInfo::default()
        });
        let json: serde_json::Value = serde_json::to_value(&s).unwrap();
        for key in [
            "max_position_error_m",
            "rms_position_error_m",
            "final_position_error_m",
            "max_attitude_error",
            "max_velocity_error_m_s",
            "estimated_force_n",
            "estimated_torque_nm",
            "estimated_mass_kg",
            "estimator_settling_time_s",
            "sim_time_s",
            "wall_time_s",
            "real_time_factor",
            "hover_thrust_n",
            "stable",
        ] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
        assert_eq!(json["estimated_force_n"].as_array().unwrap().len(), 3);
        assert_eq!(json["estimated_torque_nm"][2], 0.2);
        let back: Summary = serde_json::from_value(json).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn hover_thrust_uses_whole_run_when_shorter_than_window() {
        let mut rec = Recorder::new(1);
        rec.push(row(0.0, 0.0, 10.0));
        rec.push(row(0.5, 0.0, 20.0));
        let s = rec.summary(&RunInfo::default());
        assert!((s.hover_thrust_n - 15.0).abs() < 1e-12);
    }

    #[test]
    fn settling_time_of_a_first_order_step() {
        // f(t) = 0.5 (1 - exp(-50 t)): within 2 % of 0.5 (10 mN) after ln(50)/50 = 0.078 s.
        let mut rec = Recorder::new(1);
        for k in 0..=2000 {
            let t = k as f64 * 1e-3;
            let mut r = row(t, 0.0, 14.0);
            let f = 0.5 * (1.0 - (-50.0 * t).exp());
            r.est_force_n = [f, f, 0.0];
            r.est_torque_nm = [0.0, 0.0, 0.4 * f];
            rec.push(r);
        }
        let ts = rec.estimator_settling_time_s(0.02, 1e-3, 1e-3).unwrap();
        let expected = (50.0f64).ln() / 50.0;
        assert!((ts - expected).abs() < 2e-3, "settling {ts} vs {expected}");
        assert_eq!(
            Recorder::new(1).estimator_settling_time_s(0.02, 0.0, 0.0),
            None
        );
    }

    #[test]
    fn csv_header_and_lines_agree() {
        let rec = synthetic(100);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("ts.csv");
        rec.write_csv(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header[0], "time_s");
        assert_eq!(&header[1..4], &["pos_n_m", "pos_e_m", "pos_d_m"]);
        assert!(header.contains(&"rotor4_omega_rad_s"));
        assert!(!header.contains(&"rotor5_omega_rad_s"));
        assert!(header.contains(&"thrust_n"));
        assert!(header.contains(&"est_torque_z_nm"));
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 11);
        for l in &rows {
            assert_eq!(l.split(',').count(), header.len());
        }
        let last: Vec<f64> = rows[10].split(',').map(|v| v.parse().unwrap()).collect();
        // Tiny values use an exponent and parse back exactly.
        let mut line = String::new();
        let mut r = Row {
            time_s: 1.7785577830625264e-11,
            ..Row::default()
        };
        r.pos_ned_m = [-3.5e-300, 123.456, 1e20];
        csv_line(&mut line, &r, 0, false);
        assert!(
            line.starts_with("1.7785577830625264e-11,-3.5e-300,123.456,1e20,"),
            "{line}"
        );
        assert_eq!(last[0], 10.0);
        let thrust_col = header.iter().position(|h| *h == "thrust_n").unwrap();
        assert_eq!(last[thrust_col], 14.715);
    }

    #[test]
    fn plots_are_non_empty_pngs() {
        let mut rec = synthetic(5);
        // A NaN in the middle must not break drawing.
        rec.push(row(10.01, f64::NAN, 14.0));
        rec.push(row(10.02, 1e-6, 14.0));
        let dir = tempfile::tempdir().unwrap();
        let files = rec.write_plots(dir.path()).unwrap();
        assert_eq!(files.len(), PLOT_FILES.len());
        for name in PLOT_FILES {
            let p = dir.path().join(name);
            let bytes = std::fs::read(&p).unwrap();
            assert!(bytes.len() > 1000, "{name} is {} bytes", bytes.len());
            assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{name} is not a PNG");
        }
        assert!(matches!(
            Recorder::new(1).write_plots(dir.path()),
            Err(OutputError::NoSamples)
        ));
    }

    #[test]
    fn tick_labels() {
        let f = tick_format(-2e-6, 3e-6);
        assert_eq!(f(&1e-6), "1.00e-6");
        assert_eq!(f(&0.0), "0");
        assert_eq!(f(&-2e-22), "0");
        let f = tick_format(0.0, 20.0);
        assert_eq!(f(&12.5), "12.5");
        assert_eq!(f(&15.0), "15");
        let f = tick_format(14.7, 15.22);
        assert_eq!(f(&15.05), "15.05");
        assert_eq!(f(&14.7), "14.7");
        let (lo, hi) = y_range(&[Series {
            label: String::new(),
            values: vec![0.0, 0.0],
        }]);
        assert!(lo < 0.0 && hi > 0.0);
    }
}
