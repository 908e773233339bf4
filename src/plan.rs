//! A study as a list of runs: `plan.toml`, one entry per run (its name, preset, kc, Ω,
//! seed, duration and overrides), every entry validated before anything runs.
//!
//! The plan is what a Slurm job array and the local executor of `shearband sweep` share:
//! task N of either is `shearband run --plan DIR --task N`, so both give the same bits. The
//! preset is copied into the plan's folder when the plan is written, so that editing
//! `presets/` during a study of many hours does not change the runs still to come.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::params::{Params, preset_text};
use crate::trade::Setting;

/// The plan's file in its folder.
pub const PLAN_FILE: &str = "plan.toml";
/// Bumped when [`Plan`]'s fields change meaning.
pub const FORMAT: u32 = 1;

/// Why a plan cannot be used (bad input: the command exits with 2).
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// An entry whose parameters are refused.
    #[error("plan entry {task} ({name}): {message}")]
    Entry {
        task: usize,
        name: String,
        message: String,
    },
    /// The plan file is missing, unreadable or not a plan.
    #[error("{path}: {message}")]
    File { path: PathBuf, message: String },
    /// A command-line value out of range, named with its option.
    #[error("{0}")]
    Input(String),
    /// The folder already holds something this command would overwrite or mix with.
    #[error("{dir}: {message}")]
    Conflict { dir: PathBuf, message: String },
}

/// One run of a study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Entry {
    /// Index in the job array (`SLURM_ARRAY_TASK_ID`), 0-based and in file order.
    pub task: usize,
    /// Unique among the entries; names the run's folder `runs/<task>-<name>/`.
    pub name: String,
    /// Preset file, relative to the plan's folder.
    pub preset: String,
    /// Adhesion stiffness [N/m, paper units], rotation rate Ω [rev/s], seed of the bed and
    /// sheared time \[s\]: applied after the overrides.
    pub kc: f64,
    pub omega: f64,
    pub seed: u64,
    pub duration: f64,
    /// `section.key=value` overrides of the preset.
    pub overrides: Vec<String>,
}

/// The runs of a study and the folder they live in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    pub format: u32,
    /// The command that wrote the plan (the tables' "Command:" line).
    pub command: String,
    #[serde(rename = "run")]
    pub runs: Vec<Entry>,
    /// The plan's folder (not stored: the file is found in it).
    #[serde(skip)]
    pub dir: PathBuf,
    /// The preset's text and its path relative to `dir`, to be copied there by
    /// [`Plan::write`] (None for a plan read back from its folder).
    #[serde(skip)]
    preset_copy: Option<(String, String)>,
}

/// What a study varies: `shearband plan` and `shearband sweep` take the same options.
#[derive(Clone, Debug, Default)]
pub struct Study {
    /// Preset name (a file in `presets/`) or path.
    pub preset: String,
    pub kcs: Vec<f64>,
    /// Empty: the preset's seed.
    pub seeds: Vec<u64>,
    /// Empty: the preset's Ω.
    pub omegas: Vec<f64>,
    /// None: the preset's duration.
    pub duration: Option<f64>,
    pub overrides: Vec<String>,
}

impl Entry {
    /// The setting the entry belongs to (preset and overrides: what is the same across the
    /// kc, Ω and seeds of a table).
    pub fn setting(&self) -> Setting {
        let spec = std::iter::once(self.preset.clone())
            .chain(self.overrides.iter().cloned())
            .collect::<Vec<_>>()
            .join(":");
        Setting {
            spec,
            preset: self.preset.clone(),
            overrides: self.overrides.clone(),
        }
    }

    /// The parameters this entry runs with, from the preset file at `preset`, validated.
    pub fn params_from(&self, preset: &Path) -> Result<Params, PlanError> {
        let refuse = |message: String| PlanError::Entry {
            task: self.task,
            name: self.name.clone(),
            message,
        };
        let preset = preset.to_string_lossy();
        let mut p =
            Params::load_with(&preset, &self.overrides).map_err(|e| refuse(e.to_string()))?;
        p.material.kc = self.kc;
        p.drive.omega = self.omega;
        p.seed = self.seed;
        p.drive.duration = self.duration;
        p.validate().map_err(|e| refuse(e.to_string()))?;
        Ok(p)
    }

    /// The folder name of the run: `<task>-<name>`.
    pub fn folder(&self) -> String {
        format!("{}-{}", self.task, self.name)
    }
}

