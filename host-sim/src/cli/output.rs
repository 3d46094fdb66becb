//! Where the commands write, and how.
//!
//! One rule for every command:
//! * **Where.** A relative path is relative to the current directory (the default of each
//!   command is a `latest/` folder under `results/`, ignored by git, so that a run never
//!   replaces a committed result unless it is told to), an absolute path is taken as given.
//! * **Checked first.** [`prepare_dir`] and [`prepare_file`] run before any work: the nearest
//!   existing ancestor must be a writable directory (a probe file is created and removed in
//!   it), nothing on the way may be a regular file, no name may be longer than the file
//!   system allows (a component of [`NAME_MAX`] bytes, a path of [`PATH_MAX`] less room for
//!   the longest name written inside), a file's name must end in its format's extension, and
//!   a path inside the shipped data directory (`data/` of the workspace) is refused unless the
//!   caller passes `replace_shipped` (only `train --replace-shipped` does). Nothing is created
//!   yet, so a refused or failed run leaves no empty folder behind.
//! * **By kind of target** ([`Target`]): a new path or an existing regular file is replaced
//!   all at once (see below); a symbolic link is followed and its target written by the same
//!   rules (the link stays a link); a named pipe (FIFO) or a character device (`/dev/null`,
//!   a terminal) is written through, in place, never replaced; a directory, a block device, a
//!   socket or a dangling link is refused before any work.
//! * **All or nothing.** A command stages its files in an [`Outputs`] and writes them at the end
//!   with [`Outputs::commit`]: every regular file goes to a temporary sibling first, the
//!   write-through targets are written next, and only when all of them are written are the
//!   temporaries renamed into place. A failure removes the temporaries, so a reader never sees
//!   a half-written regular file or a set of outputs from two different runs. (What a pipe or
//!   a device has been sent cannot be taken back.)
//! * **Named.** Every I/O error names its path.

use std::io::Write as _;
use std::os::unix::fs::FileTypeExt as _;
use std::path::{Path, PathBuf};

/// The longest file name (one path component, in bytes) the file systems we run on accept.
pub const NAME_MAX: usize = 255;
/// The longest path (in bytes) the kernel accepts.
pub const PATH_MAX: usize = 4095;
/// Bytes a temporary sibling adds to a name (`.` before, `.tmp-` and a process id after).
pub const TEMP_EXTRA: usize = 16;
/// Room kept below [`PATH_MAX`] for the longest name a command writes inside an output
/// directory (`raw-shard-1000000-of-1000000.json` and its temporary sibling's suffix).
pub const ROOM_INSIDE: usize = 80;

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

/// Every component of `abs` at most [`NAME_MAX`] less [`TEMP_EXTRA`] bytes, and the whole at most [`PATH_MAX`]
/// less `room`.
fn check_length(abs: &Path, shown: &Path, flag: &str, room: usize) -> Result<(), String> {
    if let Some(c) = abs
        .components()
        .map(|c| c.as_os_str().len())
        .find(|&n| n > NAME_MAX - TEMP_EXTRA)
    {
        return Err(format!(
            "{flag} {}: a name of {c} bytes; the limit is {} ({NAME_MAX} less {TEMP_EXTRA} for a temporary sibling's name)",
            shorten(shown),
            NAME_MAX - TEMP_EXTRA
        ));
    }
    let n = abs.as_os_str().len();
    if n + room > PATH_MAX {
        return Err(format!(
            "{flag} {}: the path is {n} bytes; with the {room} bytes kept for the names written in it, the limit is {} bytes",
            shorten(shown),
            PATH_MAX - room
        ));
    }
    Ok(())
}

/// A path as shown in a message: at most 120 characters, the middle elided.
fn shorten(p: &Path) -> String {
    let s = p.display().to_string();
    let chars: Vec<char> = s.chars().collect();
    if chars.len() <= 120 {
        return s;
    }
    let head: String = chars[..60].iter().collect();
    let tail: String = chars[chars.len() - 50..].iter().collect();
    format!("{head}…{tail}")
}

/// How an output file is written, decided from what its path is now.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    /// Nothing there, or a regular file: written to a temporary sibling of this path (a
    /// symbolic link's target, when the path given was a link) and renamed over it.
    Replace(PathBuf),
    /// A named pipe or a character device (at this path, a link's target when the path given
    /// was a link): opened for writing and written in place.
    WriteThrough(PathBuf),
}

