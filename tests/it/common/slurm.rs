//! A real single-node Slurm for tests: munged, slurmctld and slurmd started by hand on
//! 127.0.0.1 under a scratch folder (auth/munge with its own key and socket, SlurmUser=root,
//! proctrack/linuxproc, select/cons_tres, no accounting) and stopped by their PIDs when the
//! [`Cluster`] is dropped, whatever the test's outcome: jobs are cancelled first, so that no
//! slurmstepd outlives its slurmd.

use std::collections::HashMap;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Programs the cluster needs (found on PATH or in /usr/sbin).
const PROGRAMS: [&str; 12] = [
    "munged",
    "munge",
    "unmunge",
    "slurmctld",
    "slurmd",
    "sbatch",
    "scontrol",
    "squeue",
    "scancel",
    "sinfo",
    "timeout",
    "bash",
];

/// Why the cluster cannot run here (not root, or a program missing), if it cannot.
pub fn unavailable() -> Option<String> {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let uid = status
        .lines()
        .find(|l| l.starts_with("Uid:"))
        .and_then(|l| l.split_whitespace().nth(1).map(str::to_string));
    if uid.as_deref() != Some("0") {
        return Some("not root: munged and slurmd run as root (SlurmUser=root)".into());
    }
    PROGRAMS.iter().find(|p| find(p).is_none()).map(|p| {
        format!(
            "`{p}` not found: apt-get install slurmctld slurmd slurm-client munge (.ci/run does)"
        )
    })
}