impl Plan {
    /// Every combination of the study's kc, Ω and seeds (kc outermost, seeds innermost), each
    /// entry validated against the preset; nothing is written.
    pub fn new(study: &Study, dir: &Path, command: String) -> Result<Self, PlanError> {
        if study.kcs.is_empty() {
            return Err(PlanError::Input("--kc: give at least one value".into()));
        }
        let (text, source) =
            preset_text(&study.preset).map_err(|e| PlanError::Input(e.to_string()))?;
        let base = Params::load_with(&study.preset, &study.overrides)
            .map_err(|e| PlanError::Input(e.to_string()))?;
        // A built-in preset's copy is named after the preset.
        let file = match crate::presets::resolve(&study.preset) {
            Some(crate::presets::Source::File(_)) => source
                .file_name()
                .map_or("preset.toml".into(), |f| f.to_string_lossy().into_owned()),
            _ => format!("{}.toml", base.name),
        };
        let copy = format!("presets/{file}");
        let omegas = if study.omegas.is_empty() {
            vec![base.drive.omega]
        } else {
            study.omegas.clone()
        };
        let seeds = if study.seeds.is_empty() {
            vec![base.seed]
        } else {
            study.seeds.clone()
        };
        let duration = study.duration.unwrap_or(base.drive.duration);
        let mut runs = Vec::new();
        for &kc in &study.kcs {
            for &omega in &omegas {
                for &seed in &seeds {
                    let name = if omegas.len() > 1 {
                        format!("kc{kc}-omega{omega}-seed{seed}")
                    } else {
                        format!("kc{kc}-seed{seed}")
                    };
                    runs.push(Entry {
                        task: runs.len(),
                        name,
                        preset: copy.clone(),
                        kc,
                        omega,
                        seed,
                        duration,
                        overrides: study.overrides.clone(),
                    });
                }
            }
        }
        let plan = Self {
            format: FORMAT,
            command,
            runs,
            dir: dir.to_path_buf(),
            preset_copy: Some((copy, text)),
        };
        // Against the preset as named (a built-in one has no file to point at yet).
        plan.check_entries(|_| PathBuf::from(&study.preset))?;
        Ok(plan)
    }

    /// Reads `dir/plan.toml` and validates every entry.
    pub fn load(dir: &Path) -> Result<Self, PlanError> {
        let path = dir.join(PLAN_FILE);
        let text = std::fs::read_to_string(&path).map_err(|e| PlanError::File {
            path: path.clone(),
            message: format!("cannot read the plan ({e}); write one with `shearband plan`"),
        })?;
        let mut plan: Plan = toml::from_str(&text).map_err(|e| PlanError::File {
            path: path.clone(),
            message: format!("not a shearband plan: {e}"),
        })?;
        if plan.format != FORMAT {
            return Err(PlanError::File {
                path,
                message: format!(
                    "format = {}: this build reads plans of format {FORMAT}",
                    plan.format
                ),
            });
        }
        plan.dir = dir.to_path_buf();
        plan.check_entries(|e| dir.join(&e.preset))?;
        Ok(plan)
    }

    /// Tasks numbered 0, 1, ... in order, names unique and usable as folder names, and
    /// every entry's parameters valid.
    fn check_entries(&self, preset: impl Fn(&Entry) -> PathBuf) -> Result<(), PlanError> {
        if self.runs.is_empty() {
            return Err(PlanError::File {
                path: self.dir.join(PLAN_FILE),
                message: "the plan has no [[run]] entry".into(),
            });
        }
        for (k, e) in self.runs.iter().enumerate() {
            let refuse = |message: String| PlanError::Entry {
                task: e.task,
                name: e.name.clone(),
                message,
            };
            if e.task != k {
                return Err(refuse(format!(
                    "task = {}: entries are numbered 0, 1, ... in file order (expected {k})",
                    e.task
                )));
            }
            let safe = |c: char| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.');
            if e.name.is_empty() || !e.name.chars().all(safe) || e.name.starts_with('.') {
                return Err(refuse(
                    "name: must be letters, digits, '-', '_' or '.' (it names the run's folder)"
                        .into(),
                ));
            }
            if let Some(first) = self.runs[..k].iter().find(|o| o.name == e.name) {
                return Err(refuse(format!(
                    "the same name as entry {}: each run needs its own (a value listed twice?)",
                    first.task
                )));
            }
            e.params_from(&preset(e))?;
        }
        Ok(())
    }

