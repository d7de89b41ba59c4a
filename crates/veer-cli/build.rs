//! Builds the table of the files shipped with veer that the binary carries: every file under
//! the workspace's `scenarios/` and `experiments/`, so that a copied or installed `veer` finds
//! the shipped scenarios and configurations by name without the source tree
//! (`veer_input::builtin`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The folders of the workspace whose files are built in.
const SHIPPED: [&str; 2] = ["scenarios", "experiments"];

fn main() {
    let root = Path::new(&std::env::var("CARGO_MANIFEST_DIR").expect("set by cargo")).join("../..");
    let mut files = Vec::new();
    for dir in SHIPPED {
        let d = root.join(dir);
        println!("cargo:rerun-if-changed={}", d.display());
        walk(&d, dir, &mut files);
    }
    // Sorted: the same table, byte for byte, whatever order the file system lists.
    files.sort();
    let mut out = String::from(
        "/// The shipped files: (path below the workspace, bytes), sorted by path.\n\
         pub static FILES: &[veer_input::builtin::Entry] = &[\n",
    );
    for (rel, abs) in &files {
        let abs = abs.canonicalize().expect("a file just listed");
        writeln!(
            out,
            "    ({rel:?}, include_bytes!({:?})),",
            abs.display().to_string()
        )
        .expect("a String");
    }
    out.push_str("];\n");
    let dest = Path::new(&std::env::var("OUT_DIR").expect("set by cargo")).join("builtin_files.rs");
    std::fs::write(dest, out).expect("OUT_DIR is writable");
}

/// Every regular file below `dir` (its path below the workspace as `rel`), hidden files
/// left out.
fn walk(dir: &Path, rel: &str, files: &mut Vec<(String, PathBuf)>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue;
        }
        let path = e.path();
        let sub = format!("{rel}/{name}");
        if path.is_dir() {
            walk(&path, &sub, files);
        } else if path.is_file() {
            files.push((sub, path));
        }
    }
}
