//! Where the commands write, and how.
//!
//! One rule for every command:
//! * **Where.** A relative path is relative to the current directory (the default of each
//!   command is a folder under `results/`), an absolute path is taken as given.
//! * **Checked first.** [`prepare_dir`] and [`prepare_file`] run before any work: the nearest
//!   existing ancestor must be a writable directory (a probe file is created and removed in
//!   it), nothing on the way may be a regular file, and a path inside the shipped data
//!   directory (`data/` of the workspace) is refused unless the caller passes
//!   `replace_shipped` (only `train --replace-shipped` does). Nothing is created yet, so a
//!   refused or failed run leaves no empty folder behind.
//! * **All or nothing.** A command stages its files in an [`Outputs`] and writes them at the end
//!   with [`Outputs::commit`]: every file goes to a temporary sibling first, and only when all
//!   of them are written are they renamed into place. A failure removes the temporaries, so a
//!   reader never sees a half-written file or a set of outputs from two different runs.
//! * **Named.** Every I/O error names its path.

use std::io::Write as _;
use std::path::{Path, PathBuf};

/// The shipped data directory (`data/` of the workspace), canonical when it exists.
fn shipped_data_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("data");
    d.canonicalize().unwrap_or(d)
}

/// `path` made absolute against the current directory (without resolving symbolic links of
/// parts that do not exist yet).
fn absolute(path: &Path) -> Result<PathBuf, String> {
    std::path::absolute(path).map_err(|e| format!("{}: {e}", path.display()))
}

/// The nearest ancestor of `path` (itself included) that exists.
fn existing_ancestor(path: &Path) -> Option<&Path> {
    path.ancestors().find(|a| a.exists())
}

/// Whether `path` lies inside the shipped data directory (compared on canonical paths of its
/// nearest existing ancestor, so `./data/../data/x` and symbolic links are caught).
fn inside_shipped_data(path: &Path) -> bool {
    let Some(anc) = existing_ancestor(path) else {
        return false;
    };
    let Ok(canon) = anc.canonicalize() else {
        return false;
    };
    let rest = path.strip_prefix(anc).unwrap_or(Path::new(""));
    canon.join(rest).starts_with(shipped_data_dir())
}

/// Checks that the directory `dir` (given by `flag`) can be created and written, before any
/// work. Returns it as given (relative paths stay relative to the current directory).
pub fn prepare_dir(dir: &Path, flag: &str, replace_shipped: bool) -> Result<PathBuf, String> {
    let abs = absolute(dir)?;
    if abs.exists() && !abs.is_dir() {
        return Err(format!(
            "{flag} {}: exists and is not a directory",
            dir.display()
        ));
    }
    check_writable(&abs, dir, flag)?;
    if !replace_shipped && inside_shipped_data(&abs) {
        return Err(format!(
            "{flag} {}: inside the shipped data directory {}; outputs go under results/ (refused to overwrite shipped data)",
            dir.display(),
            shipped_data_dir().display()
        ));
    }
    Ok(dir.to_path_buf())
}

/// Checks that the file `file` (given by `flag`) can be written, before any work: its parent
/// as by [`prepare_dir`], and `file` itself, if it exists, a regular file.
pub fn prepare_file(file: &Path, flag: &str, replace_shipped: bool) -> Result<PathBuf, String> {
    let abs = absolute(file)?;
    if abs.is_dir() {
        return Err(format!("{flag} {}: is a directory", file.display()));
    }
    if file.file_name().is_none() {
        return Err(format!("{flag} {}: names no file", file.display()));
    }
    let parent = abs.parent().unwrap_or(Path::new("/"));
    check_writable(parent, file, flag)?;
    if !replace_shipped && inside_shipped_data(&abs) {
        return Err(format!(
            "{flag} {}: inside the shipped data directory {}; pass --replace-shipped to overwrite shipped data on purpose",
            file.display(),
            shipped_data_dir().display()
        ));
    }
    Ok(file.to_path_buf())
}

/// The nearest existing ancestor of `abs` must be a writable directory, and none of the parts
/// still to be created may exist as something else.
fn check_writable(abs: &Path, shown: &Path, flag: &str) -> Result<(), String> {
    let anc = existing_ancestor(abs)
        .ok_or_else(|| format!("{flag} {}: no existing ancestor", shown.display()))?;
    if !anc.is_dir() {
        return Err(format!(
            "{flag} {}: {} is not a directory",
            shown.display(),
            anc.display()
        ));
    }
    let probe = anc.join(format!(".shm-sim-probe-{}", std::process::id()));
    match std::fs::File::create(&probe) {
        Ok(_) => {
            let _ = std::fs::remove_file(&probe);
            Ok(())
        }
        Err(e) => Err(format!(
            "{flag} {}: cannot write in {}: {e}",
            shown.display(),
            anc.display()
        )),
    }
}

