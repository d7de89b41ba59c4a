//! Atomic output. A single file is written to a temporary name in its final folder and
//! renamed into place, so a reader sees the old file or the new one, never a part. A set of
//! files ([`Outputs`]) is staged whole in a temporary folder beside the target and moved in
//! only once every file of it is on disk; it replaces the set written there before whole
//! (the folder's [`MANIFEST`] names it), and while a folder holds an older set that a
//! running command will replace, [`INCOMPLETE`] in it says so.

use std::fs;
use std::io::{self, Seek, SeekFrom, Write};
use std::path::{Component, Path, PathBuf};

/// Writes `bytes` to `path` atomically: a temporary file beside it, flushed and synced, then
/// renamed over `path`. Creates the parent folder if needed.
///
/// # Errors
/// Any I/O error, with the path in the message. The temporary file is removed on failure.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = parent_of(path);
    fs::create_dir_all(&dir).map_err(|e| with_path(e, &dir))?;
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{}.", file_name(path)))
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map_err(|e| with_path(e, &dir))?;
    tmp.write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .map_err(|e| with_path(e, path))?;
    // An output is an ordinary file, readable as any the user writes (the temporary file
    // is private to its owner).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = fs::set_permissions(tmp.path(), fs::Permissions::from_mode(0o644));
    }
    tmp.persist(path).map_err(|e| with_path(e.error, path))?;
    Ok(())
}

fn parent_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn file_name(path: &Path) -> String {
    path.file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("out")
        .to_string()
}

fn with_path(e: io::Error, path: &Path) -> io::Error {
    io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// Checks that `name` is a path that stays inside the folder it is joined to: relative,
/// made of plain names only (no `..`, no root, no drive), none of them hidden (a leading
/// `.`), and not empty.
///
/// # Errors
/// A message saying what is wrong with `name`.
pub fn check_relative(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("an output file name is empty".into());
    }
    let plain = |part: &str| {
        !part.is_empty()
            && !part.starts_with('.')
            && !part.contains('\\')
            && matches!(
                Path::new(part).components().next(),
                Some(Component::Normal(_))
            )
    };
    if name.split('/').all(plain) {
        Ok(())
    } else {
        Err(format!(
            "output file name `{name}` would leave the output folder (only plain names, \
             joined by `/`, are allowed)"
        ))
    }
}

/// The hidden file in an output folder that names the files of the set last written there,
/// one a line: the next set replaces that set whole (its files that the new set lacks are
/// removed); other files of the folder are the user's and stay.
pub const MANIFEST: &str = ".veer-outputs";

/// The marker in an output folder that holds an older set while a command that will replace
/// it runs ([`Outputs::prepare`]) or while the set is being replaced ([`Outputs::commit`]).
/// It stays if the command dies before its set is in place (killed, or power lost), so the
/// older files are not taken for the run's; it goes when the set is in place, or when the
/// command fails cleanly before touching the folder.
pub const INCOMPLETE: &str = "INCOMPLETE";

/// The marker's text.
const INCOMPLETE_TEXT: &str = "A veer command writing to this folder started and has not \
finished: it is running, or it was stopped before its files were all in place. The files \
named in .veer-outputs (or, from an older veer, the files here) are an earlier run's, or a \
mix of an earlier run's and this one's: do not take them for this run's results. When a run \
finishes writing here, its files replace them whole and this file is removed.\n";

/// What the set has done to its folder's [`INCOMPLETE`] marker.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Marker {
    /// None placed.
    #[default]
    None,
    /// Placed; the folder is otherwise untouched, so dropping the set removes it.
    Placed,
    /// Placed and the folder changed: it stays until the set is whole.
    Kept,
}

