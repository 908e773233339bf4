//! The teaching command `contact` prints Fig. 1 of the paper as CSV; the built-in presets
//! resolve from any folder, and `check --print` gives a preset file that reproduces them; a
//! run whose stderr is not a terminal (a batch job's log) reports its progress in plain lines.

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

#[test]
fn a_run_logged_to_a_file_reports_its_progress_every_five_percent() {
    use crate::common::bin::{ok, shearband};
    use crate::common::scene;
    let params = scene::tiny_params();
    let dir = scene::scratch("progress-log");
    let preset = scene::write_preset(&params, &dir);
    let duration = 0.01;
    let out = ok(shearband(
        &dir,
        &[
            "run",
            "--preset",
            preset.to_str().unwrap(),
            "--duration",
            &duration.to_string(),
            "--no-record",
        ],
    ));
    let text = String::from_utf8_lossy(&out.stderr);
    let lines: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("% of the run"))
        .collect();
    // One line at each 5 % of the run but the last: 19.
    assert_eq!(lines.len(), 19, "{text}");
    for (k, line) in lines.iter().enumerate() {
        let percent: f64 = line.split(" % ").next().unwrap().parse().unwrap();
        let steps: Vec<u64> = line
            .split_once('(')
            .unwrap()
            .1
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        let (step, target) = (steps[0], steps[1]);
        // The k-th line comes at the first chunk (1/200 of the run) past 5(k + 1) %.
        let expected = 5.0 * (k + 1) as f64;
        assert!(
            percent >= expected - 0.5 && percent <= expected + 1.0,
            "{line}"
        );
        assert!(step < target, "{line}");
        // The state it names is at that step: t = step · dt of a run of `duration`.
        let t: f64 = line
            .split("t = ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            (t - duration * step as f64 / target as f64).abs() < 1e-3,
            "{line}"
        );
        assert!(
            line.contains("particle-steps/s, about ") && line.ends_with(" to go"),
            "{line}"
        );
    }
}
