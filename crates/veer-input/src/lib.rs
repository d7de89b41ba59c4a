#![forbid(unsafe_code)]
//! # veer-input
//!
//! Every file veer reads goes through [`read_bytes`] or [`read_text`]:
//!
//! - only a regular file is read (after symbolic links are followed); a device such as
//!   `/dev/zero`, a FIFO, a socket or a directory is refused before it is read;
//! - at most the caller's limit is read, counted while reading (file metadata is not
//!   trusted: it says 0 bytes for devices and can change while the file is read), and a
//!   file longer than the limit is refused;
//! - an error names the file and what was wrong with it, never the file's contents.
//!
//! The limits of every kind of input are the constants in [`limit`], documented there and
//! in docs/scenarios.md ("Input limits"). A parser given the text then works in memory
//! proportional to the limit.

use std::fmt;
use std::fs::File;
use std::io::{self, Read};
use std::path::{Path, PathBuf};

/// The most bytes veer reads from each kind of input file.
pub mod limit {
    /// A scenario file (TOML): 1 MiB. The shipped ones are under 8 KiB.
    pub const SCENARIO_BYTES: u64 = 1 << 20;
    /// An experiment, suite, benchmark or fault configuration (TOML): 1 MiB.
    pub const CONFIG_BYTES: u64 = 1 << 20;
    /// An occupancy map's YAML header: 64 KiB (a map_server header is a few hundred bytes).
    pub const MAP_HEADER_BYTES: u64 = 64 << 10;
    /// An occupancy map's image (PGM or PNG): 64 MiB. The largest map veer decodes has
    /// 16 million cells (4000 x 4000, `veer_sim::map::MAX_CELLS`): 16 MB as a binary PGM,
    /// up to 4 bytes a pixel (`255 `) as a text one.
    pub const MAP_IMAGE_BYTES: u64 = 64 << 20;
    /// A ROS 2 parameters file (YAML): 1 MiB.
    pub const PARAMS_BYTES: u64 = 1 << 20;
    /// A rosbag2 MCAP file for `veer bag`: 1 GiB, read in pieces ([`super::BoundedFile`]),
    /// never whole (a 30 s run of `veer ros --record` is about 5.7 MB).
    pub const BAG_BYTES: u64 = 1 << 30;
    /// One record of a bag (a message, schema or other record, after decompression): 64 MiB.
    /// The reader holds a few records at once, so this bounds its memory; a raw 4K camera
    /// frame (25 MB) fits, a message larger than any sensor's does not.
    pub const BAG_RECORD_BYTES: u64 = 64 << 20;
    /// A calibration table for `veer calibrate` (CSV): 16 MiB, about 500 000 rows.
    pub const CALIBRATION_BYTES: u64 = 16 << 20;
    /// A campaign shard (`shard.json`) for `veer merge`: 256 MiB.
    pub const SHARD_BYTES: u64 = 256 << 20;
    /// A recorded drive for `--replay` (CSV): 64 MiB.
    pub const REPLAY_BYTES: u64 = 64 << 20;
    /// A tuning result (`tune-result.json`, `benchmark-tuning.json`, `stage1.json`): 16 MiB.
    pub const TUNING_BYTES: u64 = 16 << 20;
    /// A pre-shared key file for the hardware-in-the-loop link (`--key-file`): 1 KiB. A key
    /// is 64 hexadecimal digits and a newline; the room left is for a comment-free file
    /// with stray whitespace, not for anything else.
    pub const KEY_FILE_BYTES: u64 = 1 << 10;
    /// The list of an output folder's files that veer wrote last (`.veer-outputs`, one name
    /// a line): 1 MiB. The experiment's is under 1 KiB (about 30 names).
    pub const OUTPUT_MANIFEST_BYTES: u64 = 1 << 20;
}

/// The most characters of a file an error quotes: a key, a column name or a value that is
/// wrong is shown cut to this many (a 50 MB field is not echoed whole).
pub const ECHO_CHARS: usize = 32;