/// What `path` is, with symbolic links followed; a message naming `flag` for the kinds that
/// are refused (a directory, a block device, a socket, a dangling link).
pub fn target_of(path: &Path, flag: &str) -> Result<Target, String> {
    let shown = path.display();
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Ok(Target::Replace(path.to_path_buf()))
        }
        Err(e) => return Err(format!("{flag} {shown}: {e}")),
    };
    let (resolved, kind) = if meta.file_type().is_symlink() {
        let resolved = std::fs::canonicalize(path).map_err(|_| {
            let to = std::fs::read_link(path).map_or_else(|_| "?".into(), |t| t.display().to_string());
            format!("{flag} {shown}: a symbolic link to {to}, which does not exist (refused: a dangling link is not followed)")
        })?;
        let m = std::fs::metadata(&resolved).map_err(|e| format!("{flag} {shown}: {e}"))?;
        (resolved, m.file_type())
    } else {
        (path.to_path_buf(), meta.file_type())
    };
    let what = if kind.is_dir() {
        "a directory"
    } else if kind.is_block_device() {
        "a block device"
    } else if kind.is_socket() {
        "a socket"
    } else if kind.is_fifo() || kind.is_char_device() {
        return Ok(Target::WriteThrough(resolved));
    } else if kind.is_file() {
        return Ok(Target::Replace(resolved));
    } else {
        "of an unknown kind"
    };
    Err(format!(
        "{flag} {shown}: is {what}; an output file may be a new path, a regular file, a link to one, a named pipe or a character device"
    ))
}

