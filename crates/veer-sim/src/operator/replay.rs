//! Replays of recorded drives: an operator that plays back commands from a CSV file.
//!
//! The CSV has a header row. It needs a `t_s` column (s, strictly increasing) and either
//! `v_s_v` and `v_f_v` (the joystick's steering and force voltages, mapped by eq. 30-31) or
//! `steer_rad` and `force_n` (the command itself). If both pairs are present the voltages
//! win, as they are the rawer record. Other columns are ignored, so a drive recorded in the
//! browser with extra columns can be played as it is. Blank lines are skipped; fields are
//! split at commas and trimmed (quoted fields are not supported).
//!
//! Playback is a zero-order hold: at time `t` the operator gives the command of the last
//! row with `t_s <= t`. Before the first row it gives the idle command (centred stick);
//! after the last row it keeps giving the last row's command.
//!
//! Beware: in veer's own `trajectory.csv` the columns `steer_rad` and `force_n` are what
//! reached the robot (after the assist); the operator's own command there is
//! `steer_operator_rad`, `force_operator_n`.

use super::Operator;
use crate::sim::Observation;
use std::fmt;
use std::path::Path;
use veer_assist::{Joystick, OperatorCommand};

/// A CSV that could not be read as a replay: where, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayError {
    /// The file (or a label for text that came from elsewhere).
    pub file: String,
    /// 1-based line, if the problem has one.
    pub line: Option<usize>,
    /// The column, if the problem is in one.
    pub column: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for ReplayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(l) = self.line {
            write!(f, ":{l}")?;
        }
        if let Some(c) = &self.column {
            write!(f, ": column `{c}`")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for ReplayError {}

/// What the recorded numbers are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Recorded {
    /// Joystick voltages `V_s`, `V_f` (eq. 30-31).
    Voltages,
    /// Steering angle (rad) and force (N).
    Command,
}

/// An operator that plays back a recorded drive. See the module docs for the format.
#[derive(Clone, Debug, PartialEq)]
pub struct Replay {
    times_s: Vec<f64>,
    /// The two recorded numbers per row (volts or rad/N, see `recorded`).
    values: Vec<[f64; 2]>,
    recorded: Recorded,
    joystick: Joystick,
}

impl Replay {
    /// Reads CSV text; errors name the text as `<csv>`.
    ///
    /// # Errors
    /// As [`Replay::from_csv_text_named`].
    pub fn from_csv_text(text: &str) -> Result<Replay, ReplayError> {
        Replay::from_csv_text_named(text, "<csv>")
    }

    /// Reads CSV text; `label` names it in errors.
    ///
    /// # Errors
    /// A [`ReplayError`] with the line and column: no header, missing columns, a row with
    /// too few fields, a value that is not a finite number, times that do not increase, no
    /// data row.
    ///
    /// # Example
    /// ```
    /// use veer_sim::operator::Replay;
    /// let r = Replay::from_csv_text("t_s,steer_rad,force_n\n0,0.1,0.3\n1,0,0\n").unwrap();
    /// assert_eq!(r.len(), 2);
    /// let e = Replay::from_csv_text("t_s,steer_rad,force_n\n0,0.1,x\n").unwrap_err();
    /// assert_eq!(e.to_string(), "<csv>:2: column `force_n`: not a number (`x`)");
    /// // A byte-order mark before the header is skipped.
    /// assert!(Replay::from_csv_text("\u{feff}t_s,steer_rad,force_n\n0,0,0\n").is_ok());
    /// ```
    pub fn from_csv_text_named(text: &str, label: &str) -> Result<Replay, ReplayError> {
        let err = |line: Option<usize>, column: Option<&str>, message: String| ReplayError {
            file: label.to_string(),
            line,
            column: column.map(str::to_string),
            message,
        };
        // A UTF-8 byte-order mark (spreadsheet exports write one) is not part of the header.
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
            .filter(|(_, l)| !l.trim().is_empty());
        let (header_line, header) = lines
            .next()
            .ok_or_else(|| err(None, None, "empty: no header row".into()))?;
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        let find = |n: &str| names.iter().position(|c| *c == n);
        let t_col = find("t_s").ok_or_else(|| {
            err(
                Some(header_line),
                None,
                "the header has no `t_s` column".into(),
            )
        })?;
        let (recorded, cols) = match (
            find("v_s_v"),
            find("v_f_v"),
            find("steer_rad"),
            find("force_n"),
        ) {
            (Some(a), Some(b), _, _) => (Recorded::Voltages, [a, b]),
            (_, _, Some(a), Some(b)) => (Recorded::Command, [a, b]),
            _ => {
                return Err(err(
                    Some(header_line),
                    None,
                    "the header needs `v_s_v` and `v_f_v`, or `steer_rad` and `force_n`".into(),
                ));
            }
        };
        let wanted = [
            (t_col, names[t_col]),
            (cols[0], names[cols[0]]),
            (cols[1], names[cols[1]]),
        ];
        let mut times_s = Vec::new();
        let mut values = Vec::new();
        for (line, row) in lines {
            let fields: Vec<&str> = row.split(',').map(str::trim).collect();
            let mut got = [0.0; 3];
            for (k, &(j, name)) in wanted.iter().enumerate() {
                let field = fields.get(j).ok_or_else(|| {
                    err(
                        Some(line),
                        Some(name),
                        format!("missing: the row has {} fields", fields.len()),
                    )
                })?;
                let v: f64 = field.parse().map_err(|_| {
                    let what = if field.is_empty() {
                        "empty".to_string()
                    } else {
                        format!("not a number (`{}`)", veer_input::excerpt(field))
                    };
                    err(Some(line), Some(name), what)
                })?;
                if !v.is_finite() {
                    return Err(err(
                        Some(line),
                        Some(name),
                        format!("not finite (`{}`)", veer_input::excerpt(field)),
                    ));
                }
                got[k] = v;
            }
            if let Some(&prev) = times_s.last()
                && got[0] <= prev
            {
                return Err(err(
                    Some(line),
                    Some("t_s"),
                    format!("times must increase ({} after {prev})", got[0]),
                ));
            }
            times_s.push(got[0]);
            values.push([got[1], got[2]]);
        }
        if times_s.is_empty() {
            return Err(err(Some(header_line), None, "no data rows".into()));
        }
        Ok(Replay {
            times_s,
            values,
            recorded,
            joystick: Joystick::default(),
        })
    }