/// A set of files built in memory and written together by [`Outputs::commit`]: nothing is
/// written until everything has been computed, and nothing lands in the folder until every
/// file is on disk. [`Outputs::prepare`] checks, before the work, that it can be written.
#[derive(Debug, Default)]
pub struct Outputs {
    dir: PathBuf,
    files: Vec<(String, Option<Vec<u8>>)>,
    staging: Option<tempfile::TempDir>,
    /// Files of the set outside `dir` ([`Outputs::stream_beside`]): each target and its
    /// hidden temporary file in the target's folder (removed if the set is dropped).
    beside: Vec<(PathBuf, tempfile::TempPath)>,
    /// The files of the set already in `dir` ([`MANIFEST`]), once read.
    older: Option<Vec<String>>,
    marker: Marker,
}

impl Drop for Outputs {
    fn drop(&mut self) {
        // A set given up before it touched the folder leaves the folder as it was.
        if self.marker == Marker::Placed {
            let _ = fs::remove_file(self.dir.join(INCOMPLETE));
        }
    }
}

/// A file of an [`Outputs`] set written as it is made (a long trajectory), straight into
/// the set's staging folder. Call [`Streamed::finish`] before [`Outputs::commit`].
#[derive(Debug)]
pub struct Streamed {
    out: io::BufWriter<fs::File>,
    path: PathBuf,
}

impl Write for Streamed {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.out.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

/// A streamed file can be sought in (a format with an index written last, such as MCAP,
/// goes back to fill in lengths).
impl Seek for Streamed {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        self.out.seek(pos)
    }
}

impl Streamed {
    /// Flushes and syncs the file.
    ///
    /// # Errors
    /// Any I/O error, naming the file.
    pub fn finish(self) -> io::Result<()> {
        let path = self.path;
        let file = self
            .out
            .into_inner()
            .map_err(|e| with_path(e.into_error(), &path))?;
        file.sync_all().map_err(|e| with_path(e, &path))
    }
}

