//! Recording drives: as CSV for the replay operator, or (a target ending in `.mcap`) as an
//! MCAP log that Foxglove opens, with the same topics as `veer run --mcap`
//! (`veer_report::mcap`, docs/mcap.md). One row per control step, written to a temporary
//! file beside the target and renamed into place when the drive ends, so a reader never
//! sees half a file.
//!
//! Columns: `t_s,steer_rad,force_n,v_s_v,v_f_v` (the operator's command at `t_s`, after the
//! mode and the watchdog, and the joystick voltages of eq. 30-31 that give it), then
//! `assist,mode,applied_steer_rad,applied_force_n,x_m,y_m,heading_rad,ux_mps,touching,
//! collisions` for analysis. A row is one control cycle at its start, as in `veer run`'s
//! `trajectory.csv`: the pose, speed, contact and collision count at `t_s`, and the command
//! applied from `t_s`. Numbers are written in Rust's shortest round-trip form.

use crate::session::{Session, StepRecord};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use veer_report::mcap::RunLog;

/// The header line (without the newline).
pub const HEADER: &str = "t_s,steer_rad,force_n,v_s_v,v_f_v,assist,mode,applied_steer_rad,\
applied_force_n,x_m,y_m,heading_rad,ux_mps,touching,collisions";

/// Where drive `n` (from 1) of a session recording to `base` goes: `base` itself for the
/// first, `STEM-n.EXT` beside it for later ones.
pub fn drive_path(base: &Path, n: u32) -> PathBuf {
    if n <= 1 {
        return base.to_path_buf();
    }
    let stem = base.file_stem().and_then(|s| s.to_str()).unwrap_or("drive");
    let name = match base.extension().and_then(|e| e.to_str()) {
        Some(ext) => format!("{stem}-{n}.{ext}"),
        None => format!("{stem}-{n}"),
    };
    base.with_file_name(name)
}

/// Whether a recording to `target` is an MCAP log (its name ends in `.mcap`, any case).
pub fn is_mcap(target: &Path) -> bool {
    target
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
}

/// The file being written.
#[derive(Debug)]
enum Out {
    Csv(BufWriter<File>),
    Mcap {
        log: Box<RunLog<BufWriter<File>>>,
        /// One trajectory row, reused.
        row: Vec<f64>,
    },
}

/// One drive being written.
#[derive(Debug)]
pub struct Recorder {
    target: PathBuf,
    temp: PathBuf,
    out: Out,
    rows: u64,
}

/// The temporary file beside `target`, its folder made if needed.
fn temp_beside(target: &Path) -> io::Result<(PathBuf, File)> {
    if let Some(dir) = target.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let name = target
        .file_name()
        .and_then(|s| s.to_str())
        .unwrap_or("drive");
    let temp = target.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
    let file = File::create(&temp)?;
    Ok((temp, file))
}

impl Recorder {
    /// Starts a CSV recording that will end up at `target` (its folder is created).
    ///
    /// # Errors
    /// The folder or the temporary file cannot be created.
    pub fn create(target: &Path) -> io::Result<Recorder> {
        let (temp, file) = temp_beside(target)?;
        let mut out = BufWriter::new(file);
        writeln!(out, "{HEADER}")?;
        Ok(Recorder {
            target: target.to_path_buf(),
            temp,
            out: Out::Csv(out),
            rows: 0,
        })
    }

    /// Starts an MCAP recording of `session`'s drive that will end up at `target` (its
    /// folder is created): the scene now, a row per [`Recorder::row`].
    ///
    /// # Errors
    /// The folder or the temporary file cannot be created or written.
    pub fn create_mcap(target: &Path, session: &Session) -> io::Result<Recorder> {
        let (temp, file) = temp_beside(target)?;
        let info = session.run_info();
        let names: Vec<String> = info
            .setup
            .robot
            .sensors
            .iter()
            .map(|s| s.name.clone())
            .collect();
        let columns = veer_sim::episode::columns(&names);
        let log = RunLog::new(BufWriter::new(file), &info, &columns).inspect_err(|_| {
            let _ = std::fs::remove_file(&temp);
        })?;
        Ok(Recorder {
            target: target.to_path_buf(),
            temp,
            out: Out::Mcap {
                log: Box::new(log),
                row: Vec::new(),
            },
            rows: 0,
        })
    }

    /// Starts a recording of `session`'s drive to `target`: MCAP if its name ends in
    /// `.mcap` ([`is_mcap`]), CSV otherwise.
    ///
    /// # Errors
    /// As [`Recorder::create`] and [`Recorder::create_mcap`].
    pub fn open(target: &Path, session: &Session) -> io::Result<Recorder> {
        if is_mcap(target) {
            Recorder::create_mcap(target, session)
        } else {
            Recorder::create(target)
        }
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Appends one step.
    ///
    /// # Errors
    /// Writing failed.
    pub fn row(&mut self, r: &StepRecord) -> io::Result<()> {
        self.rows += 1;
        let out = match &mut self.out {
            Out::Csv(out) => out,
            Out::Mcap { log, row } => {
                row.clear();
                r.push_trajectory_row(row);
                return log.row(row, r.explanation.as_ref());
            }
        };
        writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t_s,
            r.operator.steer_rad,
            r.operator.force_n,
            r.voltages_v.0,
            r.voltages_v.1,
            u8::from(r.assist),
            r.mode.name(),
            r.steer_rad,
            r.force_n,
            r.pose[0],
            r.pose[1],
            r.pose[2],
            r.ux_mps,
            u8::from(r.touching),
            r.collisions
        )
    }

    /// Flushes, syncs and renames the file into place. Returns the final path.
    ///
    /// # Errors
    /// Flushing, syncing or renaming failed (the temporary file is left for inspection).
    pub fn finish(self) -> io::Result<PathBuf> {
        let out = match self.out {
            Out::Csv(out) => out,
            Out::Mcap { log, .. } => log.finish()?,
        };
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&self.temp, &self.target)?;
        Ok(self.target)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn later_drives_get_numbered_names() {
        let b = Path::new("out/drive.csv");
        assert_eq!(drive_path(b, 1), PathBuf::from("out/drive.csv"));
        assert_eq!(drive_path(b, 3), PathBuf::from("out/drive-3.csv"));
        assert_eq!(drive_path(Path::new("d"), 2), PathBuf::from("d-2"));
    }
}