    /// Reads a CSV file, at most [`veer_input::limit::REPLAY_BYTES`] of it; errors name
    /// the file by its file name.
    ///
    /// # Errors
    /// The file cannot be read (not a regular file, longer than the limit, not UTF-8), or as
    /// [`Replay::from_csv_text_named`].
    pub fn from_file(path: &Path) -> Result<Replay, ReplayError> {
        let label = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into(),
        );
        let text = veer_input::read_text(path, veer_input::limit::REPLAY_BYTES).map_err(|e| {
            ReplayError {
                file: path.display().to_string(),
                line: e.line(),
                column: None,
                message: e.reason(),
            }
        })?;
        Replay::from_csv_text_named(&text, &label)
    }

    /// Number of recorded rows.
    pub fn len(&self) -> usize {
        self.times_s.len()
    }

    /// Whether there are no rows (never true for a successfully read replay).
    pub fn is_empty(&self) -> bool {
        self.times_s.is_empty()
    }

    /// What the rows hold.
    pub fn recorded(&self) -> Recorded {
        self.recorded
    }

    /// Time of the last row, s.
    pub fn end_s(&self) -> f64 {
        self.times_s.last().copied().unwrap_or(0.0)
    }

    /// The command at time `t_s` (zero-order hold; see the module docs).
    pub fn command_at(&self, t_s: f64) -> OperatorCommand {
        // A tolerance well under any control step, so that a time printed and read back
        // (or summed step by step) still lands on its own row.
        let i = self.times_s.partition_point(|&r| r <= t_s + 1e-9);
        if i == 0 {
            return OperatorCommand::idle(t_s);
        }
        let [a, b] = self.values[i - 1];
        match self.recorded {
            Recorded::Voltages => self.joystick.command(a, b, t_s),
            Recorded::Command => OperatorCommand {
                steer_rad: a,
                force_n: b,
                stamp_s: t_s,
            },
        }
    }
}

impl Operator for Replay {
    fn command(&mut self, obs: &Observation) -> OperatorCommand {
        self.command_at(obs.t_s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hold_before_between_and_after() {
        let r = Replay::from_csv_text("x,t_s,force_n,steer_rad\n9,0.5,1,2\n9,1.0,3,4\n").unwrap();
        assert_eq!(r.recorded(), Recorded::Command);
        assert_eq!(r.command_at(0.0).force_n, 0.0);
        assert_eq!(r.command_at(0.5).force_n, 1.0);
        assert_eq!(r.command_at(0.99).steer_rad, 2.0);
        assert_eq!(r.command_at(1.0).steer_rad, 4.0);
        assert_eq!(r.command_at(50.0).force_n, 3.0);
    }

    #[test]
    fn voltages_go_through_eq_30_31() {
        let r =
            Replay::from_csv_text("t_s,v_s_v,v_f_v,steer_rad,force_n\n0,3.65,4.65,9,9\n").unwrap();
        assert_eq!(r.recorded(), Recorded::Voltages);
        assert_eq!(
            r.command_at(0.0),
            Joystick::default().command(3.65, 4.65, 0.0)
        );
    }

    #[test]
    fn malformed_rows_name_line_and_column() {
        let e = Replay::from_csv_text_named("t_s,steer_rad,force_n\n0,0,0\n\n1,0\n", "d.csv")
            .unwrap_err();
        assert_eq!(e.line, Some(4));
        assert!(
            e.to_string()
                .starts_with("d.csv:4: column `force_n`: missing"),
            "{e}"
        );
        let e = Replay::from_csv_text("t_s,steer_rad,force_n\n1,0,0\n1,0,0\n").unwrap_err();
        assert_eq!((e.line, e.column.as_deref()), (Some(3), Some("t_s")));
        let e = Replay::from_csv_text("t_s,steer_rad\n1,0\n").unwrap_err();
        assert_eq!(e.line, Some(1));
        let e = Replay::from_csv_text("t_s,steer_rad,force_n\n").unwrap_err();
        assert!(e.message.contains("no data"), "{e}");
        let e = Replay::from_csv_text("t_s,steer_rad,force_n\n0,inf,0\n").unwrap_err();
        assert_eq!(e.column.as_deref(), Some("steer_rad"));
    }

    #[test]
    fn a_huge_field_is_quoted_a_few_dozen_characters_at_most() {
        let field = format!("AWS_SECRET={}", "k".repeat(1 << 20));
        let e =
            Replay::from_csv_text(&format!("t_s,steer_rad,force_n\n0,{field},0\n")).unwrap_err();
        let m = e.to_string();
        assert!(
            m.starts_with("<csv>:2: column `steer_rad`: not a number"),
            "{m}"
        );
        assert!(m.len() < 120 && !m.contains(&"k".repeat(40)), "{m}");
    }

    #[cfg(unix)]
    #[test]
    fn a_device_is_refused_before_it_is_read() {
        let e = Replay::from_file(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(e.file, "/dev/zero");
        assert!(e.message.contains("not a regular file"), "{e}");
    }
}