fn find(program: &str) -> Option<PathBuf> {
    let path = std::env::var("PATH").unwrap_or_default();
    path.split(':')
        .chain(["/usr/sbin", "/sbin", "/usr/bin", "/bin"])
        .map(|d| Path::new(d).join(program))
        .find(|p| p.is_file())
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

/// The daemons of one cluster and where they keep their files.
pub struct Cluster {
    pub dir: PathBuf,
    conf: PathBuf,
    socket: PathBuf,
    /// munged, slurmctld, slurmd, in start order.
    daemons: Vec<(&'static str, Child)>,
    /// From starting munged to the node reported idle.
    pub started_in: Duration,
}

impl Cluster {
    /// Starts the three daemons under `dir` (created) and waits until the node is idle.
    pub fn start(dir: &Path) -> Cluster {
        let t0 = Instant::now();
        for sub in ["munge", "state", "spool", "log"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        // munged refuses a socket folder that is not executable by all.
        for d in [dir.to_path_buf(), dir.join("munge")] {
            std::fs::set_permissions(&d, std::fs::Permissions::from_mode(0o755)).unwrap();
        }
        let key = dir.join("munge/munge.key");
        let mut bytes = vec![0u8; 1024];
        std::io::Read::read_exact(
            &mut std::fs::File::open("/dev/urandom").unwrap(),
            &mut bytes,
        )
        .unwrap();
        std::fs::write(&key, &bytes).unwrap();
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600)).unwrap();
        let socket = dir.join("munge/munge.socket");
        let mut cluster = Cluster {
            dir: dir.to_path_buf(),
            conf: dir.join("slurm.conf"),
            socket: socket.clone(),
            daemons: Vec::new(),
            started_in: Duration::ZERO,
        };
        cluster.spawn(
            "munged",
            &[
                "--foreground",
                &format!("--socket={}", socket.display()),
                &format!("--key-file={}", key.display()),
                &format!("--log-file={}", dir.join("log/munged.log").display()),
                &format!("--pid-file={}", dir.join("munge/munged.pid").display()),
                &format!("--seed-file={}", dir.join("munge/munged.seed").display()),
            ],
        );
        // Slurm's commands block for seconds per retry while munge is down: check it first.
        cluster.wait_for("munge", Duration::from_secs(20), |c| {
            let s = c.socket.display();
            c.run(
                "bash",
                &[
                    "-c",
                    &format!("timeout 5 munge -n -S {s} | timeout 5 unmunge -S {s}"),
                ],
            )
            .status
            .success()
        });
        let host = std::fs::read_to_string("/proc/sys/kernel/hostname")
            .unwrap()
            .trim()
            .split('.')
            .next()
            .unwrap()
            .to_string();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let d = dir.display();
        let conf = format!(
            "ClusterName=sb{pid}\n\
             SlurmctldHost={host}(127.0.0.1)\n\
             SlurmctldPort={ctld}\n\
             SlurmdPort={slurmd}\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             AuthType=auth/munge\n\
             AuthInfo=socket={socket}\n\
             CredType=cred/munge\n\
             StateSaveLocation={d}/state\n\
             SlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\n\
             SlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/log/slurmctld.log\n\
             SlurmdLogFile={d}/log/slurmd.log\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\n\
             AccountingStorageType=accounting_storage/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             JobCompType=jobcomp/none\n\
             MpiDefault=none\n\
             MailProg=/bin/true\n\
             ReturnToService=2\n\
             MinJobAge=600\n\
             KillWait=10\n\
             NodeName={host} NodeAddr=127.0.0.1 CPUs={cpus} State=UNKNOWN\n\
             PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
            pid = std::process::id(),
            ctld = free_port(),
            slurmd = free_port(),
            socket = socket.display(),
        );
        std::fs::write(&cluster.conf, conf).unwrap();
        let conf_path = cluster.conf.display().to_string();
        cluster.spawn("slurmctld", &["-D", "-c", "-f", &conf_path]);
        cluster.spawn("slurmd", &["-D", "-f", &conf_path, "-N", &host]);
        cluster.wait_for("the node to be idle", Duration::from_secs(60), |c| {
            let out = c.run("sinfo", &["-h", "-o", "%T"]);
            String::from_utf8_lossy(&out.stdout).trim() == "idle"
        });
        cluster.started_in = t0.elapsed();
        cluster
    }

    fn spawn(&mut self, name: &'static str, args: &[&str]) {
        let out = std::fs::File::create(self.dir.join(format!("log/{name}.out"))).unwrap();
        let child = Command::new(find(name).unwrap())
            .args(args)
            .env("SLURM_CONF", &self.conf)
            .stdin(Stdio::null())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap_or_else(|e| panic!("starting {name}: {e}"));
        self.daemons.push((name, child));
    }

    /// Polls `ready` every 100 ms; panics with the daemons' logs after `limit`.
    fn wait_for(&mut self, what: &str, limit: Duration, ready: impl Fn(&Cluster) -> bool) {
        let t0 = Instant::now();
        while !ready(self) {
            let exited = self
                .daemons
                .iter_mut()
                .find_map(|(name, c)| c.try_wait().ok().flatten().map(|s| (*name, s)));
            if let Some((name, status)) = exited {
                panic!("{name} exited ({status})\n{}", self.logs());
            }
            assert!(
                t0.elapsed() < limit,
                "no {what} after {limit:?}\n{}",
                self.logs()
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Runs a program against this cluster (`SLURM_CONF`), under `timeout 30`.
    pub fn run(&self, program: &str, args: &[&str]) -> Output {
        self.command(program, args).output().unwrap()
    }

    /// The command of [`Cluster::run`], to add to before running it.
    pub fn command(&self, program: &str, args: &[&str]) -> Command {
        let mut cmd = Command::new(find("timeout").unwrap());
        cmd.arg("30")
            .arg(find(program).unwrap_or_else(|| program.into()))
            .args(args)
            .env("SLURM_CONF", &self.conf);
        cmd
    }

    /// `scontrol -o show job ID`, one map of fields per job (an array gives one per task).
    pub fn jobs(&self, id: &str) -> Vec<HashMap<String, String>> {
        let out = self.run("scontrol", &["-o", "show", "job", id]);
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .map(|l| {
                l.split_whitespace()
                    .filter_map(|f| f.split_once('='))
                    .map(|(k, v)| (k.to_string(), v.to_string()))
                    .collect()
            })
            .collect()
    }

    /// The state of one job (`JobState`), "" if scontrol does not know it.
    pub fn state(&self, id: &str) -> String {
        self.jobs(id)
            .first()
            .and_then(|j| j.get("JobState").cloned())
            .unwrap_or_default()
    }

    /// Polls every 200 ms until `done`, or panics after `limit` with the logs.
    pub fn wait(&self, what: &str, limit: Duration, done: impl Fn() -> bool) {
        let t0 = Instant::now();
        while !done() {
            assert!(
                t0.elapsed() < limit,
                "timed out after {limit:?} waiting for {what}\n{}",
                self.logs()
            );
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// Whether no job is pending or running.
    pub fn idle(&self) -> bool {
        let out = self.run("squeue", &["-h", "-o", "%i"]);
        out.status.success() && out.stdout.iter().all(u8::is_ascii_whitespace)
    }

    /// The daemons' logs, for a failure message.
    pub fn logs(&self) -> String {
        let mut s = String::new();
        for name in ["munged", "slurmctld", "slurmd"] {
            for file in [format!("log/{name}.out"), format!("log/{name}.log")] {
                if let Ok(text) = std::fs::read_to_string(self.dir.join(&file)) {
                    let tail: Vec<&str> = text.lines().rev().take(30).collect();
                    s += &format!("--- {file} (last lines)\n");
                    for l in tail.iter().rev() {
                        s += l;
                        s += "\n";
                    }
                }
            }
        }
        s
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.daemons.len() == 3 {
            let _ = self.run("scancel", &["--full", "--user=root"]);
            let t0 = Instant::now();
            while !self.idle() && t0.elapsed() < Duration::from_secs(30) {
                std::thread::sleep(Duration::from_millis(200));
            }
        }
        // slurmd, slurmctld, munged: each by its PID, SIGTERM and then SIGKILL.
        while let Some((_, mut child)) = self.daemons.pop() {
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .status();
            let t0 = Instant::now();
            while matches!(child.try_wait(), Ok(None)) && t0.elapsed() < Duration::from_secs(10) {
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}