impl Outputs {
    /// A set to be written into `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Outputs {
        Outputs {
            dir: dir.into(),
            files: Vec::new(),
            staging: None,
            beside: Vec::new(),
            older: None,
            marker: Marker::None,
        }
    }

    /// Checks, before any work, that the set can be written, and marks an older set in the
    /// folder as about to be replaced. It makes the staging folder beside the target (its
    /// parent is created if needed: a parent that cannot hold a folder fails here), and if
    /// the target exists, checks that it is a folder, reads its [`MANIFEST`] and writes
    /// [`INCOMPLETE`] into it (a folder that cannot be written fails here). Calling it
    /// again does nothing; [`Outputs::commit`] calls it if it was not called.
    ///
    /// # Errors
    /// The first I/O error, naming the folder or file.
    pub fn prepare(&mut self) -> io::Result<()> {
        let staging = self.staging()?;
        if self.marker != Marker::None || !self.dir.exists() {
            return Ok(());
        }
        if !self.dir.is_dir() {
            return Err(with_path(
                io::Error::new(io::ErrorKind::AlreadyExists, "exists and is not a folder"),
                &self.dir,
            ));
        }
        if self.older.is_none() {
            self.older = Some(read_manifest(&self.dir)?);
        }
        let marker = self.dir.join(INCOMPLETE);
        if marker.is_dir() {
            return Err(with_path(
                io::Error::new(io::ErrorKind::AlreadyExists, "is a folder, not a file"),
                &marker,
            ));
        }
        let staged = staging.join(format!(".{INCOMPLETE}"));
        fs::write(&staged, INCOMPLETE_TEXT).map_err(|e| with_path(e, &staged))?;
        fs::rename(&staged, &marker).map_err(|e| with_path(e, &marker))?;
        self.marker = Marker::Placed;
        Ok(())
    }

    /// The staging folder beside the target, made on first use.
    fn staging(&mut self) -> io::Result<PathBuf> {
        if let Some(t) = &self.staging {
            return Ok(t.path().to_path_buf());
        }
        let parent = parent_of(&self.dir);
        fs::create_dir_all(&parent).map_err(|e| with_path(e, &parent))?;
        let t = tempfile::Builder::new()
            .prefix(&format!(".{}.staging-", file_name(&self.dir)))
            .tempdir_in(&parent)
            .map_err(|e| with_path(e, &parent))?;
        let path = t.path().to_path_buf();
        self.staging = Some(t);
        Ok(path)
    }

    /// Adds a file `name` that is written as it is made: the returned writer goes straight
    /// to the staging folder, so a long trajectory never sits in memory. If the set is
    /// dropped without [`Outputs::commit`], the file goes with the staging folder.
    ///
    /// # Errors
    /// A name that would leave the folder, or the file cannot be created.
    pub fn stream(&mut self, name: impl Into<String>) -> io::Result<Streamed> {
        let name = name.into();
        check_relative(&name).map_err(|m| io::Error::new(io::ErrorKind::InvalidInput, m))?;
        let path = self.staging()?.join(&name);
        if let Some(d) = path.parent() {
            fs::create_dir_all(d).map_err(|e| with_path(e, d))?;
        }
        let file = fs::File::create(&path).map_err(|e| with_path(e, &self.dir.join(&name)))?;
        self.files.push((name.clone(), None));
        Ok(Streamed {
            out: io::BufWriter::new(file),
            path: self.dir.join(name),
        })
    }

    /// Adds a file of the set that goes to `path` rather than into the set's folder (a file
    /// the user named, such as `veer run --mcap FILE`), written as it is made, like
    /// [`Outputs::stream`]. It is staged as a hidden temporary file in `path`'s folder,
    /// which must exist (it is not created), and renamed to `path` by [`Outputs::commit`]
    /// after the folder's files; if the set is dropped without a commit, it is removed.
    ///
    /// # Errors
    /// `path` has no file name, its folder does not exist, or the file cannot be created;
    /// the message names `path`.
    pub fn stream_beside(&mut self, path: impl Into<PathBuf>) -> io::Result<Streamed> {
        let path = path.into();
        let dir = parent_of(&path);
        if path.file_name().is_none() {
            return Err(with_path(
                io::Error::new(io::ErrorKind::InvalidInput, "names no file"),
                &path,
            ));
        }
        if !dir.is_dir() {
            return Err(with_path(
                io::Error::new(
                    io::ErrorKind::NotFound,
                    format!("the folder {} does not exist", dir.display()),
                ),
                &path,
            ));
        }
        let prefix = format!(".{}.", file_name(&path));
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".tmp");
        // Readable as any file the user creates (the umask applies), not the temporary
        // file's owner-only default.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(fs::Permissions::from_mode(0o666));
        }
        let tmp = builder.tempfile_in(&dir).map_err(|e| with_path(e, &path))?;
        let (file, temp_path) = tmp.into_parts();
        self.beside.push((path.clone(), temp_path));
        Ok(Streamed {
            out: io::BufWriter::new(file),
            path,
        })
    }

    /// Adds a file `name` (relative to the folder, see [`check_relative`]) with its content.
    /// A name that would leave the folder is refused by [`Outputs::commit`].
    pub fn add(&mut self, name: impl Into<String>, bytes: impl Into<Vec<u8>>) {
        self.files.push((name.into(), Some(bytes.into())));
    }

    /// Names of the files added so far.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.files.iter().map(|(n, _)| n.as_str())
    }

    /// The folder the files go to.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Writes the set and returns the files' final paths.
    ///
    /// Every name is checked first. The files are then written and synced in a temporary
    /// folder beside the target (`.NAME.staging-*`), with the [`MANIFEST`] naming them. If
    /// the target folder did not exist, the staging folder is renamed to it, one atomic
    /// step. Otherwise, with [`INCOMPLETE`] in the folder (see [`Outputs::prepare`]), the
    /// files of the older set that this one lacks are removed, each file is renamed into
    /// it (each rename atomic), then the manifest, and the marker is removed last; files of
    /// the folder that no set of veer's wrote are left as they were. On an error before
    /// the folder changes the staging folder is removed and the target is untouched; after,
    /// the marker stays.
    ///
    /// # Errors
    /// A name that would leave the folder, or the first I/O error, naming the file.
    pub fn commit(mut self) -> io::Result<Vec<PathBuf>> {
        for (name, _) in &self.files {
            check_relative(name).map_err(|m| io::Error::new(io::ErrorKind::InvalidInput, m))?;
        }
        self.prepare()?;
        let staging = self.staging.take().expect("made by prepare");
        for (name, bytes) in &self.files {
            let Some(bytes) = bytes else { continue };
            let path = staging.path().join(name);
            let result = (|| {
                if let Some(d) = path.parent() {
                    fs::create_dir_all(d)?;
                }
                let mut f = fs::File::create(&path)?;
                f.write_all(bytes)?;
                f.sync_all()
            })();
            result.map_err(|e| with_path(e, &self.dir.join(name)))?;
        }
        let names: Vec<&str> = self.files.iter().map(|(n, _)| n.as_str()).collect();
        let manifest = staging.path().join(MANIFEST);
        let listing: String = names.iter().map(|n| format!("{n}\n")).collect();
        fs::write(&manifest, listing).map_err(|e| with_path(e, &manifest))?;
        let mut written: Vec<PathBuf> = names.iter().map(|n| self.dir.join(n)).collect();
        for (to, _) in &self.beside {
            if to.is_dir() {
                return Err(with_path(
                    io::Error::new(io::ErrorKind::AlreadyExists, "is a folder, not a file"),
                    to,
                ));
            }
        }
        let beside = std::mem::take(&mut self.beside);
        if !self.dir.exists() {
            let kept = staging.keep();
            if let Err(e) = fs::rename(&kept, &self.dir) {
                let _ = fs::remove_dir_all(&kept);
                return Err(with_path(e, &self.dir));
            }
            written.extend(persist_beside(beside)?);
            return Ok(written);
        }
        // Everything that could stop a rename is checked before the first one.
        for to in &written {
            if to.is_dir() {
                return Err(with_path(
                    io::Error::new(io::ErrorKind::AlreadyExists, "is a folder, not a file"),
                    to,
                ));
            }
        }
        self.marker = Marker::Kept;
        self.replace(staging.path(), &names)?;
        let _ = fs::remove_file(self.dir.join(INCOMPLETE));
        self.marker = Marker::None;
        written.extend(persist_beside(beside)?);
        Ok(written)
    }

    /// Moves the staged set `names` (and the manifest) from `staging` into the folder in
    /// place of the older set.
    fn replace(&self, staging: &Path, names: &[&str]) -> io::Result<()> {
        #[cfg(test)]
        tests::interrupt_point("remove")?;
        for old in self.older.iter().flatten() {
            if !names.contains(&old.as_str()) {
                remove_older(&self.dir, old)?;
            }
        }
        for name in names {
            #[cfg(test)]
            tests::interrupt_point("rename")?;
            let to = self.dir.join(name);
            if let Some(d) = to.parent() {
                fs::create_dir_all(d).map_err(|e| with_path(e, d))?;
            }
            fs::rename(staging.join(name), &to).map_err(|e| with_path(e, &to))?;
        }
        #[cfg(test)]
        tests::interrupt_point("manifest")?;
        let manifest = self.dir.join(MANIFEST);
        fs::rename(staging.join(MANIFEST), &manifest).map_err(|e| with_path(e, &manifest))
    }
}

