//! Unit tests of the campaign file, the draws, the grid and the shards (the end-to-end runs,
//! merge bytes and the Dask driver are tested in `tests/test_batch*.py` on the binary).

use std::path::Path;

use super::sample::set_path;
use super::shard::Shard;
use super::spec::{Dispersion, Spec};
use super::{BatchError, Campaign};

const BASE: &str = "duration_s = 0.5\n[plant]\nideal_actuators = true\n";

fn campaign(dir: &Path, spec: &str) -> Result<Campaign, BatchError> {
    std::fs::write(dir.join("base.toml"), BASE).unwrap();
    let p = dir.join("spec.toml");
    std::fs::write(&p, spec).unwrap();
    Campaign::load(&p)
}

fn key_of(e: &BatchError) -> String {
    match e {
        BatchError::Spec { key, .. } => key.clone(),
        other => panic!("not a key error: {other}"),
    }
}

#[test]
fn bad_campaigns_name_the_key() {
    let d = tempfile::tempdir().unwrap();
    let head = "scenario = \"base.toml\"\nsamples = 4\n";
    let cases = [
        ("scenario = \"base.toml\"\nsamples = 0\n", "samples"),
        (
            &*format!("{head}[dispersion]\n\"plant.mass_kgg\" = {{ uniform = {{ min = 1, max = 2 }} }}\n"),
            "dispersion.plant.mass_kgg",
        ),
        (
            &*format!("{head}[dispersion.plant]\nmass_kg = {{ normal = {{ mean = 1.5, sigma = -0.1 }} }}\n"),
            "dispersion.plant.mass_kg",
        ),
        (
            &*format!("{head}[dispersion]\n\"plant.mass_kg\" = {{ uniform = {{ min = 2, max = 1 }} }}\n"),
            "dispersion.plant.mass_kg",
        ),
        (
            &*format!("{head}[dispersion]\n\"plant.mass_kg\" = {{ uniform = {{ min = -1, max = 1 }} }}\n"),
            "dispersion.plant.mass_kg",
        ),
        (
            &*format!("{head}[[threshold]]\nmetric = \"wall_time_s\"\nmax = 1\n"),
            "threshold[0]",
        ),
        (
            &*format!("{head}[grid]\n\"controller.kind\" = [\"geometric\", \"pid\"]\n"),
            "grid.controller.kind",
        ),
        (
            &*format!("{head}[dispersion]\n\"plant.inertia_kgm2[0]\" = {{ list = [1.0] }}\n"),
            "dispersion.plant.inertia_kgm2[0]",
        ),
    ];
    for (text, key) in cases {
        let e = campaign(d.path(), text).unwrap_err();
        assert!(e.is_bad_input(), "{e}");
        assert_eq!(key_of(&e), key, "{e}");
        assert!(e.to_string().starts_with(key), "{e}");
    }
    let e = campaign(d.path(), &format!("{head}bogus = 1\n")).unwrap_err();
    assert!(
        matches!(e, BatchError::Parse(ref m) if m.contains("bogus")),
        "{e}"
    );
}

