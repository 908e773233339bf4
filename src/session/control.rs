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
    /// `pause`: stop the run in progress after its current step. The session's stop flag
    /// ([`super::Session::with_stop_flag`]) carries it, set by a channel that reads commands
    /// while a run goes on (`shearband lecture`); applied between runs it changes nothing.
    Pause,
    /// `reset`: back to the state the session started from (the settled bed), keeping the
    /// parameters; the clock runs on and the next run starts a new segment.
    Reset,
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
            ["pause"] => Ok(Control::Pause),
            ["reset"] => Ok(Control::Reset),
            ["status"] => Ok(Control::Status),
            ["save", path] => Ok(Control::Save(PathBuf::from(path))),
            ["quit"] | ["exit"] => Ok(Control::Quit),
            [] => Err("empty command".into()),
            _ => Err(format!(
                "unknown command {line:?}; expected: set kc X | set omega X | run T | pause | reset | status | save PATH | quit"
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_command_parses() {
        let cases = [
            ("set kc 200", Control::SetKc(200.0)),
            ("set omega 0.02", Control::SetOmega(0.02)),
            ("  run   2 ", Control::Run(2.0)),
            ("pause", Control::Pause),
            ("reset", Control::Reset),
            ("status", Control::Status),
            ("save a.state", Control::Save("a.state".into())),
            ("quit", Control::Quit),
            ("exit", Control::Quit),
        ];
        for (line, want) in cases {
            assert_eq!(Control::parse(line), Ok(want), "{line:?}");
        }
    }

    #[test]
    fn bad_lines_name_the_command_and_the_allowed_range() {
        let cases = [
            ("set kc -1", "set kc: -1 must be >= 0 N/m"),
            ("set kc abc", "set kc: \"abc\" is not a number"),
            ("set kc", "set kc: missing value"),
            ("set omega inf", "set omega: inf is not finite"),
            ("run 0", "run: 0 must be > 0 simulated seconds"),
            ("", "empty command"),
        ];
        for (line, want) in cases {
            assert_eq!(Control::parse(line), Err(want.to_string()), "{line:?}");
        }
        for line in ["pause now", "reset 2", "fly away", "set kc 1 2"] {
            let e = Control::parse(line).unwrap_err();
            assert!(
                e.starts_with("unknown command") && e.contains("pause | reset"),
                "{e}"
            );
        }
    }
}