/// The names the [`MANIFEST`] of `dir` lists (none without one); names that would leave
/// the folder are not taken.
fn read_manifest(dir: &Path) -> io::Result<Vec<String>> {
    let path = dir.join(MANIFEST);
    if !path.exists() {
        return Ok(Vec::new());
    }
    let text =
        veer_input::read_text(&path, veer_input::limit::OUTPUT_MANIFEST_BYTES).map_err(|e| {
            io::Error::new(
                io::ErrorKind::InvalidData,
                format!("{e} (the list of the folder's earlier outputs; remove it to write here)"),
            )
        })?;
    Ok(text
        .lines()
        .filter(|n| check_relative(n).is_ok())
        .map(str::to_string)
        .collect())
}

/// Removes the older set's file `name` from `dir`: a file (or a link) reached through plain
/// folders only, never through a link, and never a folder.
fn remove_older(dir: &Path, name: &str) -> io::Result<()> {
    let mut at = dir.to_path_buf();
    let parts: Vec<&str> = name.split('/').collect();
    for part in &parts[..parts.len() - 1] {
        at.push(part);
        match fs::symlink_metadata(&at) {
            Ok(m) if m.is_dir() => {}
            _ => return Ok(()),
        }
    }
    at.push(parts[parts.len() - 1]);
    match fs::symlink_metadata(&at) {
        Ok(m) if !m.is_dir() => fs::remove_file(&at).map_err(|e| with_path(e, &at)),
        _ => Ok(()),
    }
}

