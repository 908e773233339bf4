//! The README's Python snippet, run on a fresh run's outputs with pandas and the Rerun SDK
//! of the pinned version: the tables, results.json and the recording are readable by the
//! tools a researcher analyses them with. Skipped, saying why, where Python lacks pandas
//! or rerun-sdk (CI installs both, `.ci/run`).

use std::process::Command;

use crate::common::scene;

/// The fenced Python block that follows the README's `python-snippet` marker.
fn readme_snippet() -> String {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    let after = readme
        .split("<!-- python-snippet")
        .nth(1)
        .expect("README has the python-snippet marker");
    let block = after.split("```python\n").nth(1).expect("a python block");
    block.split("\n```").next().unwrap().to_string()
}

#[test]
fn the_readme_snippet_reads_results_tables_and_the_recording() {
    let probe = Command::new("python3")
        .args([
            "-c",
            "import pandas, datafusion, rerun; print(rerun.__version__)",
        ])
        .output();
    let version = match probe {
        Ok(o) if o.status.success() => String::from_utf8_lossy(&o.stdout).trim().to_string(),
        _ => {
            eprintln!(
                "skipped: python3 with pandas and rerun-sdk[datafusion] is not installed here"
            );
            return;
        }
    };
    assert_eq!(
        version, "0.36.3",
        "the snippet is written for the pinned Rerun SDK"
    );
    let dir = scene::scratch("python-snippet");
    let mut params = scene::tiny_params();
    params.drive.duration = 0.03;
    let preset = scene::write_preset(&params, &dir);
    let run = Command::new(env!("CARGO_BIN_EXE_shearband"))
        .args(["run", "--preset", preset.to_str().unwrap(), "--kc", "50"])
        .args(["--out", "recordings/teaching-kc50.rrd"])
        .args(["--results", "recordings/teaching-kc50.results"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let out = Command::new("python3")
        .args(["-c", &readme_snippet()])
        .current_dir(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The H it printed is the one results.json holds, and the recording had frames.
    let results: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("recordings/teaching-kc50.results/results.json"))
            .unwrap(),
    )
    .unwrap();
    let h = results["fill_height"].as_f64().unwrap();
    assert!(stdout.contains(&format!("H = {h} m")), "{stdout}");
    let frames: usize = stdout
        .lines()
        .last()
        .and_then(|l| l.strip_suffix(" frames"))
        .and_then(|l| l.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no frame count in {stdout}"));
    assert!(frames >= 5, "{frames} frames in the recording's stats");
    assert!(stdout.contains("/stats/"), "{stdout}");
}
