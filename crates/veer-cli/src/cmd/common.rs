//! Helpers shared by the subcommands: finding scenarios and configurations by path or by
//! name, in the working directory first, then among the files built into the binary.

use crate::error::{CliError, CliResult};
use std::path::{Path, PathBuf};
use veer_input::builtin;
use veer_report::output::Outputs;
use veer_sim::scenario::Scenario;

mod files {
    include!(concat!(env!("OUT_DIR"), "/builtin_files.rs"));
}

/// Makes the shipped scenarios and experiment configurations built into the binary
/// readable under `<built-in>/` ([`veer_input::builtin`]); every lookup below calls it.
pub fn install_builtin() {
    builtin::install(files::FILES);
}

/// A shipped file named by its path relative to the source tree (`experiments/paper.toml`,
/// `scenarios/course-fig4.toml`): that file in the working directory if it is there, else
/// the copy built into the binary, else `None`.
pub fn shipped(relative: &str) -> Option<PathBuf> {
    install_builtin();
    let here = PathBuf::from(relative);
    if here.is_file() {
        return Some(here);
    }
    builtin::path_of(relative)
}

/// A file given on the command line or in a configuration: `path` if it is there (or is
/// built in), else, for a relative path, the built-in copy of that path (a shipped file
/// named as in the source tree), else `path` as given, which its reader refuses by name.
pub fn resolve(path: &Path) -> PathBuf {
    install_builtin();
    if path.exists() || builtin::is_builtin(path) || path.is_absolute() {
        return builtin::normalize(path);
    }
    path.to_str()
        .and_then(builtin::path_of)
        .unwrap_or_else(|| path.to_path_buf())
}

/// Resolves `arg` as a path to a scenario file, or as the name of a shipped scenario
/// (`course-fig4` for `scenarios/course-fig4.toml` in the working directory, else built
/// into the binary).
pub fn find_scenario(arg: &str) -> CliResult<PathBuf> {
    install_builtin();
    let p = PathBuf::from(arg);
    // A path that is there but is no regular file (a directory, `/dev/zero`) goes to the
    // reader, which refuses it by what it is.
    if p.is_file() || (arg.contains('/') && p.exists()) {
        return Ok(p);
    }
    if builtin::get(&p).is_some() {
        return Ok(builtin::normalize(&p));
    }
    if !arg.contains('/') && !arg.ends_with(".toml") {
        if let Some(found) = shipped(&format!("scenarios/{arg}.toml")) {
            return Ok(found);
        }
    } else if let Some(found) = p.to_str().and_then(builtin::path_of) {
        return Ok(found);
    }
    let names = shipped_names();
    let nearest = names
        .iter()
        .min_by_key(|n| (edit_distance(arg, n), n.len()))
        .filter(|n| edit_distance(arg, n) <= n.len().max(arg.len()) / 3)
        .map_or(String::new(), |n| format!(" Did you mean `{n}`?"));
    Err(CliError::input(format!(
        "{arg}: no such scenario file (nor a shipped scenario of that name).{nearest} \
         Shipped: {}",
        names.join(", ")
    )))
}

/// The names of the shipped scenarios (built in, and any in `scenarios/` here), sorted.
fn shipped_names() -> Vec<String> {
    install_builtin();
    let here = std::fs::read_dir("scenarios")
        .into_iter()
        .flatten()
        .filter_map(|e| e.ok()?.file_name().into_string().ok());
    let mut names: Vec<String> = builtin::list("scenarios")
        .into_iter()
        .map(str::to_string)
        .chain(here)
        .filter_map(|name| name.strip_suffix(".toml").map(str::to_string))
        .collect();
    names.sort();
    names.dedup();
    names
}

/// Levenshtein distance between two names, in characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diag = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let up = row[j + 1];
            row[j + 1] = (up + 1).min(row[j] + 1).min(diag + usize::from(ca != cb));
            diag = up;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::edit_distance;

    #[test]
    fn edit_distance_counts_insertions_deletions_and_substitutions() {
        assert_eq!(edit_distance("course-fig5", "course-fig4"), 1);
        assert_eq!(edit_distance("corridor", "corridor-straight"), 9);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("abc", "abc"), 0);
    }
}

/// Set once standard output's reader has gone away (a closed pipe, as with `| head`).
static STDOUT_CLOSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Writes a line to standard output, as `println!` does, except that a reader that has
/// gone away ends the output quietly: the command goes on (its files are written) and
/// exits as it would have, where `println!` would panic.
pub fn out_line(args: std::fmt::Arguments) {
    out_write(args, true);
}

/// [`out_line`] without the newline, as `print!`.
pub fn out_write(args: std::fmt::Arguments, newline: bool) {
    use std::io::Write as _;
    use std::sync::atomic::Ordering;
    if STDOUT_CLOSED.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    let written = out
        .write_fmt(args)
        .and_then(|()| if newline { writeln!(out) } else { Ok(()) });
    if let Err(e) = written {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            STDOUT_CLOSED.store(true, Ordering::Relaxed);
        } else {
            // Standard output itself failed (a full disk): nothing sensible is left to say.
            std::process::exit(1);
        }
    }
}