/// Checks, before any work, that a single file can be written to `path` (as
/// [`write_atomic`] writes it): it is not a folder, and its folder (created if needed) takes
/// a new file.
///
/// # Errors
/// The first I/O error, naming the path.
pub fn probe_file(path: &Path) -> io::Result<()> {
    if path.file_name().is_none() {
        return Err(with_path(
            io::Error::new(io::ErrorKind::InvalidInput, "names no file"),
            path,
        ));
    }
    if path.is_dir() {
        return Err(with_path(
            io::Error::new(io::ErrorKind::AlreadyExists, "is a folder, not a file"),
            path,
        ));
    }
    let dir = parent_of(path);
    fs::create_dir_all(&dir).map_err(|e| with_path(e, &dir))?;
    tempfile::Builder::new()
        .prefix(&format!(".{}.", file_name(path)))
        .suffix(".tmp")
        .tempfile_in(&dir)
        .map(drop)
        .map_err(|e| with_path(e, &dir))
}

/// Renames the files staged beside their targets into place, in order.
fn persist_beside(beside: Vec<(PathBuf, tempfile::TempPath)>) -> io::Result<Vec<PathBuf>> {
    let mut out = Vec::with_capacity(beside.len());
    for (to, tmp) in beside {
        tmp.persist(&to).map_err(|e| with_path(e.error, &to))?;
        out.push(to);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    thread_local! {
        /// A simulated interruption: the step of [`Outputs::commit`] it stops at, and how
        /// many of that step pass first.
        static INTERRUPT: Cell<Option<(&'static str, usize)>> = const { Cell::new(None) };
    }

    /// Fails at the step [`interrupt_at`] named, as a process killed there would stop.
    pub(super) fn interrupt_point(step: &'static str) -> io::Result<()> {
        INTERRUPT.with(|c| match c.get() {
            Some((s, 0)) if s == step => {
                c.set(None);
                Err(io::Error::other(format!("interrupted at {step}")))
            }
            Some((s, n)) if s == step => {
                c.set(Some((s, n - 1)));
                Ok(())
            }
            _ => Ok(()),
        })
    }

    fn interrupt_at(step: &'static str, after: usize) {
        INTERRUPT.with(|c| c.set(Some((step, after))));
    }

    fn set(dir: &Path, files: &[(&str, &str)]) -> io::Result<Vec<PathBuf>> {
        let mut out = Outputs::new(dir);
        for (n, t) in files {
            out.add(*n, *t);
        }
        out.commit()
    }

    fn read(dir: &Path, name: &str) -> Option<String> {
        fs::read_to_string(dir.join(name)).ok()
    }

    #[test]
    fn a_new_set_replaces_the_older_set_whole_and_leaves_the_users_files() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("set");
        let older = [
            ("report.md", "old report"),
            ("results.json", "old"),
            ("runs.csv", "old rows"),
            ("maps/a.png", "old map"),
        ];
        set(&dir, &older).unwrap();
        assert_eq!(
            read(&dir, MANIFEST).unwrap(),
            "report.md\nresults.json\nruns.csv\nmaps/a.png\n"
        );
        fs::write(dir.join("notes.txt"), "the user's").unwrap();
        set(&dir, &[("runs.csv", "new rows"), ("INTERRUPTED.md", "new")]).unwrap();
        assert_eq!(read(&dir, "runs.csv").unwrap(), "new rows");
        assert_eq!(read(&dir, "INTERRUPTED.md").unwrap(), "new");
        for gone in ["report.md", "results.json", "maps/a.png", INCOMPLETE] {
            assert!(
                !dir.join(gone).exists(),
                "{gone} is left from the older set"
            );
        }
        assert_eq!(read(&dir, "notes.txt").unwrap(), "the user's");
        assert_eq!(read(&dir, MANIFEST).unwrap(), "runs.csv\nINTERRUPTED.md\n");
        assert!(leftovers(root.path()).is_empty() && leftovers(&dir).is_empty());
    }

    #[test]
    fn a_command_that_starts_marks_the_older_set_until_its_own_is_in_place() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("set");
        set(&dir, &[("report.md", "old"), ("results.json", "old")]).unwrap();
        // Started: the older set is marked, and otherwise untouched.
        let mut out = Outputs::new(&dir);
        out.prepare().unwrap();
        out.prepare().unwrap();
        assert!(read(&dir, INCOMPLETE).unwrap().contains("earlier run"));
        assert_eq!(read(&dir, "report.md").unwrap(), "old");
        // Given up cleanly (an error before writing): the folder is as it was.
        drop(out);
        assert!(!dir.join(INCOMPLETE).exists());
        // Killed after it started (no destructor runs): the marker stays.
        let mut out = Outputs::new(&dir);
        out.prepare().unwrap();
        std::mem::forget(out);
        assert!(dir.join(INCOMPLETE).exists());
        assert_eq!(read(&dir, "results.json").unwrap(), "old");
        // The next run that finishes replaces the set and the marker.
        set(&dir, &[("report.md", "new")]).unwrap();
        assert!(!dir.join(INCOMPLETE).exists() && !dir.join("results.json").exists());
        assert_eq!(read(&dir, "report.md").unwrap(), "new");
    }

    #[test]
    fn an_interruption_while_the_set_is_replaced_leaves_the_marker() {
        for (step, after) in [("remove", 0), ("rename", 0), ("rename", 1), ("manifest", 0)] {
            let root = tempfile::tempdir().unwrap();
            let dir = root.path().join("set");
            let older = [
                ("report.md", "old"),
                ("results.json", "old"),
                ("runs.csv", "old"),
            ];
            set(&dir, &older).unwrap();
            interrupt_at(step, after);
            let err = set(&dir, &[("runs.csv", "new"), ("INTERRUPTED.md", "new")]).unwrap_err();
            assert!(err.to_string().contains("interrupted"), "{step}: {err}");
            assert!(
                dir.join(INCOMPLETE).exists(),
                "{step} {after}: the folder is a mix and says nothing"
            );
            // The folder holds no new file without the marker beside it, and the next
            // finished run leaves exactly its own set.
            set(&dir, &[("runs.csv", "newer")]).unwrap();
            assert!(!dir.join(INCOMPLETE).exists(), "{step}");
            for gone in ["report.md", "results.json"] {
                assert!(!dir.join(gone).exists(), "{step} {after}: {gone} stayed");
            }
            assert_eq!(read(&dir, "runs.csv").unwrap(), "newer");
            assert!(leftovers(root.path()).is_empty(), "{step}");
        }
    }

    #[test]
    fn the_manifest_never_reaches_outside_the_folder() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("set");
        set(&dir, &[("a.txt", "a")]).unwrap();
        fs::write(root.path().join("outside.txt"), "keep").unwrap();
        fs::create_dir(root.path().join("elsewhere")).unwrap();
        fs::write(root.path().join("elsewhere/x.txt"), "keep").unwrap();
        #[cfg(unix)]
        std::os::unix::fs::symlink(root.path().join("elsewhere"), dir.join("link")).unwrap();
        fs::create_dir(dir.join("folder")).unwrap();
        let outside = root.path().join("outside.txt").display().to_string();
        fs::write(
            dir.join(MANIFEST),
            format!("../outside.txt\n{outside}\nlink/x.txt\nfolder\n.hidden\na.txt\n"),
        )
        .unwrap();
        set(&dir, &[("b.txt", "b")]).unwrap();
        assert_eq!(read(root.path(), "outside.txt").unwrap(), "keep");
        assert_eq!(read(root.path(), "elsewhere/x.txt").unwrap(), "keep");
        assert!(dir.join("folder").is_dir());
        assert!(!dir.join("a.txt").exists());
    }

    #[test]
    fn prepare_fails_at_once_where_the_set_cannot_go() {
        let root = tempfile::tempdir().unwrap();
        let file = root.path().join("file");
        fs::write(&file, "x").unwrap();
        // The target is a file; the target's parent is a file.
        for dir in [file.clone(), file.join("sub")] {
            let err = Outputs::new(&dir).prepare().unwrap_err();
            assert!(err.to_string().contains("file"), "{err}");
        }
        #[cfg(target_os = "linux")]
        {
            let err = Outputs::new("/proc/veer-out").prepare().unwrap_err();
            assert!(err.to_string().contains("/proc"), "{err}");
            assert!(probe_file(Path::new("/proc/veer-out.json")).is_err());
        }
        assert!(probe_file(root.path()).is_err());
        assert!(probe_file(&file.join("x.json")).is_err());
        probe_file(&root.path().join("new/x.json")).unwrap();
        assert!(leftovers(&root.path().join("new")).is_empty());
        assert!(leftovers(root.path()).is_empty());
        // A manifest that cannot be read stops the set before the work, naming it.
        let dir = root.path().join("set");
        fs::create_dir_all(dir.join(MANIFEST)).unwrap();
        let err = Outputs::new(&dir).prepare().unwrap_err();
        assert!(err.to_string().contains(MANIFEST), "{err}");
        assert!(!dir.join(INCOMPLETE).exists());
    }

    fn leftovers(dir: &Path) -> Vec<String> {
        fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp") || n.contains(".staging-"))
            .collect()
    }

    #[test]
    fn writes_whole_files_and_leaves_no_temporaries() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("set");
        let mut out = Outputs::new(&dir);
        out.add("a.txt", "alpha");
        out.add("sub/b.txt", "beta");
        let paths = out.commit().unwrap();
        assert_eq!(paths.len(), 2);
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "alpha");
        assert_eq!(fs::read_to_string(dir.join("sub/b.txt")).unwrap(), "beta");
        assert!(leftovers(&dir).is_empty());
        assert!(leftovers(root.path()).is_empty());
        // Into an existing folder: the set's files replace their old versions, others stay.
        fs::write(dir.join("mine.txt"), "user's").unwrap();
        let mut again = Outputs::new(&dir);
        again.add("a.txt", "alpha 2");
        again.commit().unwrap();
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "alpha 2");
        assert_eq!(fs::read_to_string(dir.join("mine.txt")).unwrap(), "user's");
        assert!(leftovers(root.path()).is_empty());
        // A path that cannot be a file fails and names it.
        let err = write_atomic(&dir.join("sub"), b"x").unwrap_err();
        assert!(err.to_string().contains("sub"));
    }

    #[test]
    fn names_that_leave_the_folder_are_refused_and_nothing_is_written() {
        for bad in [
            "../x",
            "a/../../x",
            "/etc/x",
            "",
            ".hidden",
            "a/./b",
            "sub/..",
        ] {
            assert!(check_relative(bad).is_err(), "{bad:?} accepted");
            let root = tempfile::tempdir().unwrap();
            let dir = root.path().join("set");
            let mut out = Outputs::new(&dir);
            out.add("good.txt", "g");
            out.add(bad, "b");
            let err = out.commit().unwrap_err();
            assert_eq!(err.kind(), io::ErrorKind::InvalidInput, "{bad:?}");
            assert!(!dir.exists(), "{bad:?}: the set was half-written");
            assert!(leftovers(root.path()).is_empty());
        }
        assert!(check_relative("map-course-fig4.svg").is_ok());
        assert!(check_relative("maps/a.png").is_ok());
    }

    #[test]
    fn a_file_beside_the_folder_lands_with_the_set_or_not_at_all() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("set");
        let target = root.path().join("run.mcap");
        let mut out = Outputs::new(&dir);
        out.add("a.txt", "alpha");
        let mut f = out.stream_beside(&target).unwrap();
        f.write_all(b"0123456789").unwrap();
        f.seek(SeekFrom::Start(2)).unwrap();
        f.write_all(b"xy").unwrap();
        f.finish().unwrap();
        assert!(!target.exists(), "nothing lands before the commit");
        let paths = out.commit().unwrap();
        assert_eq!(paths, vec![dir.join("a.txt"), target.clone()]);
        assert_eq!(fs::read(&target).unwrap(), b"01xy456789");
        assert!(leftovers(root.path()).is_empty());
        // A set dropped before its commit leaves neither the file nor its temporary.
        let other = root.path().join("other.mcap");
        let mut out = Outputs::new(root.path().join("set2"));
        out.add("a.txt", "alpha");
        out.stream_beside(&other).unwrap().finish().unwrap();
        drop(out);
        assert!(!other.exists() && leftovers(root.path()).is_empty());
        // A folder that does not exist is refused, naming the file; none is made.
        let mut out = Outputs::new(root.path().join("set3"));
        let err = out
            .stream_beside(root.path().join("no/such/x.mcap"))
            .unwrap_err();
        assert!(err.to_string().contains("x.mcap"), "{err}");
        assert!(!root.path().join("no").exists());
        // A folder where the file goes: refused before anything moves.
        fs::create_dir(root.path().join("taken.mcap")).unwrap();
        let mut out = Outputs::new(root.path().join("set4"));
        out.add("a.txt", "alpha");
        out.stream_beside(root.path().join("taken.mcap"))
            .unwrap()
            .finish()
            .unwrap();
        let err = out.commit().unwrap_err();
        assert!(err.to_string().contains("taken.mcap"), "{err}");
        assert!(!root.path().join("set4").exists());
        assert!(leftovers(root.path()).is_empty());
    }

    #[test]
    fn a_failing_file_leaves_the_target_untouched() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("set");
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("a.txt"), "old").unwrap();
        let mut out = Outputs::new(&dir);
        out.add("a.txt", "new");
        // A file and a folder of the same name: the second cannot be staged.
        out.add("b", "file");
        out.add("b/c.txt", "under a file");
        assert!(out.commit().is_err());
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "old");
        assert!(!dir.join("b").exists());
        assert!(leftovers(root.path()).is_empty());
        // A folder where a file of the set goes: refused before any file moves.
        fs::create_dir_all(dir.join("z.json/inner")).unwrap();
        let mut out = Outputs::new(&dir);
        out.add("a.txt", "new");
        out.add("z.json", "{}");
        let err = out.commit().unwrap_err();
        assert!(err.to_string().contains("z.json"), "{err}");
        assert_eq!(fs::read_to_string(dir.join("a.txt")).unwrap(), "old");
        assert!(leftovers(root.path()).is_empty());
    }
}
