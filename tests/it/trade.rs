//! `shearband trade` end to end on a tiny bed: one process per setting, each writing its
//! cost; the table names the most accurate setting and the plot is written.

use std::path::Path;

use crate::common::bin::shearband;
use crate::common::scene;

/// Runs `shearband ARGS` in `dir` and requires success.
fn shearband_ok(dir: &Path, args: &[&str]) {
    let out = shearband(dir, args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn trade_runs_each_setting_and_tabulates_cost_and_error() {
    let dir = scene::scratch("trade");
    let params = scene::tiny_params();
    let preset = scene::write_preset(&params, &dir);
    let p = preset.to_str().unwrap();
    let settings = format!("{p},{p}:time.dt_fraction=100");
    let ladder = [
        "trade",
        "--kc",
        "0",
        "--duration",
        "0.02",
        "--out",
        "runs",
        "--report",
        "report",
        "--settings",
        &settings,
    ];
    shearband_ok(&dir, &ladder);
    // Each setting ran for 0.02 s at its own time step: t_c/100 takes twice the steps.
    let cost = |slug: &str| -> shearband::trade::RunCost {
        let path = dir.join("runs/kc0").join(slug).join("run.json");
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
    };
    let (coarse, fine) = (cost("tiny"), cost("tiny_dt_fraction-100"));
    let dt = params.derived().dt;
    assert_eq!(coarse.steps, (0.02 / dt).round() as u64);
    assert_eq!(fine.steps, 2 * coarse.steps);
    assert_eq!(
        coarse.particle_steps,
        coarse.steps * coarse.particles as u64
    );
    assert!(coarse.peak_memory_bytes.unwrap_or(1) > 0 && coarse.wall_seconds > 0.0);
    // The time step does not change the bed: the second setting found the first's.
    let beds = std::fs::read_dir(dir.join("recordings/beds"))
        .unwrap()
        .count();
    assert_eq!(beds, 1, "one settled bed for both settings");
    // The finer step is the reference; both settings are tabulated.
    let table = std::fs::read_to_string(dir.join("report/trade-kc0.md")).unwrap();
    assert!(
        table.contains(&format!(
            "Reference (most accurate run): `{p}:time.dt_fraction=100`"
        )),
        "{table}"
    );
    assert_eq!(table.matches(&format!("| `{p}")).count(), 4, "{table}"); // both tables
    let png = std::fs::read(dir.join("report/trade-kc0.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    // The same ladder into the same folder: its finished runs are refused before anything
    // runs, unless kept (--reuse) or run again (--overwrite).
    let again = shearband(&dir, &ladder);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("runs/kc0/tiny") && stderr.contains("--reuse"),
        "{stderr}"
    );
    let before = std::fs::read(dir.join("runs/kc0/tiny/run.json")).unwrap();
    shearband_ok(&dir, &[&ladder[..], &["--reuse"]].concat());
    assert_eq!(
        std::fs::read(dir.join("runs/kc0/tiny/run.json")).unwrap(),
        before,
        "a kept run is read, not run again"
    );

    // A setting with a bad override is refused before anything runs, naming the field.
    let bad_setting = format!("{p}:time.dt_fraction=2");
    let bad = shearband(
        &dir,
        &[
            "trade",
            "--kc",
            "0",
            "--dry-run",
            "--settings",
            &bad_setting,
        ],
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("time.dt_fraction"));
}

#[test]
fn sweep_tabulates_each_kc_against_table_one() {
    let dir = scene::scratch("sweep");
    let preset = scene::write_preset(&scene::tiny_params(), &dir);
    shearband_ok(
        &dir,
        &[
            "sweep",
            "--kc",
            "0,100",
            "--seeds",
            "1,2",
            "--duration",
            "0.02",
            "--out",
            "runs",
            "--preset",
            preset.to_str().unwrap(),
        ],
    );
    let table = std::fs::read_to_string(dir.join("runs/sweep-tiny.md")).unwrap();
    let rows: Vec<&str> = table
        .lines()
        .filter(|l| l.starts_with("| 0 |") || l.starts_with("| 100 |"))
        .collect();
    assert_eq!(rows.len(), 2, "{table}");
    // Table I's Bo and β for kc = 100 stand next to the measured values, over two seeds.
    assert!(
        rows[1].starts_with("| 100 | 2 | 2.85 |") && rows[1].contains("| 2.259 |"),
        "{}",
        rows[1]
    );
    // Each kc's Bo is the mean ± standard deviation of its two seeds' results files.
    for (kc, row) in [(0, rows[0]), (100, rows[1])] {
        let bo: Vec<f64> = (1..=2)
            .map(|seed| {
                // Task numbers follow the plan: kc outermost, then the seeds.
                let task = if kc == 0 { seed - 1 } else { seed + 1 };
                let path = dir.join(format!("runs/runs/{task}-kc{kc}-seed{seed}/results.json"));
                let r: serde_json::Value =
                    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
                r["bond_number"].as_f64().unwrap()
            })
            .collect();
        let mean = 0.5 * (bo[0] + bo[1]);
        let sd = (bo[0] - bo[1]).abs() / 2f64.sqrt();
        let cell = row.split('|').nth(4).unwrap().trim();
        let expect = if sd == 0.0 {
            format!("{mean:.2}")
        } else {
            format!("{mean:.2} ± {sd:.2}")
        };
        assert_eq!(cell, expect, "{row}");
    }
    // Two seeds prepare two beds, kept with the plan.
    let beds = std::fs::read_dir(dir.join("runs/beds"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension() == Some("bed".as_ref()))
        .count();
    assert_eq!(beds, 2);
    for name in ["sweep-tiny.png", "sweep-tiny-alpha_f0.png"] {
        let png = std::fs::read(dir.join("runs").join(name)).unwrap();
        assert_eq!(&png[1..4], b"PNG", "{name}");
    }
}
