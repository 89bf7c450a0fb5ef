//! Repository checks: the crate boundaries of `docs/ARCHITECTURE.md` hold in `cargo metadata`.
//!
//! ```text
//! elm-core <- state-prediction <---+------------+
//! icub-kinematics <----------------+-- tool-use <-+-- hysteresis-experiments <- xtask
//! stick-tool <---------------------+------------+
//! ```

use std::collections::BTreeMap;
use std::process::Command;

/// The workspace-internal dependencies each package may have (normal and build dependencies;
/// dev-dependencies are not edges of the library graph).
const ALLOWED: &[(&str, &[&str])] = &[
    ("elm-core", &[]),
    ("state-prediction", &["elm-core"]),
    ("icub-kinematics", &[]),
    ("stick-tool", &[]),
    // The coupled model: nets, arms and tools meet here (no paper protocol).
    (
        "tool-use",
        &[
            "elm-core",
            "state-prediction",
            "icub-kinematics",
            "stick-tool",
        ],
    ),
    (
        "hysteresis-experiments",
        &[
            "elm-core",
            "state-prediction",
            "icub-kinematics",
            "stick-tool",
            "tool-use",
        ],
    ),
    // xtask writes the URDF fixture from the DH table that icub-kinematics holds, and runs
    // tool-use's arm-and-tool pipeline (`cargo xtask tool-use`).
    (
        "xtask",
        &["hysteresis-experiments", "icub-kinematics", "tool-use"],
    ),
];

/// External crates that would break a boundary: the learning crates know nothing of robots
/// or geometry, the kinematics crate nothing of learning, the tool crate nothing of either.
const FORBIDDEN_EXTERNAL: &[(&str, &[&str])] = &[
    ("elm-core", &["glam", "urdf-rs", "k"]),
    ("state-prediction", &["glam", "urdf-rs", "k"]),
    ("icub-kinematics", &["faer"]),
    ("stick-tool", &["faer", "urdf-rs"]),
    ("tool-use", &["urdf-rs", "plotters"]),
];

fn metadata() -> serde_json::Value {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("cargo metadata prints JSON")
}

/// Package name -> names of its normal and build dependencies.
fn dependency_graph() -> BTreeMap<String, Vec<String>> {
    let meta = metadata();
    let mut graph = BTreeMap::new();
    for pkg in meta["packages"].as_array().unwrap() {
        let deps = pkg["dependencies"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|d| d["kind"].is_null() || d["kind"] == "build")
            .map(|d| d["name"].as_str().unwrap().to_owned())
            .collect();
        graph.insert(pkg["name"].as_str().unwrap().to_owned(), deps);
    }
    graph
}

#[test]
fn internal_edges_are_the_documented_ones() {
    let graph = dependency_graph();
    let internal: Vec<&str> = ALLOWED.iter().map(|(name, _)| *name).collect();
    assert_eq!(
        graph.keys().map(String::as_str).collect::<Vec<_>>(),
        {
            let mut v = internal.clone();
            v.sort();
            v
        },
        "workspace members changed: update ALLOWED and docs/ARCHITECTURE.md"
    );
    for (name, allowed) in ALLOWED {
        for dep in &graph[*name] {
            if internal.contains(&dep.as_str()) {
                assert!(
                    allowed.contains(&dep.as_str()),
                    "{name} depends on {dep}, an edge not in docs/ARCHITECTURE.md"
                );
            }
        }
    }
}

#[test]
fn no_crate_crosses_its_domain() {
    let graph = dependency_graph();
    for (name, forbidden) in FORBIDDEN_EXTERNAL {
        for dep in &graph[*name] {
            assert!(
                !forbidden.contains(&dep.as_str()),
                "{name} must not depend on {dep}"
            );
        }
    }
}
