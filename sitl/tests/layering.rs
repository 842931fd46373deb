//! The layout of `docs/architecture.md` holds: inside `sitl`, no wing imports a wing above it
//! (main -> realtime -> {mavlink, headless} -> storage -> physics -> firmware), and no source file grows past
//! one sitting.

use std::fs;
use std::path::{Path, PathBuf};

/// The wings below `sitl/src` and the wings each may name with `crate::`.
const ALLOWED: &[(&str, &[&str])] = &[
    ("physics", &["physics"]),
    ("storage", &["storage", "physics"]),
    ("mavlink", &["mavlink", "storage", "physics"]),
    ("headless", &["headless", "storage", "physics"]),
    (
        "realtime",
        &["realtime", "mavlink", "headless", "storage", "physics"],
    ),
];

/// Longest source file, lines: one sitting.
const MAX_LINES: usize = 500;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).expect("readable source dir") {
        let path = entry.expect("dir entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every `crate::<wing>` named in `text` outside comments.
fn wings_named(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for line in text.lines() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + "crate::".len()..];
            let wing: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            found.push(wing);
        }
    }
    found
}

#[test]
fn no_wing_imports_upward() {
    let src = manifest_dir().join("src");
    let mut violations = Vec::new();
    for (wing, allowed) in ALLOWED {
        let mut files = Vec::new();
        rust_files(&src.join(wing), &mut files);
        assert!(!files.is_empty(), "wing {wing} has no files");
        for file in files {
            let text = fs::read_to_string(&file).expect("utf-8 source");
            for named in wings_named(&text) {
                if !allowed.contains(&named.as_str()) {
                    violations.push(format!("{} names crate::{named}", file.display()));
                }
            }
        }
    }
    assert!(
        violations.is_empty(),
        "upward imports:\n{}",
        violations.join("\n")
    );
}

#[test]
fn wings_named_reads_paths_not_comments() {
    let text = "use crate::physics::plant::Plant; // crate::realtime\n  crate::mavlink::geo::x()";
    assert_eq!(wings_named(text), vec!["physics", "mavlink"]);
}

#[test]
fn source_files_fit_one_sitting() {
    let root = manifest_dir().join("..");
    let mut files = Vec::new();
    for dir in [
        "sitl/src",
        "sitl/tests",
        "sitl/benches",
        "sitl/examples",
        "firmware/src",
        "firmware/tests",
    ] {
        rust_files(&root.join(dir), &mut files);
    }
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let n = fs::read_to_string(f).expect("utf-8 source").lines().count();
            (n > MAX_LINES).then(|| format!("{}: {n} lines", f.display()))
        })
        .collect();
    assert!(
        long.is_empty(),
        "files over {MAX_LINES} lines:\n{}",
        long.join("\n")
    );
}
