//! A campaign's samples: the base scenario with `[set]` applied, the values of sample k (grid
//! cell and draws), and the scenario they make.
//!
//! Sample k (0-based) lies in grid cell `k / samples`; the cell's values follow the grid keys in
//! sorted order, the last key varying fastest. Each dispersion key is drawn by its own ChaCha8
//! generator (`rand_chacha`), seeded with (master seed, FNV-1a hash of the key) and set to stream
//! k: the draws of sample k are a pure function of (seed, key, k), whatever other keys, shards or
//! threads exist (docs/batch.md).
//!
//! May use [`crate::headless::scenario`], `rand`, `rand_chacha`, `rand_distr`, `toml` and the
//! siblings only.

use std::path::{Path, PathBuf};

use rand::distr::{Distribution, Uniform};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::Normal;

use super::spec::{Dispersion, Spec};
use super::BatchError;
use crate::headless::scenario::Scenario;

/// A loaded campaign: the spec, the base scenario (as TOML, `[set]` applied) and where relative
/// airframe paths resolve.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// The campaign.
    pub spec: Spec,
    /// The spec file's text (kept in `batch.json` so `merge` can rebuild the report).
    pub spec_text: String,
    /// The spec path as given on the command line (used in the replay commands).
    pub spec_path: String,
    base: toml::Value,
    base_dir: Option<PathBuf>,
}

