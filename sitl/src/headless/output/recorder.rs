//! The [`Recorder`]: running statistics of every controller step for the summary, every
//! `decimation`-th [`Row`] (and the last) for CSV and plots; the estimator settling time.
//!
//! Two ways in. [`Recorder::push`] takes a full row per step. The headless runner's fast path,
//! [`Recorder::push_step`], takes the cheap [`StepSample`] of every step and builds the full row
//! (Euler angles and all) only for the steps it keeps, into rows preallocated by
//! [`Recorder::with_capacity`]; [`Recorder::finish`] then hands it the last row. Both give the
//! same statistics and rows, bit for bit. Files are written after the loop (`csv`, `plots`).
//!
//! May use the sibling [`super::row`] and `firmware` (the rotor count) only.

use std::collections::VecDeque;

use firmware::airframe::MAX_ROTORS;

use super::row::{norm, EnvSample, Row, StepSample};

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
    /// Squared maxima (sqrt is monotonic: the root of the largest square is the largest norm,
    /// bit for bit, with one root per run instead of one per step).
    pub(super) max_sq_vel_err: f64,
    pub(super) max_sq_att_err: f64,
    pub(super) max_sq_rate_err: f64,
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

/// ||v||^2, computed as [`norm`] does before its root.
fn norm_sq(v: &[f64; 3]) -> f64 {
    v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
}

fn nan_max(acc: f64, v: f64) -> f64 {
    if v.is_nan() {
        acc
    } else {
        acc.max(v)
    }
}

/// Append (time_s, value) and drop the entries older than [`HOVER_WINDOW_S`] before it.
fn push_windowed<T>(window: &mut VecDeque<(f64, T)>, time_s: f64, value: T) {
    window.push_back((time_s, value));
    while let Some(&(t0, _)) = window.front() {
        if t0 < time_s - HOVER_WINDOW_S - 1e-9 {
            window.pop_front();
        } else {
            break;
        }
    }
}

impl Recorder {
    /// Keep one row in `decimation` (>= 1; 0 is treated as 1) for CSV and plots.
    pub fn new(decimation: usize) -> Self {
        Self::with_capacity(decimation, 0, 0.0)
    }

    /// As [`Recorder::new`], with room allocated up front for `steps` pushed steps (the kept rows)
    /// and for the [`HOVER_WINDOW_S`] windows of steps `step_dt_s` apart (s; 0 = unknown), so
    /// that recording allocates nothing in the loop.
    pub fn with_capacity(decimation: usize, steps: usize, step_dt_s: f64) -> Self {
        let decimation = decimation.max(1);
        let window = if step_dt_s > 0.0 {
            ((HOVER_WINDOW_S / step_dt_s).ceil() as usize + 2).min(steps + 1)
        } else {
            0
        };
        Self {
            decimation,
            rows: Vec::with_capacity(steps / decimation + 2),
            pushed: 0,
            last: None,
            last_stored: false,
            all_finite: true,
            sum_sq_pos_err: 0.0,
            max_pos_err: 0.0,
            max_sq_vel_err: 0.0,
            max_sq_att_err: 0.0,
            max_sq_rate_err: 0.0,
            thrust_window: VecDeque::with_capacity(window),
            env_window: VecDeque::new(),
            max_effect_torque: 0.0,
        }
    }

    /// Record one sample (call once per controller step, in time order).
    pub fn push(&mut self, row: Row) {
        self.push_step(&row.step_sample(), || row);
        self.last = Some(row);
    }

    /// Will the row of the next pushed step be kept for CSV and plots?
    pub fn keeps_next(&self) -> bool {
        self.pushed.is_multiple_of(self.decimation)
    }

    /// Record one controller step (in time order) from its statistics; `row` is called for the
    /// full row only when that row is kept ([`Recorder::keeps_next`]). After the last step, call
    /// [`Recorder::finish`] with its row (the summary's final values and the CSV's last line).
    #[inline]
    pub fn push_step(&mut self, s: &StepSample, row: impl FnOnce() -> Row) {
        let e_p = norm(&s.pos_err_m);
        if s.finite {
            self.sum_sq_pos_err += e_p * e_p;
        } else {
            self.all_finite = false;
        }
        self.max_pos_err = nan_max(self.max_pos_err, e_p);
        self.max_sq_vel_err = nan_max(self.max_sq_vel_err, norm_sq(&s.vel_err_m_s));
        self.max_sq_att_err = nan_max(self.max_sq_att_err, norm_sq(&s.att_err));
        self.max_sq_rate_err = nan_max(self.max_sq_rate_err, norm_sq(&s.rate_err_rad_s));
        push_windowed(&mut self.thrust_window, s.time_s, s.thrust_n);
        if let Some(e) = s.env {
            self.max_effect_torque = nan_max(self.max_effect_torque, norm(&e.effect_torque_frd_nm));
            push_windowed(&mut self.env_window, s.time_s, *e);
        }
        self.last_stored = self.keeps_next();
        if self.last_stored {
            let r = row();
            self.rows.push(r);
            self.last = Some(r);
        }
        self.pushed += 1;
    }

    /// The row of the last step pushed with [`Recorder::push_step`] (its final values; kept for
    /// the CSV when it was not kept already).
    pub fn finish(&mut self, last: Row) {
        self.last = Some(last);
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
