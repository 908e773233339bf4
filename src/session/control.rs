//! The control language of a session: one command a line, parsed here and applied by
//! [`super::Session::apply`].

use std::path::PathBuf;

/// A command of the control channel.
#[derive(Clone, Debug, PartialEq)]
pub enum Control {
    /// `set kc X`: adhesion stiffness [N/m, paper units] for the following runs.
    SetKc(f64),
    /// `set omega X`: rotation rate [rev/s] for the following runs.
    SetOmega(f64),
    /// `run T`: shear for T simulated seconds.
    Run(f64),
    /// `status`: one line about the state.
    Status,
    /// `save PATH`: write the current state.
    Save(PathBuf),
    /// `quit`.
    Quit,
}

impl Control {
    /// Parses one line of the control language; the error is one line for the user.
    pub fn parse(line: &str) -> Result<Self, String> {
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            ["set", "kc", rest @ ..] if rest.len() <= 1 => {
                let v = number(rest.first(), "set kc")?;
                if v < 0.0 {
                    return Err(format!("set kc: {v} must be >= 0 N/m"));
                }
                Ok(Control::SetKc(v))
            }
            ["set", "omega", rest @ ..] if rest.len() <= 1 => {
                let v = number(rest.first(), "set omega")?;
                if v < 0.0 {
                    return Err(format!("set omega: {v} must be >= 0 rev/s"));
                }
                Ok(Control::SetOmega(v))
            }
            ["run", rest @ ..] if rest.len() <= 1 => {
                let v = number(rest.first(), "run")?;
                if v <= 0.0 {
                    return Err(format!("run: {v} must be > 0 simulated seconds"));
                }
                Ok(Control::Run(v))
            }
            ["status"] => Ok(Control::Status),
            ["save", path] => Ok(Control::Save(PathBuf::from(path))),
            ["quit"] | ["exit"] => Ok(Control::Quit),
            [] => Err("empty command".into()),
            _ => Err(format!(
                "unknown command {line:?}; expected: set kc X | set omega X | run T | status | save PATH | quit"
            )),
        }
    }
}

/// The finite number a command needs, or why `w` is not one.
fn number(w: Option<&&str>, what: &str) -> Result<f64, String> {
    let w = w.ok_or_else(|| format!("{what}: missing value"))?;
    let v: f64 = w
        .parse()
        .map_err(|_| format!("{what}: {w:?} is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what}: {w} is not finite"))
    }
}