/// 64-bit FNV-1a of `s`: a stable per-key seed component (never changes between releases).
fn fnv1a64(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The generator of `key` for sample `index` under `seed`.
pub fn rng_for(seed: u64, key: &str, index: usize) -> ChaCha8Rng {
    let mut bytes = [0u8; 32];
    bytes[..8].copy_from_slice(&seed.to_le_bytes());
    bytes[8..16].copy_from_slice(&fnv1a64(key).to_le_bytes());
    let mut rng = ChaCha8Rng::from_seed(bytes);
    rng.set_stream(index as u64);
    rng
}

/// One draw of `d` from `rng`.
pub fn draw(d: &Dispersion, rng: &mut ChaCha8Rng) -> toml::Value {
    match d {
        Dispersion::Uniform { min, max } => toml::Value::Float(
            Uniform::new_inclusive(*min, *max)
                .map(|u| u.sample(rng))
                .unwrap_or(*min),
        ),
        Dispersion::Normal { mean, sigma } => toml::Value::Float(
            Normal::new(*mean, *sigma)
                .map(|n| n.sample(rng))
                .unwrap_or(*mean),
        ),
        Dispersion::List(values) => {
            let i = rng.random_range(0..values.len() as u64) as usize;
            values[i].clone()
        }
    }
}

/// One segment of a dotted key: `name` or `name[index]`.
fn segment(seg: &str) -> Option<(&str, Option<usize>)> {
    match seg.split_once('[') {
        None => (!seg.is_empty()).then_some((seg, None)),
        Some((name, rest)) => {
            let idx = rest.strip_suffix(']')?.parse().ok()?;
            (!name.is_empty()).then_some((name, Some(idx)))
        }
    }
}

/// Set `key` (dotted, `a.b[2]`) in `root` to `value`. Missing tables are created (the schema
/// check then names an unknown key); an index needs the array to exist in the base.
pub fn set_path(root: &mut toml::Value, key: &str, value: toml::Value) -> Result<(), String> {
    let segs: Vec<&str> = key.split('.').collect();
    let mut cur = root;
    for (i, seg) in segs.iter().enumerate() {
        let (name, idx) =
            segment(seg).ok_or_else(|| format!("`{seg}` is not a key (name or name[index])"))?;
        let last = i + 1 == segs.len();
        let table = cur
            .as_table_mut()
            .ok_or_else(|| format!("`{}` is not a table", segs[..i].join(".")))?;
        match idx {
            None if last => {
                table.insert(name.to_string(), value);
                return Ok(());
            }
            None => {
                cur = table
                    .entry(name.to_string())
                    .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            }
            Some(k) => {
                let arr = table
                    .get_mut(name)
                    .ok_or_else(|| {
                        format!(
                            "`{}` is not set in the base scenario: set the whole array there (or in \
                             [set]) to disperse one element",
                            segs[..i]
                                .iter()
                                .chain(std::iter::once(&name))
                                .copied()
                                .collect::<Vec<_>>()
                                .join(".")
                        )
                    })?
                    .as_array_mut()
                    .ok_or_else(|| format!("`{name}` is not an array"))?;
                let len = arr.len();
                let slot = arr
                    .get_mut(k)
                    .ok_or_else(|| format!("index {k} is out of range (`{name}` has {len})"))?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                cur = slot;
            }
        }
    }
    Ok(())
}

impl Campaign {
    /// Read the spec file at `path`, load its base scenario and check every `[set]`,
    /// `[dispersion]` and `[grid]` key against the scenario schema and its ranges (each list
    /// value, each grid value, both ends of a uniform and the mean of a normal are tried).
    pub fn load(path: &Path) -> Result<Self, BatchError> {
        // An unreadable or non-UTF-8 spec is bad input (exit 2), as `octolink run` treats a
        // scenario file.
        let text = std::fs::read_to_string(path).map_err(|e| BatchError::Spec {
            key: "SPEC".into(),
            message: format!("{}: cannot read: {e}", path.display()),
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let spec = Spec::parse(&text, &stem)?;
        let dir = path.parent().unwrap_or_else(|| Path::new(""));
        let scenario_path = dir.join(&spec.scenario);
        let base = Scenario::from_file(&scenario_path).map_err(|e| BatchError::Spec {
            key: "scenario".to_string(),
            message: e.to_string(),
        })?;
        let base_dir = base.base_dir.clone();
        let mut value = toml::Value::try_from(&base).map_err(|e| BatchError::Spec {
            key: "scenario".to_string(),
            message: e.to_string(),
        })?;
        for (k, v) in &spec.set {
            set_path(&mut value, k, v.clone()).map_err(|m| BatchError::Spec {
                key: format!("set.{k}"),
                message: m,
            })?;
        }
        let campaign = Self {
            spec,
            spec_text: text,
            spec_path: path.display().to_string(),
            base: value,
            base_dir,
        };
        campaign.build(&[]).map_err(|m| BatchError::Spec {
            key: "set".to_string(),
            message: m,
        })?;
        campaign.check_keys()?;
        Ok(campaign)
    }

    fn check_keys(&self) -> Result<(), BatchError> {
        let mut tries: Vec<(String, String, toml::Value)> = Vec::new();
        for (k, d) in &self.spec.dispersion {
            let vals = match d {
                Dispersion::Uniform { min, max } => {
                    vec![toml::Value::Float(*min), toml::Value::Float(*max)]
                }
                Dispersion::Normal { mean, .. } => vec![toml::Value::Float(*mean)],
                Dispersion::List(v) => v.clone(),
            };
            tries.extend(
                vals.into_iter()
                    .map(|v| (format!("dispersion.{k}"), k.clone(), v)),
            );
        }
        for (k, vals) in &self.spec.grid {
            tries.extend(
                vals.iter()
                    .map(|v| (format!("grid.{k}"), k.clone(), v.clone())),
            );
        }
        for (name, key, v) in tries {
            self.build(&[(key.clone(), v.clone())])
                .map_err(|m| BatchError::Spec {
                    key: name,
                    message: format!("= {v}: {m}"),
                })?;
        }
        Ok(())
    }

    /// The base scenario with `values` applied, parsed against the schema and validated.
    pub fn build(&self, values: &[(String, toml::Value)]) -> Result<Scenario, String> {
        let mut v = self.base.clone();
        for (k, x) in values {
            set_path(&mut v, k, x.clone())?;
        }
        let mut sc: Scenario = v
            .try_into()
            .map_err(|e: toml::de::Error| e.to_string().trim_end().replace('\n', " "))?;
        sc.base_dir = self.base_dir.clone();
        sc.validate().map_err(|e| e.to_string())?;
        Ok(sc)
    }

    /// The values of sample `index`, in [`Spec::value_keys`] order.
    pub fn values(&self, index: usize) -> Vec<(String, toml::Value)> {
        let s = &self.spec;
        let mut out = Vec::with_capacity(s.grid.len() + s.dispersion.len());
        let mut cell = index / s.samples;
        let mut grid: Vec<(String, toml::Value)> = Vec::with_capacity(s.grid.len());
        for (k, vals) in s.grid.iter().rev() {
            grid.push((k.clone(), vals[cell % vals.len()].clone()));
            cell /= vals.len();
        }
        out.extend(grid.into_iter().rev());
        for (k, d) in &s.dispersion {
            let mut rng = rng_for(s.seed, k, index);
            out.push((k.clone(), draw(d, &mut rng)));
        }
        out
    }

    /// The scenario of sample `index` (an error message when its draws make it invalid).
    pub fn scenario(&self, index: usize) -> Result<Scenario, String> {
        let mut sc = self.build(&self.values(index))?;
        sc.name = Some(format!("{}-sample-{index}", self.spec.name));
        Ok(sc)
    }
}