/// `text` as an error may quote it: at most [`ECHO_CHARS`] characters, a control
/// character or a back quote as `?`, and a longer text cut, followed by `...` and its length.
///
/// # Example
/// ```
/// assert_eq!(veer_input::excerpt("abc"), "abc");
/// let long = "x".repeat(1000);
/// assert_eq!(veer_input::excerpt(&long), format!("{}... (1000 bytes)", "x".repeat(32)));
/// ```
pub fn excerpt(text: &str) -> String {
    let mut out: String = text
        .chars()
        .take(ECHO_CHARS)
        .map(|c| if c.is_control() || c == '`' { '?' } else { c })
        .collect();
    if text.chars().nth(ECHO_CHARS).is_some() {
        out.push_str(&format!("... ({} bytes)", text.len()));
    }
    out
}

/// A parser's message (serde, TOML, YAML, CSV) made fit for an error about a file: its
/// first line, with every double-quoted string left out (serde quotes a string value it did
/// not expect: `invalid type: string "...", expected f64` becomes `invalid type: string,
/// expected f64`) and every back-quoted piece cut to an [`excerpt`] (`` unknown field `...` ``
/// keeps at most [`ECHO_CHARS`] characters of the key). What is left names what was
/// expected, never more than a few dozen characters of the file.
///
/// # Example
/// ```
/// let m = veer_input::scrub("invalid type: string \"-----BEGIN KEY-----\", expected f64");
/// assert_eq!(m, "invalid type: string, expected f64");
/// ```
pub fn scrub(message: &str) -> String {
    let line = message.trim().lines().next().unwrap_or("").trim();
    let mut out = String::new();
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match c {
            '"' => {
                // Up to the closing quote, past escaped ones (serde writes strings as Rust
                // debug strings).
                let mut escaped = false;
                for d in chars.by_ref() {
                    match (escaped, d) {
                        (false, '\\') => escaped = true,
                        (false, '"') => break,
                        _ => escaped = false,
                    }
                }
                if out.ends_with(' ') {
                    out.pop();
                }
            }
            '`' => {
                let inner: String = chars.by_ref().take_while(|d| *d != '`').collect();
                out.push('`');
                out.push_str(&excerpt(&inner));
                out.push('`');
            }
            c if c.is_control() => out.push('?'),
            c => out.push(c),
        }
    }
    // Whatever a parser says beyond this is not worth a line of its own.
    const MESSAGE_CHARS: usize = 400;
    if out.chars().count() > MESSAGE_CHARS {
        out = out.chars().take(MESSAGE_CHARS).collect();
        out.push_str("...");
    }
    out
}

/// The 1-based line and column (in characters) of byte `offset` of `text`.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let mut at = offset.min(text.len());
    while !text.is_char_boundary(at) {
        at -= 1;
    }
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Why a file was not read.
#[derive(Debug)]
pub enum InputError {
    /// The file could not be opened or read.
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        source: io::Error,
    },
    /// Not a regular file: a device, FIFO, socket or directory.
    NotRegular {
        /// The file.
        path: PathBuf,
        /// What it is instead (`a directory`, `a device`, ...).
        kind: &'static str,
    },
    /// Longer than the limit.
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The limit, bytes.
        limit_bytes: u64,
    },
    /// Not UTF-8 text where text is meant.
    NotText {
        /// The file.
        path: PathBuf,
        /// The line (1-based) of the first byte that is not UTF-8.
        line: usize,
    },
}

impl InputError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            InputError::Io { path, .. }
            | InputError::NotRegular { path, .. }
            | InputError::TooLarge { path, .. }
            | InputError::NotText { path, .. } => path,
        }
    }
}

impl InputError {
    /// What was wrong, without the file: for an error whose file is named elsewhere (a
    /// scenario error has the file and line fields of its own).
    pub fn reason(&self) -> String {
        match self {
            InputError::Io { source, .. } => source.to_string(),
            InputError::NotRegular { kind, .. } => {
                format!("is {kind}, not a regular file (veer reads only regular files)")
            }
            InputError::TooLarge { limit_bytes, .. } => format!(
                "longer than the limit of {} for this kind of file",
                human_bytes(*limit_bytes)
            ),
            InputError::NotText { .. } => "not UTF-8 text".into(),
        }
    }

