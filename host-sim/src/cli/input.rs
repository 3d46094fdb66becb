//! Reading the files a command is given, with a size cap per format.
//!
//! A path given as an input may name anything: a device that never ends (`/dev/zero`), a
//! named pipe, a file of gigabytes. So every input is read through [`read_capped`]: it must be
//! a regular file (links followed) no larger than the cap of its format, checked before a byte
//! is read, and the read itself stops at the cap, in case the file grows meanwhile. Text
//! inputs ([`read_text`]) must be UTF-8 without a byte-order mark, refused with a message that
//! says so rather than the parser's "expected value at line 1 column 1".

use std::io::Read as _;
use std::path::Path;

/// A model blob (`--model`): the shipped Cuprite blob is 9 357 bytes; 1 MiB is over a
/// hundred times that.
pub const MODEL_CAP: u64 = 1 << 20;
/// A maps file (`--instances`): a map is under 200 bytes of JSON, so 16 MiB holds far more
/// maps than any run could use.
pub const MAPS_CAP: u64 = 16 << 20;
/// A raw result file (JSON, shard files): Table I's ablation raw file is 5.2 MB.
pub const RAW_CAP: u64 = 1 << 30;
/// A spectral-library CSV (`--data`): the shipped subset is 0.5 MB.
pub const DATA_CAP: u64 = 64 << 20;

/// The bytes of `path`, refused (the message starts with the path) unless it is a regular
/// file of at most `cap` bytes.
pub fn read_capped(path: &Path, cap: u64) -> Result<Vec<u8>, String> {
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| format!("{shown}: {e}"))?;
    if !meta.is_file() {
        return Err(format!(
            "{shown}: not a regular file (an input is read from a file, never a device, pipe or directory)"
        ));
    }
    if meta.len() > cap {
        return Err(format!(
            "{shown}: {} bytes; the limit for this input is {cap} bytes",
            meta.len()
        ));
    }
    let f = std::fs::File::open(path).map_err(|e| format!("{shown}: {e}"))?;
    let mut bytes = Vec::new();
    f.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("{shown}: {e}"))?;
    if bytes.len() as u64 > cap {
        return Err(format!(
            "{shown}: grew past the limit of {cap} bytes while it was read"
        ));
    }
    Ok(bytes)
}

/// The text of `path`, by [`read_capped`], that must be UTF-8 and start without a
/// byte-order mark.
pub fn read_text(path: &Path, cap: u64) -> Result<String, String> {
    let bytes = read_capped(path, cap)?;
    if bytes.starts_with(&[0xEF, 0xBB, 0xBF]) {
        return Err(format!(
            "{}: starts with a UTF-8 byte-order mark (EF BB BF); save it without one",
            path.display()
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        format!(
            "{}: not UTF-8 text (invalid byte at offset {})",
            path.display(),
            e.utf8_error().valid_up_to()
        )
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("shm-in-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn inputs_are_regular_files_under_their_cap() {
        let d = scratch("cap");
        std::fs::write(d.join("small"), b"12345").unwrap();
        assert_eq!(read_capped(&d.join("small"), 5).unwrap(), b"12345");
        let e = read_capped(&d.join("small"), 4).unwrap_err();
        assert!(
            e.contains("5 bytes; the limit for this input is 4 bytes"),
            "{e}"
        );
        let e = read_capped(&d, 100).unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
        let made = std::process::Command::new("mkfifo")
            .arg(d.join("pipe"))
            .status();
        if made.is_ok_and(|s| s.success()) {
            // Refused before it is opened, so no writer is needed.
            assert!(read_capped(&d.join("pipe"), 100)
                .unwrap_err()
                .contains("not a regular file"));
        }
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_byte_order_mark_or_bytes_that_are_not_utf8_are_named() {
        let d = scratch("bom");
        std::fs::write(d.join("bom.json"), b"\xEF\xBB\xBF[]").unwrap();
        let e = read_text(&d.join("bom.json"), 100).unwrap_err();
        assert!(e.contains("byte-order mark"), "{e}");
        std::fs::write(d.join("latin1.json"), b"[\"caf\xE9\"]").unwrap();
        let e = read_text(&d.join("latin1.json"), 100).unwrap_err();
        assert!(e.contains("invalid byte at offset 5"), "{e}");
        std::fs::write(d.join("ok.json"), "[\"café\"]").unwrap();
        assert_eq!(read_text(&d.join("ok.json"), 100).unwrap(), "[\"café\"]");
        let _ = std::fs::remove_dir_all(&d);
    }
}
