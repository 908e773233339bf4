//! A plan on a real single-node Slurm (tests/it/common/slurm.rs): the job array of four tiny
//! runs and its dependent collect job, and a task requeued twice mid-run (by `scontrol
//! requeue` and by the time-limit warning) that ends in the state of an uninterrupted run.
//!
//! Skipped, saying why, where Slurm cannot run (not root, or its programs absent);
//! `SHEARBAND_REQUIRE_SLURM` (set by .ci/run) turns the skip into a failure.

use std::path::Path;
use std::process::Output;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::common::scene;
use crate::common::slurm::{Cluster, unavailable};

/// One cluster at a time: the tests share the machine's cores and its node name.
static SERIAL: Mutex<()> = Mutex::new(());

fn skip() -> bool {
    let Some(why) = unavailable() else {
        return false;
    };
    assert!(
        std::env::var_os("SHEARBAND_REQUIRE_SLURM").is_none(),
        "SHEARBAND_REQUIRE_SLURM is set, but {why}"
    );
    eprintln!("skipping the Slurm test: {why}");
    true
}

/// `shearband ARGS` in `dir`, which must succeed.
fn shearband(dir: &Path, args: &[&str]) -> Output {
    crate::common::bin::ok(crate::common::bin::shearband(dir, args))
}

/// Submits the plan's array and collect job (`bash DIR/sweep.sbatch`); their job ids.
/// The jobs get no RAYON_NUM_THREADS, so that the tasks take SLURM_CPUS_PER_TASK.
fn submit(cluster: &Cluster, dir: &Path, study: &str) -> (String, String) {
    let script = dir.join(study).join("sweep.sbatch");
    let out = cluster
        .command("bash", &[script.to_str().unwrap()])
        .current_dir(dir)
        .env_remove("RAYON_NUM_THREADS")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let words: Vec<&str> = text.split_whitespace().collect();
    let after = |w: &str| {
        let k = words.iter().position(|x| *x == w).expect(&text);
        words[k + 1].to_string()
    };
    (after("array"), words.last().expect(&text).to_string())
}

/// The "state hash XXXXXXXXXXXXXXXX" a run prints last.
fn last_hash(log: &str) -> String {
    let k = log.rfind("state hash ").expect(log);
    log[k + 11..k + 27].to_string()
}

#[test]
fn a_job_array_and_its_collect_job_run_on_slurm() {
    if skip() {
        return;
    }
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let t_test = Instant::now();
    let dir = scene::scratch("slurm-array");
    let cluster = Cluster::start(&dir.join("cluster"));
    eprintln!(
        "slurm: munged, slurmctld and slurmd up (node idle) in {:.2} s",
        cluster.started_in.as_secs_f64()
    );
    let preset = scene::write_preset(&scene::tiny_params(), &dir);
    shearband(
        &dir,
        &[
            "plan",
            "--preset",
            preset.to_str().unwrap(),
            "--kc",
            "0,100",
            "--seeds",
            "1,2",
            "--out",
            "study",
            "--cpus-per-task",
            "1",
            "--max-running",
            "2",
        ],
    );
    let t0 = Instant::now();
    let (array, collect) = submit(&cluster, &dir, "study");
    cluster.wait(
        "the array and its collect job",
        Duration::from_secs(300),
        || cluster.idle(),
    );
    let wall = t0.elapsed();
    // sbatch --wait could return 0 for a collect job cancelled as DependencyNeverSatisfied:
    // every job's own state is read instead.
    let tasks = cluster.jobs(&array);
    assert_eq!(tasks.len(), 4, "{tasks:?}");
    for t in &tasks {
        assert_eq!(
            (t["JobState"].as_str(), t["ExitCode"].as_str()),
            ("COMPLETED", "0:0"),
            "task {}: {t:?}",
            t["ArrayTaskId"]
        );
    }
    let job = &cluster.jobs(&collect)[0];
    assert_eq!(job["JobState"], "COMPLETED", "{job:?}");

    // The collected table: each kc's Bo is the mean ± sd of its two seeds' results.
    let study = dir.join("study");
    let table = std::fs::read_to_string(study.join("sweep-tiny.md")).unwrap();
    for (kc, tasks) in [(0, [0, 1]), (100, [2, 3])] {
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("| {kc} | 2 |")))
            .unwrap_or_else(|| panic!("no row for kc = {kc} over two seeds:\n{table}"));
        let bo: Vec<f64> = tasks
            .iter()
            .zip([1, 2])
            .map(|(task, seed)| {
                let folder = study.join(format!("runs/{task}-kc{kc}-seed{seed}"));
                let r: serde_json::Value = serde_json::from_str(
                    &std::fs::read_to_string(folder.join("results.json")).unwrap(),
                )
                .unwrap();
                let cost: serde_json::Value = serde_json::from_str(
                    &std::fs::read_to_string(folder.join("run.json")).unwrap(),
                )
                .unwrap();
                assert_eq!(cost["threads"], 1, "SLURM_CPUS_PER_TASK=1 gives one thread");
                r["bond_number"].as_f64().unwrap()
            })
            .collect();
        let (mean, sd) = (0.5 * (bo[0] + bo[1]), (bo[0] - bo[1]).abs() / 2f64.sqrt());
        let cell = row.split('|').nth(4).unwrap().trim();
        let expect = if sd == 0.0 {
            format!("{mean:.2}")
        } else {
            format!("{mean:.2} ± {sd:.2}")
        };
        assert_eq!(cell, expect, "{row}");
    }
    assert!(!table.contains("Not in the table"), "{table}");
    let csv = std::fs::read_to_string(study.join("sweep-tiny.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    for name in ["sweep-tiny.png", "sweep-tiny-alpha_f0.png"] {
        assert_eq!(&std::fs::read(study.join(name)).unwrap()[1..4], b"PNG");
    }
    let collect_log =
        std::fs::read_to_string(study.join(format!("logs/collect-{collect}.out"))).unwrap();
    assert!(collect_log.contains("report: "), "{collect_log}");
    eprintln!(
        "slurm: 4-task array (%2, 1 CPU each) and its collect job finished in {:.1} s; \
         test {:.1} s",
        wall.as_secs_f64(),
        t_test.elapsed().as_secs_f64()
    );
}