    /// The line the error is on, if it has one (the first byte that is not UTF-8).
    pub fn line(&self) -> Option<usize> {
        match self {
            InputError::NotText { line, .. } => Some(*line),
            _ => None,
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path().display())?;
        if let Some(line) = self.line() {
            write!(f, ":{line}")?;
        }
        write!(f, ": {}", self.reason())
    }
}

impl std::error::Error for InputError {}

/// `1048576` as `1 MiB`.
pub fn human_bytes(n: u64) -> String {
    const UNITS: [(u64, &str); 3] = [(1 << 30, "GiB"), (1 << 20, "MiB"), (1 << 10, "KiB")];
    for (size, unit) in UNITS {
        if n >= size && n.is_multiple_of(size) {
            return format!("{} {unit}", n / size);
        }
    }
    format!("{n} bytes")
}

fn kind_of(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a directory");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO");
        }
        if t.is_socket() {
            return Some("a socket");
        }
        if t.is_block_device() || t.is_char_device() {
            return Some("a device");
        }
    }
    Some("not a regular file")
}

/// Opens `path` for a bounded read: a regular file, checked before it is opened (so that
/// opening a FIFO cannot block) and again on the open handle.
///
/// # Errors
/// [`InputError::Io`] or [`InputError::NotRegular`].
pub fn open_regular(path: &Path) -> Result<File, InputError> {
    let io = |source| InputError::Io {
        path: path.to_path_buf(),
        source,
    };
    let meta = std::fs::metadata(path).map_err(io)?;
    if let Some(kind) = kind_of(&meta) {
        return Err(InputError::NotRegular {
            path: path.to_path_buf(),
            kind,
        });
    }
    let file = File::open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if let Some(kind) = kind_of(&meta) {
        return Err(InputError::NotRegular {
            path: path.to_path_buf(),
            kind,
        });
    }
    Ok(file)
}

/// Reads the regular file at `path`, at most `limit_bytes` of it.
///
/// # Errors
/// The file is not a regular file, cannot be read, or is longer than `limit_bytes`.
pub fn read_bytes(path: impl AsRef<Path>, limit_bytes: u64) -> Result<Vec<u8>, InputError> {
    let path = path.as_ref();
    if builtin::is_builtin(path) {
        let bytes = builtin::get(path).ok_or_else(|| InputError::Io {
            path: path.to_path_buf(),
            source: io::Error::new(io::ErrorKind::NotFound, "no such built-in file"),
        })?;
        if bytes.len() as u64 > limit_bytes {
            return Err(InputError::TooLarge {
                path: path.to_path_buf(),
                limit_bytes,
            });
        }
        return Ok(bytes.to_vec());
    }
    let file = open_regular(path)?;
    let mut out = Vec::new();
    // One byte past the limit tells a file of exactly the limit from a longer one.
    file.take(limit_bytes.saturating_add(1))
        .read_to_end(&mut out)
        .map_err(|source| InputError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    if out.len() as u64 > limit_bytes {
        return Err(InputError::TooLarge {
            path: path.to_path_buf(),
            limit_bytes,
        });
    }
    Ok(out)
}

/// A regular file read in pieces, at most a limit of it in all: for inputs too large to
/// hold whole (a rosbag), whose reader keeps a bounded window.
#[derive(Debug)]
pub struct BoundedFile {
    file: File,
    path: PathBuf,
    limit_bytes: u64,
    read_bytes: u64,
}

impl BoundedFile {
    /// Opens the regular file at `path` to read at most `limit_bytes` of it.
    ///
    /// # Errors
    /// [`InputError::Io`] or [`InputError::NotRegular`] (before anything is read).
    pub fn open(path: impl AsRef<Path>, limit_bytes: u64) -> Result<BoundedFile, InputError> {
        let path = path.as_ref();
        Ok(BoundedFile {
            file: open_regular(path)?,
            path: path.to_path_buf(),
            limit_bytes,
            read_bytes: 0,
        })
    }

    /// Reads the next piece into `buf`; 0 at the end of the file.
    ///
    /// # Errors
    /// [`InputError::Io`], or [`InputError::TooLarge`] as soon as the bytes read pass the
    /// limit (counted, not taken from the file's metadata).
    pub fn read_piece(&mut self, buf: &mut [u8]) -> Result<usize, InputError> {
        // One byte past the limit tells a file of exactly the limit from a longer one.
        let left = self.limit_bytes.saturating_add(1) - self.read_bytes.min(self.limit_bytes);
        let want = buf.len().min(usize::try_from(left).unwrap_or(usize::MAX));
        let n = loop {
            match self.file.read(&mut buf[..want]) {
                Ok(n) => break n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(source) => {
                    return Err(InputError::Io {
                        path: self.path.clone(),
                        source,
                    });
                }
            }
        };
        self.read_bytes += n as u64;
        if self.read_bytes > self.limit_bytes {
            return Err(InputError::TooLarge {
                path: self.path.clone(),
                limit_bytes: self.limit_bytes,
            });
        }
        Ok(n)
    }

    /// Bytes read so far.
    pub fn read_bytes(&self) -> u64 {
        self.read_bytes
    }
}

/// Reads the regular file at `path` as UTF-8 text, at most `limit_bytes` of it.
///
/// # Errors
/// As [`read_bytes`], and [`InputError::NotText`] with the line of the first byte that is
/// not UTF-8.
pub fn read_text(path: impl AsRef<Path>, limit_bytes: u64) -> Result<String, InputError> {
    let path = path.as_ref();
    let bytes = read_bytes(path, limit_bytes)?;
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..at].iter().filter(|b| **b == b'\n').count();
        InputError::NotText {
            path: path.to_path_buf(),
            line,
        }
    })
}