#[test]
fn draws_are_a_function_of_seed_key_and_index() {
    let d = tempfile::tempdir().unwrap();
    let one = "scenario = \"base.toml\"\nsamples = 50\nseed = 7\n[dispersion]\n\
               \"plant.mass_kg\" = { normal = { mean = 1.5, sigma = 0.1 } }\n";
    let a = campaign(d.path(), one).unwrap();
    let b = campaign(d.path(), one).unwrap();
    let two = format!("{one}\"plant.force_ned_n[0]\" = {{ uniform = {{ min = -1, max = 1 }} }}\n");
    let c = campaign(d.path(), &two).unwrap();
    let other_seed = campaign(d.path(), &one.replace("seed = 7", "seed = 8")).unwrap();
    let mass = |c: &Campaign, k: usize| {
        c.values(k)
            .into_iter()
            .find(|(key, _)| key == "plant.mass_kg")
            .and_then(|(_, v)| v.as_float())
            .unwrap()
    };
    let mut distinct = std::collections::BTreeSet::new();
    for k in (0..50).rev() {
        assert_eq!(mass(&a, k), mass(&b, k));
        // Another key does not move this key's draws.
        assert_eq!(mass(&a, k), mass(&c, k));
        assert_ne!(mass(&a, k), mass(&other_seed, k));
        distinct.insert(mass(&a, k).to_bits());
    }
    assert_eq!(distinct.len(), 50);
    let mean = (0..50).map(|k| mass(&a, k)).sum::<f64>() / 50.0;
    assert!((mean - 1.5).abs() < 0.05, "{mean}");
    // The sample scenario carries the draw.
    let sc = c.scenario(3).unwrap();
    assert_eq!(sc.plant.mass_kg, Some(mass(&c, 3)));
    assert!((-1.0..=1.0).contains(&sc.plant.force_ned_n[0]));
}

#[test]
fn grid_cells_vary_the_last_key_fastest() {
    let d = tempfile::tempdir().unwrap();
    let c = campaign(
        d.path(),
        "scenario = \"base.toml\"\nsamples = 2\n[grid]\n\"estimator.order\" = [1, 2]\n\
         \"estimator.pole\" = [10.0, 20.0, 30.0]\n[set]\n\"estimator.enabled\" = true\n",
    )
    .unwrap();
    assert_eq!(c.spec.cells(), 6);
    assert_eq!(c.spec.total(), 12);
    let v = |k: usize| {
        c.values(k)
            .into_iter()
            .map(|(_, v)| v.to_string())
            .collect::<Vec<_>>()
    };
    assert_eq!(v(0), ["1", "10.0"]);
    assert_eq!(v(1), ["1", "10.0"]);
    assert_eq!(v(2), ["1", "20.0"]);
    assert_eq!(v(6), ["2", "10.0"]);
    assert_eq!(v(11), ["2", "30.0"]);
    assert!(c.scenario(11).unwrap().estimator.enabled);
}

#[test]
fn shards_cover_every_sample_once() {
    for total in [1usize, 7, 1000] {
        for n in [1usize, 2, 3, 8] {
            let mut next = 0;
            for i in 0..n {
                let r = Shard { index: i, count: n }.range(total);
                assert_eq!(r.start, next);
                next = r.end;
            }
            assert_eq!(next, total);
        }
    }
    assert_eq!(Shard::parse("2/5").unwrap(), Shard { index: 2, count: 5 });
    for bad in ["5/5", "1/0", "x/2", "3", "-1/2"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn paths_set_nested_values_and_refuse_bad_indices() {
    let mut v: toml::Value = toml::from_str("[plant]\nforce_ned_n = [0.0, 0.0, 0.0]\n").unwrap();
    set_path(&mut v, "plant.force_ned_n[1]", toml::Value::Float(2.0)).unwrap();
    assert_eq!(v["plant"]["force_ned_n"][1].as_float(), Some(2.0));
    assert!(set_path(&mut v, "plant.force_ned_n[3]", toml::Value::Float(1.0)).is_err());
    assert!(set_path(&mut v, "plant.inertia_kgm2[0]", toml::Value::Float(1.0)).is_err());
    assert!(set_path(&mut v, "plant.force_ned_n[x]", toml::Value::Float(1.0)).is_err());
}

#[test]
fn spec_text_alone_parses() {
    let s = Spec::parse(
        "scenario = \"x.toml\"\nsamples = 3\n[dispersion.plant]\nmass_kg = { list = [1.2, 1.4] }\n",
        "stem",
    )
    .unwrap();
    assert_eq!(s.name, "stem");
    assert_eq!(
        s.dispersion["plant.mass_kg"],
        Dispersion::List(vec![toml::Value::Float(1.2), toml::Value::Float(1.4)])
    );
}