#[test]
fn a_requeued_task_ends_in_the_state_of_an_uninterrupted_run() {
    if skip() {
        return;
    }
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let t_test = Instant::now();
    let dir = scene::scratch("slurm-requeue");
    let mut params = scene::tiny_params();
    params.drive.duration = 0.5;
    let preset = scene::write_preset(&params, &dir);
    let plan = |out: &str| {
        shearband(
            &dir,
            &[
                "plan",
                "--preset",
                preset.to_str().unwrap(),
                "--kc",
                "50",
                "--out",
                out,
                "--cpus-per-task",
                "1",
            ],
        );
    };
    // The uninterrupted run: the same plan in another folder, run here.
    plan("reference");
    let reference = shearband(&dir, &["run", "--plan", "reference", "--task", "0"]);
    let reference = last_hash(&String::from_utf8_lossy(&reference.stderr));

    plan("study");
    let cluster = Cluster::start(&dir.join("cluster"));
    let (array, collect) = submit(&cluster, &dir, "study");
    let task = format!("{array}_0");
    let checkpoint = dir.join("study/runs/0-kc50-seed1/run.ckpt");
    let log_path = dir.join(format!("study/logs/{array}_0.out"));
    let log = || std::fs::read_to_string(&log_path).unwrap_or_default();
    let limit = Duration::from_secs(120);
    cluster.wait("the task to write a checkpoint", limit, || {
        cluster.state(&task) == "RUNNING" && checkpoint.exists()
    });
    // An administrator's requeue: Slurm sends SIGTERM to the run and to the batch shell.
    let out = cluster.run("scontrol", &["requeue", &task]);
    assert!(out.status.success(), "{out:?}");
    let mut resumed = 0;
    for how in ["scontrol requeue", "the time-limit warning"] {
        resumed += 1;
        // A requeued job waits out a begin time (about two minutes): start it sooner, but
        // not within two seconds of its requeue, when slurmd still refuses the job's id
        // ("Job credential revoked", in whole seconds) and the task would fail.
        cluster.wait(&format!("{task} pending after {how}"), limit, || {
            cluster.state(&task) == "PENDING"
        });
        std::thread::sleep(Duration::from_secs(2));
        let job = format!("JobId={task}");
        let out = cluster.run("scontrol", &["update", &job, "StartTime=now"]);
        assert!(out.status.success(), "{out:?}");
        cluster.wait(&format!("the task to resume after {how}"), limit, || {
            log().matches("resuming its checkpoint at t =").count() == resumed
        });
        if resumed == 2 {
            break;
        }
        std::thread::sleep(Duration::from_secs(1));
        // The warning before the time limit (--signal=B:USR1@120), to the batch shell alone:
        // it stops the run, which checkpoints, and requeues the task itself.
        let out = cluster.run("scancel", &["--batch", "--signal=USR1", &task]);
        assert!(out.status.success(), "{out:?}");
    }
    cluster.wait(
        "the task and the collect job",
        Duration::from_secs(300),
        || cluster.idle(),
    );
    let job = &cluster.jobs(&task)[0];
    assert_eq!(
        (
            job["JobState"].as_str(),
            job["ExitCode"].as_str(),
            job["Restarts"].as_str()
        ),
        ("COMPLETED", "0:0", "2"),
        "{job:?}\n{}",
        log()
    );
    assert_eq!(cluster.jobs(&collect)[0]["JobState"], "COMPLETED");
    let log = log();
    // Stopped twice mid-run, each time after writing its checkpoint.
    let stops: Vec<f64> = log
        .match_indices("interrupted at t = ")
        .map(|(k, m)| {
            let rest = &log[k + m.len()..];
            rest[..rest.find(' ').unwrap()].parse().unwrap()
        })
        .collect();
    assert_eq!(stops.len(), 2, "{log}");
    assert!(
        stops[0] > 0.0 && stops[0] < stops[1] && stops[1] < 0.5,
        "{stops:?}"
    );
    assert_eq!(
        log.matches("time limit near: checkpoint written, requeueing task 0")
            .count(),
        1,
        "{log}"
    );
    let hash = last_hash(&log);
    assert_eq!(hash, reference, "{log}");
    let state = shearband::snapshot::Snapshot::load(&dir.join("study/runs/0-kc50-seed1/run.state"))
        .unwrap();
    assert_eq!(format!("{:016x}", state.state_hash()), reference);
    eprintln!(
        "slurm: requeued at t = {:.4} s and {:.4} s; final state hash {hash}, uninterrupted \
         run {reference}; test {:.1} s",
        stops[0],
        stops[1],
        t_test.elapsed().as_secs_f64()
    );
}