/// Files built into the program (the shipped scenarios and experiment configurations of
/// the `veer` binary), read through [`read_bytes`] and [`read_text`] under the path
/// `<built-in>/RELATIVE` as if they were on disk: a copied or installed binary finds them
/// without the source tree. A program installs its table once with [`install`]; paths
/// under [`ROOT`] are served from it and from nowhere else.
pub mod builtin {
    use std::path::{Component, Path, PathBuf};
    use std::sync::OnceLock;

    /// The first component of a built-in file's path.
    pub const ROOT: &str = "<built-in>";

    /// A built-in file: its path below [`ROOT`] (`/`-separated, e.g.
    /// `scenarios/course-fig4.toml`) and its bytes.
    pub type Entry = (&'static str, &'static [u8]);

    static FILES: OnceLock<&'static [Entry]> = OnceLock::new();

    /// Installs the table of built-in files; later calls are ignored (one table per
    /// process).
    pub fn install(files: &'static [Entry]) {
        let _ = FILES.set(files);
    }

    fn files() -> &'static [Entry] {
        FILES.get().copied().unwrap_or(&[])
    }

    /// Whether `path` is under [`ROOT`] (whether or not such a file is built in).
    pub fn is_builtin(path: &Path) -> bool {
        path.components().next() == Some(Component::Normal(ROOT.as_ref()))
    }

    /// `path` below [`ROOT`] with `.` and `..` resolved (`None`: not under it, or `..`
    /// past it), `/`-separated.
    pub fn relative(path: &Path) -> Option<String> {
        if !is_builtin(path) {
            return None;
        }
        let mut parts: Vec<&str> = Vec::new();
        for c in path.components().skip(1) {
            match c {
                Component::CurDir => {}
                Component::ParentDir => {
                    parts.pop()?;
                }
                Component::Normal(p) => parts.push(p.to_str()?),
                Component::RootDir | Component::Prefix(_) => return None,
            }
        }
        Some(parts.join("/"))
    }

    /// `path` with `.` and `..` below [`ROOT`] resolved (`<built-in>/experiments/../a` is
    /// `<built-in>/a`); any other path as it is.
    pub fn normalize(path: &Path) -> PathBuf {
        relative(path).map_or_else(|| path.to_path_buf(), |r| Path::new(ROOT).join(r))
    }

    /// The bytes of the built-in file at `path`, if there is one.
    pub fn get(path: &Path) -> Option<&'static [u8]> {
        let rel = relative(path)?;
        files()
            .iter()
            .find(|(name, _)| *name == rel)
            .map(|(_, bytes)| *bytes)
    }

    /// The path of the built-in file `relative` (`scenarios/course-fig4.toml`), if there
    /// is one: `<built-in>/scenarios/course-fig4.toml`.
    pub fn path_of(relative: &str) -> Option<PathBuf> {
        let p = Path::new(ROOT).join(relative);
        get(&p).map(|_| normalize(&p))
    }

    /// The built-in files directly in the folder `dir` (`scenarios`), their names only,
    /// in the table's order.
    pub fn list(dir: &str) -> Vec<&'static str> {
        files()
            .iter()
            .filter_map(|(name, _)| name.strip_prefix(dir)?.strip_prefix('/'))
            .filter(|rest| !rest.contains('/'))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    #[test]
    fn built_in_files_are_read_under_their_root_and_only_there() {
        static TABLE: [builtin::Entry; 2] = [
            ("scenarios/a.toml", b"name = \"a\"\n"),
            ("scenarios/maps/m.yaml", b"0123456789"),
        ];
        builtin::install(&TABLE);
        let root = Path::new(builtin::ROOT);
        assert_eq!(
            read_text(root.join("scenarios/a.toml"), 100).unwrap(),
            "name = \"a\"\n"
        );
        // `..` and `.` resolve below the root, as a configuration's relative paths do.
        let via = root.join("experiments/../scenarios/./maps/m.yaml");
        assert_eq!(read_bytes(&via, 10).unwrap(), b"0123456789");
        assert!(matches!(
            read_bytes(&via, 9).unwrap_err(),
            InputError::TooLarge { limit_bytes: 9, .. }
        ));
        let missing = read_bytes(root.join("scenarios/b.toml"), 100).unwrap_err();
        assert!(
            missing
                .to_string()
                .starts_with("<built-in>/scenarios/b.toml: ")
        );
        assert!(read_bytes(root.join("../scenarios/a.toml"), 100).is_err());
        // The same relative path on disk is not the built-in file.
        assert!(read_bytes("scenarios/a.toml", 100).is_err());
        assert_eq!(builtin::list("scenarios"), ["a.toml"]);
        assert_eq!(
            builtin::path_of("scenarios/maps/m.yaml"),
            Some(root.join("scenarios/maps/m.yaml"))
        );
        assert_eq!(builtin::path_of("scenarios/none.toml"), None);
    }

    #[test]
    fn a_file_within_the_limit_is_read_whole_and_one_past_it_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.toml");
        std::fs::write(&p, b"0123456789").unwrap();
        assert_eq!(read_bytes(&p, 10).unwrap(), b"0123456789");
        let e = read_bytes(&p, 9).unwrap_err();
        assert!(
            matches!(e, InputError::TooLarge { limit_bytes: 9, .. }),
            "{e}"
        );
        assert!(e.to_string().starts_with(&p.display().to_string()));
    }

    #[cfg(unix)]
    #[test]
    fn devices_directories_and_fifos_are_refused_before_a_byte_is_read() {
        let e = read_bytes("/dev/zero", 1 << 20).unwrap_err();
        assert!(
            matches!(
                e,
                InputError::NotRegular {
                    kind: "a device",
                    ..
                }
            ),
            "{e}"
        );
        let dir = tempfile::tempdir().unwrap();
        let e = read_bytes(dir.path(), 1 << 20).unwrap_err();
        assert!(
            matches!(
                e,
                InputError::NotRegular {
                    kind: "a directory",
                    ..
                }
            ),
            "{e}"
        );
        // A FIFO with no writer would block an open(2) for reading: it must be refused
        // without being opened. mkfifo(1) makes one without unsafe code.
        let fifo = dir.path().join("fifo");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if made.is_ok_and(|s| s.success()) {
            let e = read_text(&fifo, 1 << 20).unwrap_err();
            assert!(
                matches!(e, InputError::NotRegular { kind: "a FIFO", .. }),
                "{e}"
            );
        }
    }

    #[test]
    fn errors_name_the_file_and_line_but_never_echo_the_contents() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("secret.pem");
        let mut f = std::fs::File::create(&p).unwrap();
        f.write_all(b"-----BEGIN PRIVATE KEY-----\nMIIEvQIBADANBg\n\xff\xfe tail\n")
            .unwrap();
        drop(f);
        let e = read_text(&p, 1 << 20).unwrap_err();
        let msg = e.to_string();
        assert!(matches!(e, InputError::NotText { line: 3, .. }), "{msg}");
        assert!(!msg.contains("PRIVATE") && !msg.contains("MIIE"), "{msg}");
        let e = read_text(dir.path().join("missing"), 10).unwrap_err();
        assert!(matches!(e, InputError::Io { .. }));
    }

    #[test]
    fn a_file_read_in_pieces_stops_one_byte_past_its_limit() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.mcap");
        std::fs::write(&p, b"0123456789").unwrap();
        let mut f = BoundedFile::open(&p, 10).unwrap();
        let mut buf = [0u8; 4];
        let mut got = Vec::new();
        loop {
            let n = f.read_piece(&mut buf).unwrap();
            if n == 0 {
                break;
            }
            got.extend_from_slice(&buf[..n]);
        }
        assert_eq!((got.as_slice(), f.read_bytes()), (&b"0123456789"[..], 10));
        let mut f = BoundedFile::open(&p, 9).unwrap();
        let mut buf = [0u8; 64];
        let e = loop {
            match f.read_piece(&mut buf) {
                Ok(0) => panic!("read to the end past the limit"),
                Ok(_) => {}
                Err(e) => break e,
            }
        };
        assert!(
            matches!(e, InputError::TooLarge { limit_bytes: 9, .. }),
            "{e}"
        );
        assert!(f.read_bytes() <= 10);
        #[cfg(unix)]
        {
            let e = BoundedFile::open("/dev/zero", 1 << 20).unwrap_err();
            assert!(
                matches!(
                    e,
                    InputError::NotRegular {
                        kind: "a device",
                        ..
                    }
                ),
                "{e}"
            );
        }
    }

    #[test]
    fn excerpts_are_bounded_and_quoting_parsers_are_scrubbed() {
        let secret = "-----BEGIN OPENSSH PRIVATE KEY-----\nb3BlbnNzaC1rZXktdjEAAAAA";
        let e = excerpt(&secret.repeat(1000));
        assert!(e.chars().count() < ECHO_CHARS + 30, "{e}");
        let tail = format!("... ({} bytes)", 1000 * secret.len());
        assert!(!e.contains('\n') && e.ends_with(&tail), "{e}");
        assert_eq!(excerpt("a`b\tc"), "a?b?c");
        let m = scrub(&format!(
            "invalid type: string {secret:?}, expected struct MapMeta at line 1 column 1"
        ));
        assert_eq!(
            m,
            "invalid type: string, expected struct MapMeta at line 1 column 1"
        );
        // An escaped quote inside the string does not end it.
        assert_eq!(
            scrub(r#"invalid value: string "a\"b AWS_SECRET", expected x"#),
            "invalid value: string, expected x"
        );
        let m = scrub(&format!(
            "unknown field `{}`, expected one of `image`, `mode`",
            "k".repeat(5000)
        ));
        assert!(m.starts_with("unknown field `kkkk") && m.len() < 120, "{m}");
        assert!(m.ends_with("expected one of `image`, `mode`"), "{m}");
        assert_eq!(scrub("invalid key\nexpected `=`\n"), "invalid key");
        assert!(scrub(&"y".repeat(10_000)).len() < 410);
    }

    #[test]
    fn lines_and_columns_count_characters() {
        assert_eq!(line_col("ab\ncd", 4), (2, 2));
        assert_eq!(line_col("é\né", 5), (2, 2));
        assert_eq!(line_col("ab", 99), (1, 3));
        // Inside a character: counted from its start.
        assert_eq!(line_col("é", 1), (1, 1));
    }

    #[test]
    fn sizes_print_in_their_unit() {
        assert_eq!(human_bytes(1 << 20), "1 MiB");
        assert_eq!(human_bytes(64 << 10), "64 KiB");
        assert_eq!(human_bytes(1000), "1000 bytes");
    }
}
