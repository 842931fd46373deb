//! The time-series CSV `timeseries.csv`: one header line (unit in each column name; NED
//! components n/e/d, FRD x/y/z) and one line per output row of the [`Recorder`].
//!
//! May use the siblings [`super::recorder`], [`super::row`] and [`super::OutputError`], and
//! `firmware` (the rotor count) only.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use super::recorder::Recorder;
use super::row::Row;
use super::OutputError;

impl Recorder {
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

pub(super) fn csv_line(out: &mut String, r: &Row, rotors: usize, env: bool) {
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