    /// Writes the preset's copy and `plan.toml` into the folder. A folder that already holds
    /// a plan is left as it is if that plan has the same entries and preset, and refused
    /// otherwise, so that no run of another plan is mixed into this one.
    pub fn write(&self) -> anyhow::Result<()> {
        let path = self.dir.join(PLAN_FILE);
        let (copy, text) = self.preset_copy.as_ref().ok_or_else(|| {
            anyhow::anyhow!("a plan read back from its folder is already written")
        })?;
        if path.exists() {
            let old = Plan::load(&self.dir)?;
            let same_preset =
                std::fs::read_to_string(self.dir.join(copy)).ok().as_ref() == Some(text);
            if old.runs != self.runs || !same_preset {
                let what = if old.runs != self.runs {
                    format!(
                        "it holds a different plan ({} runs; this one has {})",
                        old.runs.len(),
                        self.runs.len()
                    )
                } else {
                    format!("its copy of the preset ({copy}) differs from the preset now")
                };
                return Err(PlanError::Conflict {
                    dir: self.dir.clone(),
                    message: format!("{what}: choose another --out (nothing was changed)"),
                }
                .into());
            }
            return Ok(());
        }
        let preset = self.dir.join(copy);
        if let Some(parent) = preset.parent() {
            std::fs::create_dir_all(parent)?;
        }
        write_atomically(&preset, text)?;
        let header = "# shearband plan: one [[run]] per task of the job array (task = \
                      SLURM_ARRAY_TASK_ID).\n# `shearband run --plan DIR --task N` runs entry \
                      N into runs/<task>-<name>/; preset paths are\n# relative to this \
                      folder (a copy of the preset taken when the plan was written).\n\n";
        write_atomically(&path, &format!("{header}{}", toml::to_string(self)?))?;
        Ok(())
    }

    /// Entry `task`, or an error naming the plan's range.
    pub fn entry(&self, task: usize) -> Result<&Entry, PlanError> {
        self.runs.get(task).ok_or_else(|| {
            PlanError::Input(format!(
                "--task {task}: the plan in {} has tasks 0-{}",
                self.dir.display(),
                self.runs.len() - 1
            ))
        })
    }

    /// The validated parameters of an entry.
    pub fn params(&self, entry: &Entry) -> Result<Params, PlanError> {
        entry.params_from(&self.dir.join(&entry.preset))
    }

    /// The run's folder: `DIR/runs/<task>-<name>/`.
    pub fn task_dir(&self, entry: &Entry) -> PathBuf {
        self.dir.join("runs").join(entry.folder())
    }

    /// The settled bed of a run, shared by every entry with the same bed inputs (a bed does
    /// not depend on kc, Ω or the duration): `DIR/beds/<name>-<key>.bed`.
    pub fn bed_path(&self, params: &Params) -> PathBuf {
        let cached = crate::bed::default_bed_path(params);
        self.dir
            .join("beds")
            .join(cached.file_name().expect("a bed file name"))
    }
}

/// A temporary file beside `path`, then a rename: a reader never sees half a file.
pub fn write_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn study() -> Study {
        Study {
            preset: "quick".into(),
            kcs: vec![0.0, 50.0],
            seeds: vec![1, 2],
            omegas: vec![],
            duration: Some(0.5),
            overrides: vec!["time.dt_fraction=30".into()],
        }
    }

    #[test]
    fn entries_cover_every_combination_in_order() {
        let plan = Plan::new(&study(), Path::new("p"), "cmd".into()).unwrap();
        let names: Vec<&str> = plan.runs.iter().map(|e| e.name.as_str()).collect();
        assert_eq!(
            names,
            ["kc0-seed1", "kc0-seed2", "kc50-seed1", "kc50-seed2"]
        );
        let e = &plan.runs[3];
        assert_eq!((e.task, e.kc, e.seed, e.duration), (3, 50.0, 2, 0.5));
        assert_eq!(e.omega, 0.02, "the preset's Ω");
        assert_eq!(e.preset, "presets/quick.toml");
        assert_eq!(e.overrides, ["time.dt_fraction=30"]);
        assert_eq!(plan.task_dir(e), Path::new("p/runs/3-kc50-seed2"));
        // Several Ω name it.
        let mut s = study();
        s.omegas = vec![0.1, 0.2];
        let plan = Plan::new(&s, Path::new("p"), "cmd".into()).unwrap();
        assert_eq!(plan.runs.len(), 8);
        assert_eq!(plan.runs[1].name, "kc0-omega0.1-seed2");
        assert_eq!(plan.runs[2].name, "kc0-omega0.2-seed1");
    }

    #[test]
    fn a_bad_entry_is_refused_by_name() {
        let mut s = study();
        s.kcs = vec![0.0, -5.0];
        let e = Plan::new(&s, Path::new("p"), "cmd".into()).unwrap_err();
        let text = e.to_string();
        assert!(
            text.starts_with("plan entry 2 (kc-5-seed1): material.kc = -5"),
            "{text}"
        );
        let mut s = study();
        s.kcs = vec![5.0, 5.0];
        let e = Plan::new(&s, Path::new("p"), "cmd".into()).unwrap_err();
        assert!(
            e.to_string()
                .contains("plan entry 2 (kc5-seed1): the same name as entry 0"),
            "{e}"
        );
    }
}