/// Checks that the directory `dir` (given by `flag`) can be created and written, before any
/// work. Returns it as given (relative paths stay relative to the current directory).
pub fn prepare_dir(dir: &Path, flag: &str, replace_shipped: bool) -> Result<PathBuf, String> {
    let abs = absolute(dir)?;
    check_length(&abs, dir, flag, ROOM_INSIDE)?;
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

/// Checks that the file `file` (given by `flag`) can be written, before any work: its kind as
/// by [`target_of`]; for a file to be replaced, its parent as by [`prepare_dir`] and its name
/// ending in `.{ext}` (so that `--out` never replaces a file of another format).
pub fn prepare_file(
    file: &Path,
    flag: &str,
    replace_shipped: bool,
    ext: &str,
) -> Result<PathBuf, String> {
    let abs = absolute(file)?;
    check_length(&abs, file, flag, 24)?;
    if file.file_name().is_none() {
        return Err(format!("{flag} {}: names no file", file.display()));
    }
    let real = match target_of(file, flag)? {
        Target::WriteThrough(_) => return Ok(file.to_path_buf()),
        Target::Replace(p) => absolute(&p)?,
    };
    if real.extension().and_then(|e| e.to_str()) != Some(ext) {
        return Err(format!(
            "{flag} {}: the name must end in .{ext} (this output is {}); refused so that a file of another kind is never replaced",
            file.display(),
            ext.to_uppercase()
        ));
    }
    let parent = real.parent().unwrap_or(Path::new("/"));
    check_writable(parent, file, flag)?;
    if !replace_shipped && inside_shipped_data(&real) {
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

    /// Writes every staged file by the kind of its target ([`target_of`], decided for all of
    /// them before anything is written): regular files to temporary siblings, then the
    /// write-through targets, then renames the temporaries into place. On any error the
    /// temporaries are removed and no regular file has been replaced.
    pub fn commit(self) -> Result<Vec<PathBuf>, String> {
        let mut targets = Vec::with_capacity(self.files.len());
        for (path, _) in &self.files {
            targets.push(target_of(path, "output")?);
        }
        let mut temps: Vec<(PathBuf, &Path)> = Vec::with_capacity(self.files.len());
        let result = (|| {
            for ((_, bytes), t) in self.files.iter().zip(&targets) {
                let Target::Replace(real) = t else { continue };
                if let Some(dir) = real.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
                }
                let tmp = temp_sibling(real);
                let mut f =
                    std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
                temps.push((tmp.clone(), real));
                f.write_all(bytes)
                    .and_then(|()| f.sync_all())
                    .map_err(|e| format!("{}: {e}", tmp.display()))?;
            }
            for ((path, bytes), t) in self.files.iter().zip(&targets) {
                let Target::WriteThrough(real) = t else {
                    continue;
                };
                std::fs::OpenOptions::new()
                    .write(true)
                    .open(real)
                    .and_then(|mut f| f.write_all(bytes).and_then(|()| f.flush()))
                    .map_err(|e| format!("{}: {e}", path.display()))?;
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
        assert!(prepare_file(&d, "--json", false, "json").is_err());
        let shipped = shipped_data_dir().join("cuprite").join("model.bin");
        let err = prepare_file(&shipped, "--out", false, "bin").unwrap_err();
        assert!(err.contains("--replace-shipped"), "{err}");
        assert!(prepare_file(&shipped, "--out", true, "bin").is_ok());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_file_of_another_format_is_never_replaced() {
        let d = scratch("ext");
        std::fs::write(d.join("table.json"), "{}").unwrap();
        let err = prepare_file(&d.join("table.json"), "--out", false, "svg").unwrap_err();
        assert!(err.contains("must end in .svg"), "{err}");
        assert!(prepare_file(&d.join("new.svg"), "--out", false, "svg").is_ok());
        // A link named .svg to a JSON file is judged by its target.
        std::os::unix::fs::symlink(d.join("table.json"), d.join("link.svg")).unwrap();
        let err = prepare_file(&d.join("link.svg"), "--out", false, "svg").unwrap_err();
        assert!(err.contains("must end in .svg"), "{err}");
        assert_eq!(std::fs::read_to_string(d.join("table.json")).unwrap(), "{}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_symbolic_link_is_followed_and_stays_a_link() {
        let d = scratch("link");
        std::fs::create_dir_all(d.join("real")).unwrap();
        std::fs::write(d.join("real/x.json"), "old").unwrap();
        std::os::unix::fs::symlink(d.join("real/x.json"), d.join("x.json")).unwrap();
        assert!(prepare_file(&d.join("x.json"), "--json", false, "json").is_ok());
        let mut o = Outputs::new();
        o.add(d.join("x.json"), "new");
        o.commit().unwrap();
        let meta = std::fs::symlink_metadata(d.join("x.json")).unwrap();
        assert!(meta.file_type().is_symlink(), "the link was replaced");
        assert_eq!(
            std::fs::read_to_string(d.join("real/x.json")).unwrap(),
            "new"
        );
        // A dangling link is refused, before and at the commit, and nothing is created.
        std::os::unix::fs::symlink(d.join("nowhere/y.json"), d.join("y.json")).unwrap();
        let err = prepare_file(&d.join("y.json"), "--json", false, "json").unwrap_err();
        assert!(err.contains("does not exist"), "{err}");
        let mut o = Outputs::new();
        o.add(d.join("real/z.json"), "z");
        o.add(d.join("y.json"), "y");
        assert!(o.commit().is_err());
        assert!(!d.join("real/z.json").exists() && !d.join("nowhere").exists());
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_named_pipe_is_written_through_not_replaced() {
        let d = scratch("fifo");
        let fifo = d.join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("skipped: no mkfifo");
            return;
        }
        assert_eq!(
            target_of(&fifo, "--out").unwrap(),
            Target::WriteThrough(fifo.clone())
        );
        // No extension is asked of a pipe.
        assert!(prepare_file(&fifo, "--out", false, "svg").is_ok());
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        let mut o = Outputs::new();
        o.add(&fifo, "through the pipe");
        o.add(d.join("beside.txt"), "beside");
        o.commit().unwrap();
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
        assert_eq!(
            std::fs::read_to_string(d.join("beside.txt")).unwrap(),
            "beside"
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_socket_or_a_directory_is_refused_as_an_output_file() {
        let d = scratch("socket");
        let sock = d.join("s.json");
        let _listener = std::os::unix::net::UnixListener::bind(&sock).unwrap();
        let err = prepare_file(&sock, "--json", false, "json").unwrap_err();
        assert!(err.contains("is a socket"), "{err}");
        let mut o = Outputs::new();
        o.add(d.join("first.txt"), "1");
        o.add(&sock, "2");
        assert!(o.commit().unwrap_err().contains("is a socket"));
        assert!(
            !d.join("first.txt").exists(),
            "nothing is written when one target is refused"
        );
        std::fs::create_dir_all(d.join("dir.json")).unwrap();
        assert!(prepare_file(&d.join("dir.json"), "--json", false, "json")
            .unwrap_err()
            .contains("is a directory"));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn names_too_long_for_the_file_system_are_refused_before_any_work() {
        let d = scratch("long");
        let long = "n".repeat(NAME_MAX - TEMP_EXTRA + 1);
        let err = prepare_dir(&d.join(&long), "--out", false).unwrap_err();
        assert!(err.contains("the limit is 239"), "{err}");
        assert!(prepare_dir(&d.join(&long[1..]), "--out", false).is_ok());
        let err = prepare_file(
            &d.join(format!("{}.svg", &long[4..])),
            "--out",
            false,
            "svg",
        )
        .unwrap_err();
        assert!(err.contains("a name of"), "{err}");
        let deep: PathBuf = (0..20).map(|_| "d".repeat(200)).collect();
        let err = prepare_dir(&d.join(deep), "--out", false).unwrap_err();
        assert!(err.contains("the path is"), "{err}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
