//! The teaching command `contact` prints Fig. 1 of the paper as CSV; the built-in presets
//! resolve from any folder, and `check --print` gives a preset file that reproduces them.

use std::process::Command;

#[test]
fn contact_prints_the_force_overlap_curve() {
    let out = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args([
            "contact", "--k1", "100", "--kp", "500", "--kc", "50", "--phi-f", "0.05",
        ])
        .args(["--radius", "1.1e-3", "--path", "0,1,0.3,0.8,-0.1"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("delta_m,force_n"));
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let (d, f) = l.split_once(',').unwrap();
            (d.parse().unwrap(), f.parse().unwrap())
        })
        .collect();
    // Four legs of 200 samples plus the starting point.
    assert_eq!(rows.len(), 801);
    // δmax^p = kp/(kp−k1)·φf·d_eff with d_eff = a for two equal particles.
    let ds = 500.0 / 400.0 * 0.05 * 1.1e-3;
    let (d1, f1) = rows[200];
    assert!(
        (d1 - ds).abs() < 1e-12 && (f1 - 100.0 * ds).abs() < 1e-9,
        "{d1} {f1}"
    );
    // Unloading to 0.3 δ* goes below zero (adhesion), bounded by the pull-off force (eq. 1).
    let fmin = rows.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
    let f_m = 50.0 * 400.0 / 550.0 * ds;
    assert!(
        fmin < 0.0 && -fmin <= f_m * (1.0 + 1e-9),
        "min force {fmin}, f_m {f_m}"
    );
    // Separated at the end: no force.
    assert_eq!(rows.last().unwrap().1, 0.0);

    let bad = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args(["contact", "--kp", "50", "--path", "0,1"])
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("kp >= k1"));
}

#[test]
fn built_in_presets_resolve_anywhere_and_print_as_a_preset_file() {
    let dir = std::env::temp_dir().join(format!("shearband-cli-presets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let shearband = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_shearband"))
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap()
    };
    // A folder without presets/: the names are the copies built into the binary.
    let list = shearband(&["presets"]);
    assert!(list.status.success());
    let list = String::from_utf8(list.stdout).unwrap();
    for name in ["quick", "teaching", "standard", "paper"] {
        assert!(list.lines().any(|l| l.starts_with(name)), "{list}");
    }
    let printed = shearband(&["check", "--print", "standard"]);
    assert!(printed.status.success());
    let toml = String::from_utf8(printed.stdout).unwrap();
    std::fs::write(dir.join("mine.toml"), &toml).unwrap();
    let from_file =
        shearband::params::Params::load(dir.join("mine.toml").to_str().unwrap()).unwrap();
    let built_in = shearband::params::Params::from_toml(
        shearband::presets::built_in("standard").unwrap(),
        std::path::Path::new("standard"),
    )
    .unwrap();
    assert_eq!(from_file, built_in);
    // An unknown name is refused with exit 2, naming the presets there are.
    let bad = shearband(&["check", "nope"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("quick, teaching, standard, paper"));
    let _ = std::fs::remove_dir_all(&dir);
}
