//! The [`Recorder`]: collects the runner's [`Row`]s, keeps every `decimation`-th for CSV and
//! plots, and running statistics of all of them for the summary; the estimator settling time.
//!
//! May use the sibling [`super::row`] and `firmware` (the rotor count) only.

use std::collections::VecDeque;

use firmware::airframe::MAX_ROTORS;

use super::row::{norm, EnvSample, Row};

/// Window over which `hover_thrust_n` averages the commanded thrust, s (docs/architecture.md).
pub const HOVER_WINDOW_S: f64 = 2.0;

/// Collects rows; keeps every `decimation`-th for CSV and plots, and running statistics of all.
#[derive(Clone, Debug)]
pub struct Recorder {
    pub(super) decimation: usize,
    pub(super) rows: Vec<Row>,
    pub(super) pushed: usize,
    pub(super) last: Option<Row>,
    pub(super) last_stored: bool,
    pub(super) all_finite: bool,
    pub(super) sum_sq_pos_err: f64,
    pub(super) max_pos_err: f64,
    pub(super) max_vel_err: f64,
    pub(super) max_att_err: f64,
    pub(super) max_rate_err: f64,
    /// (time_s, thrust_n) of the rows within HOVER_WINDOW_S of the latest.
    pub(super) thrust_window: VecDeque<(f64, f64)>,
    /// (time_s, sample) of the rows with an environment sample within HOVER_WINDOW_S.
    pub(super) env_window: VecDeque<(f64, EnvSample)>,
    pub(super) max_effect_torque: f64,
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
    /// The output rows carry environment samples (extra CSV columns and plot).
    pub(super) fn has_env(&self) -> bool {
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
        let fin = last.est6();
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
            let inside = r
                .est6()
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
    pub(super) fn rotor_columns(&self) -> usize {
        self.output_rows()
            .map(|r| r.rotor_count.min(MAX_ROTORS))
            .max()
            .unwrap_or(0)
    }
}