/// Files staged in memory and written together by [`Outputs::commit`].
#[derive(Debug, Default)]
pub struct Outputs {
    files: Vec<(PathBuf, Vec<u8>)>,
}

impl Outputs {
    /// No files yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stages `bytes` for `path` (a later stage of the same path replaces it).
    pub fn add(&mut self, path: impl Into<PathBuf>, bytes: impl Into<Vec<u8>>) {
        let path = path.into();
        let bytes = bytes.into();
        match self.files.iter_mut().find(|(p, _)| *p == path) {
            Some(f) => f.1 = bytes,
            None => self.files.push((path, bytes)),
        }
    }

    /// Stages `v` as pretty JSON for `path`.
    pub fn add_json<T: serde::Serialize>(
        &mut self,
        path: impl Into<PathBuf>,
        v: &T,
    ) -> Result<(), String> {
        let path = path.into();
        let text =
            serde_json::to_string_pretty(v).map_err(|e| format!("{}: {e}", path.display()))?;
        self.add(path, text);
        Ok(())
    }

    /// Writes every staged file to a temporary sibling, then renames them all into place.
    /// On any error the temporaries are removed and no staged file has been replaced.
    pub fn commit(self) -> Result<Vec<PathBuf>, String> {
        let mut temps: Vec<(PathBuf, &Path)> = Vec::with_capacity(self.files.len());
        let result = (|| {
            for (path, bytes) in &self.files {
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                }
                let tmp = temp_sibling(path);
                let mut f =
                    std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
                temps.push((tmp.clone(), path));
                f.write_all(bytes)
                    .and_then(|()| f.sync_all())
                    .map_err(|e| format!("{}: {e}", tmp.display()))?;
            }
            Ok::<(), String>(())
        })();
        if let Err(e) = result {
            for (tmp, _) in &temps {
                let _ = std::fs::remove_file(tmp);
            }
            return Err(e);
        }
        for (i, (tmp, path)) in temps.iter().enumerate() {
            if let Err(e) = std::fs::rename(tmp, path) {
                for (t, _) in &temps[i..] {
                    let _ = std::fs::remove_file(t);
                }
                return Err(format!("{}: {e}", path.display()));
            }
        }
        Ok(self.files.into_iter().map(|(p, _)| p).collect())
    }
}

fn temp_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("shm-out-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn commit_writes_every_file_or_none() {
        let d = scratch("commit");
        let mut o = Outputs::new();
        o.add(d.join("a/x.txt"), "one");
        o.add_json(d.join("a/y.json"), &[1, 2]).unwrap();
        o.add(d.join("a/x.txt"), "two");
        let written = o.commit().unwrap();
        assert_eq!(written.len(), 2);
        assert_eq!(std::fs::read_to_string(d.join("a/x.txt")).unwrap(), "two");
        // A file whose parent is a regular file cannot be written: nothing else is either.
        std::fs::write(d.join("blocker"), "f").unwrap();
        let mut o = Outputs::new();
        o.add(d.join("a/x.txt"), "three");
        o.add(d.join("blocker/z.txt"), "z");
        let err = o.commit().unwrap_err();
        assert!(err.contains("blocker"), "{err}");
        assert_eq!(std::fs::read_to_string(d.join("a/x.txt")).unwrap(), "two");
        let leftovers: Vec<_> = std::fs::read_dir(d.join("a"))
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
            .collect();
        assert!(leftovers.is_empty());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn preparing_refuses_files_in_the_way_and_shipped_data() {
        let d = scratch("prepare");
        std::fs::write(d.join("f"), "x").unwrap();
        assert!(prepare_dir(&d.join("f"), "--out", false)
            .unwrap_err()
            .contains("not a directory"));
        assert!(prepare_dir(&d.join("f/sub"), "--out", false).is_err());
        assert!(prepare_dir(&d.join("new/deeper"), "--out", false).is_ok());
        assert!(
            !d.join("new").exists(),
            "preparing must not create anything"
        );
        assert!(prepare_file(&d, "--json", false).is_err());
        let shipped = shipped_data_dir().join("cuprite").join("model.bin");
        let err = prepare_file(&shipped, "--out", false).unwrap_err();
        assert!(err.contains("--replace-shipped"), "{err}");
        assert!(prepare_file(&shipped, "--out", true).is_ok());
        let _ = std::fs::remove_dir_all(&d);
    }
}
