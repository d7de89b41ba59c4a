//! Atomic output. A single file is written to a temporary name in its final folder and
//! renamed into place, so a reader sees the old file or the new one, never a part. A set of
//! files ([`Outputs`]) is staged whole in a temporary folder beside the target and moved in
//! only once every file of it is on disk.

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

/// A set of files built in memory and written together by [`Outputs::commit`]: nothing is
/// written until everything has been computed, and nothing lands in the folder until every
/// file is on disk.
#[derive(Debug, Default)]
pub struct Outputs {
    dir: PathBuf,
    files: Vec<(String, Option<Vec<u8>>)>,
    staging: Option<tempfile::TempDir>,
    /// Files of the set outside `dir` ([`Outputs::stream_beside`]): each target and its
    /// hidden temporary file in the target's folder (removed if the set is dropped).
    beside: Vec<(PathBuf, tempfile::TempPath)>,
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
        }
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
    /// folder beside the target (`.NAME.staging-*`). If the target folder did not exist, the
    /// staging folder is renamed to it, one atomic step; otherwise each file is renamed into
    /// it (each rename atomic), and files of the folder that are not in the set are left as
    /// they were. On any error the staging folder is removed and the target is untouched.
    ///
    /// # Errors
    /// A name that would leave the folder, or the first I/O error, naming the file.
    pub fn commit(mut self) -> io::Result<Vec<PathBuf>> {
        for (name, _) in &self.files {
            check_relative(name).map_err(|m| io::Error::new(io::ErrorKind::InvalidInput, m))?;
        }
        self.staging()?;
        let staging = self.staging.take().expect("made above");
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
        let mut written: Vec<PathBuf> = self.files.iter().map(|(n, _)| self.dir.join(n)).collect();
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
        if !self.dir.is_dir() {
            return Err(with_path(
                io::Error::new(io::ErrorKind::AlreadyExists, "exists and is not a folder"),
                &self.dir,
            ));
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
        for ((name, _), to) in self.files.iter().zip(&written) {
            if let Some(d) = to.parent() {
                fs::create_dir_all(d).map_err(|e| with_path(e, d))?;
            }
            fs::rename(staging.path().join(name), to).map_err(|e| with_path(e, to))?;
        }
        written.extend(persist_beside(beside)?);
        Ok(written)
    }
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