/// The output set for the folder `dir` of the argument `flag` (`--out`), checked before
/// the work: a folder that cannot be made or written fails here, naming the argument (exit
/// code 2), and an older set in it is marked as about to be replaced
/// ([`Outputs::prepare`]).
pub fn outputs(flag: &str, dir: &Path) -> CliResult<Outputs> {
    let mut out = Outputs::new(dir);
    out.prepare()
        .map_err(|e| CliError::input(format!("{flag}: cannot write there: {e}")))?;
    Ok(out)
}

/// Checks before the work that the file `path` of the argument `flag` can be written
/// ([`veer_report::output::probe_file`]).
pub fn check_out_file(flag: &str, path: &Path) -> CliResult {
    veer_report::output::probe_file(path)
        .map_err(|e| CliError::input(format!("{flag}: cannot write there: {e}")))
}

/// Loads a scenario by path or name.
pub fn load_scenario(arg: &str) -> CliResult<Scenario> {
    let path = find_scenario(arg)?;
    Scenario::load(&path).map_err(|e| CliError::input(e.to_string()))
}

/// A course named in a configuration file: a shipped scenario's name, or a path (anything
/// with a `/` or ending in `.toml`) relative to `dir`, the configuration's folder; `label`
/// names the configuration in errors.
pub fn load_course(dir: &Path, label: &str, arg: &str) -> CliResult<Scenario> {
    let path = course_path(dir, label, arg)?;
    Scenario::load(&path).map_err(|e| CliError::input(format!("{label}: {e}")))
}

/// The file of a course named in a configuration (as [`load_course`] finds it).
pub fn course_path(dir: &Path, label: &str, arg: &str) -> CliResult<PathBuf> {
    if arg.contains('/') || arg.ends_with(".toml") {
        Ok(builtin::normalize(&dir.join(arg)))
    } else {
        find_scenario(arg).map_err(|e| CliError::input(format!("{label}: {e}")))
    }
}

/// Assist switch on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OnOff {
    /// Assist on.
    On,
    /// Assist off.
    Off,
}

/// The assist options shared by `veer run` and `veer drive`.
#[derive(clap::Args, Debug)]
pub struct AssistArgs {
    /// Assist on or off (default: the scenario's switch).
    #[arg(long, value_enum)]
    pub assist: Option<OnOff>,
    /// Use this assist preset instead of the scenario's (`recommended`, `lookahead`,
    /// `veer-calibrated`, `paper-table1`, or a baseline: `zones`, `ttc-brake`, `barrier`,
    /// `window`).
    #[arg(long)]
    pub assist_preset: Option<String>,
}

impl AssistArgs {
    /// Applies the options to `scenario`; returns whether the assist is on.
    pub fn apply(&self, scenario: &mut Scenario) -> CliResult<bool> {
        if let Some(p) = &self.assist_preset {
            scenario
                .use_preset(p, 1.0, 1.0)
                .map_err(|e| CliError::input(format!("--assist-preset: {e}")))?;
        }
        if let Some(a) = self.assist {
            scenario.set_assist(a == OnOff::On);
        }
        Ok(scenario.setup.assist.is_some())
    }
}

/// How a run ended, in words: `reached the goal at 9.99 s`, `collided at 3.20 s`, or
/// neither in its time.
pub fn outcome(summary: &veer_sim::episode::Summary) -> String {
    match (summary.reached_goal, summary.collided) {
        (true, _) => format!(
            "reached the goal at {:.2} s",
            summary.time_to_goal_s.unwrap_or(f64::NAN)
        ),
        (false, true) => format!(
            "collided at {:.2} s",
            summary.collision_time_s.unwrap_or(f64::NAN)
        ),
        _ => format!("neither goal nor collision in {:.1} s", summary.sim_time_s),
    }
}

/// Parses an optional `--shard I/N` (`None`: the whole run).
///
/// # Errors
/// Not two numbers with `I < N <= 10000`.
pub fn parse_shard(arg: Option<&str>) -> CliResult<Option<(u32, u32)>> {
    arg.map(parse_one_shard).transpose()
}

fn parse_one_shard(arg: &str) -> CliResult<(u32, u32)> {
    let bad = || {
        CliError::input(format!(
            "--shard: `{arg}` is not I/N with 0 <= I < N <= 10000 (for example 0/4)"
        ))
    };
    let (i, n) = arg.split_once('/').ok_or_else(bad)?;
    let (i, n): (u32, u32) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || n > 10_000 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

/// A flag that Ctrl-C (or SIGTERM) sets: commands stop between units of work and keep what
/// finished.
///
/// # Errors
/// The handler cannot be installed (one per process).
pub fn ctrl_c() -> CliResult<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    use std::sync::atomic::{AtomicBool, Ordering};
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let s = std::sync::Arc::clone(&stop);
    ctrlc::set_handler(move || s.store(true, Ordering::Relaxed))
        .map_err(|e| CliError::run(format!("cannot handle Ctrl-C: {e}")))?;
    Ok(stop)
}
