//! What the documentation says about the C interface is checked against the interface:
//!
//! * the sizes table of `docs/integration.md` (between `<!-- c-sizes: begin -->` and
//!   `<!-- c-sizes: end -->`): each agent's block size and alignment, checkpoint capacity, slot
//!   and scratch bytes on x86-64, as `shm_<agent>_block_size()` and the others return them;
//! * the C-interface table of `docs/hostile-inputs.md` (between `<!-- c-cases: begin -->` and
//!   `<!-- c-cases: end -->`): every row names tests (`` `file::function` ``) that exist in
//!   `ffi/tests/` (or `ffi/vent/tests/` as `vent/file::function`) as `#[test]` functions, and
//!   every `SHM_*` name it quotes is one the header declares.
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)] // test code: a failure is a panic

use std::path::{Path, PathBuf};

// The vent example's functions, exported as the vent crate exports them (the same
// configuration through the same generic block, so the same sizes).
shm_ffi::export_agent!(vent, shm_missions::configs::vent::Config, world);

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The table rows between `<!-- {marker}: begin -->` and `<!-- {marker}: end -->` of `doc`,
/// header and separator rows dropped, each as its cells.
fn table(doc: &str, marker: &str) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(repo().join(doc)).expect("the document");
    let begin = format!("<!-- {marker}: begin -->");
    let end = format!("<!-- {marker}: end -->");
    let start = text
        .find(&begin)
        .unwrap_or_else(|| panic!("{doc}: no {begin}"));
    let stop = text.find(&end).unwrap_or_else(|| panic!("{doc}: no {end}"));
    text[start + begin.len()..stop]
        .lines()
        .filter(|l| l.trim_start().starts_with('|'))
        .skip(2)
        .map(|l| {
            let l = l.trim().trim_start_matches('|').trim_end_matches('|');
            l.split('|').map(|c| c.trim().to_string()).collect()
        })
        .collect()
}

/// A figure as the documents write it: digits grouped by spaces ("86 656").
fn figure(cell: &str) -> usize {
    let digits: String = cell.chars().filter(|c| !c.is_whitespace()).collect();
    digits
        .parse()
        .unwrap_or_else(|_| panic!("{cell:?} is not a figure"))
}

/// `n` as the documents write it.
fn written(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push(' ');
        }
        out.push(c);
    }
    out
}

#[test]
fn the_sizes_docs_integration_quotes_are_what_the_interface_returns() {
    if !cfg!(target_arch = "x86_64") {
        eprintln!("the table quotes x86-64 figures: not checked on this target");
        return;
    }
    type Sizes = [usize; 5];
    let agents: [(&str, Sizes); 3] = [
        (
            "ext78",
            [
                shm_ffi::ext78::block_size(),
                shm_ffi::ext78::block_align(),
                shm_ffi::ext78::checkpoint_capacity(),
                shm_ffi::ext78::slot_bytes(),
                shm_ffi::ext78::scratch_bytes(),
            ],
        ),
        (
            "cuprite",
            [
                shm_ffi::cuprite::block_size(),
                shm_ffi::cuprite::block_align(),
                shm_ffi::cuprite::checkpoint_capacity(),
                shm_ffi::cuprite::slot_bytes(),
                shm_ffi::cuprite::scratch_bytes(),
            ],
        ),
        (
            "vent",
            [
                vent::block_size(),
                vent::block_align(),
                vent::checkpoint_capacity(),
                vent::slot_bytes(),
                vent::scratch_bytes(),
            ],
        ),
    ];
    let rows = table("docs/integration.md", "c-sizes");
    let want: Vec<String> = agents
        .iter()
        .map(|(name, s)| {
            let cells: Vec<String> = s.iter().map(|&n| written(n)).collect();
            format!("| `{name}` | {} |", cells.join(" | "))
        })
        .collect();
    assert_eq!(
        rows.len(),
        agents.len(),
        "docs/integration.md, c-sizes: one row per agent:\n{}",
        want.join("\n")
    );
    for (row, (name, sizes)) in rows.iter().zip(&agents) {
        assert_eq!(row[0], format!("`{name}`"), "row order");
        let quoted: Vec<usize> = row[1..].iter().map(|c| figure(c)).collect();
        assert_eq!(
            quoted,
            sizes,
            "docs/integration.md, c-sizes: the {name} row is stale; the rows read\n{}",
            want.join("\n")
        );
    }
}

/// Whether `ffi/<path>` holds a `#[test]` function `name`.
fn has_test(path: &Path, name: &str) -> bool {
    let Ok(text) = std::fs::read_to_string(path) else {
        return false;
    };
    let sig = format!("fn {name}(");
    let lines: Vec<&str> = text.lines().collect();
    lines.iter().enumerate().any(|(i, l)| {
        l.trim_start().starts_with(&sig)
            && lines[..i]
                .iter()
                .rev()
                .take_while(|p| p.trim_start().starts_with("#["))
                .any(|p| p.trim() == "#[test]")
    })
}

#[test]
fn every_c_row_of_docs_hostile_inputs_names_a_test_that_exists() {
    let rows = table("docs/hostile-inputs.md", "c-cases");
    assert!(
        rows.len() >= 10,
        "the C-interface table has {} rows",
        rows.len()
    );
    let ffi = Path::new(env!("CARGO_MANIFEST_DIR"));
    let header = std::fs::read_to_string(ffi.join("include/shm_ffi.h")).expect("the header");
    let mut named = 0;
    for row in &rows {
        let tests = row.last().expect("a test column");
        let mut in_row = 0;
        for t in tests.split('`').skip(1).step_by(2) {
            let (file, name) = t
                .split_once("::")
                .unwrap_or_else(|| panic!("{t:?}: not file::function"));
            let path = match file.strip_prefix("vent/") {
                Some(f) => ffi.join("vent/tests").join(format!("{f}.rs")),
                None => ffi.join("tests").join(format!("{file}.rs")),
            };
            assert!(
                has_test(&path, name),
                "docs/hostile-inputs.md names {t}: no #[test] fn {name} in {}",
                path.display()
            );
            in_row += 1;
        }
        assert!(in_row > 0, "a row without a test: {row:?}");
        named += in_row;
        // Every SHM_ name the row quotes is the header's.
        for cell in &row[..row.len() - 1] {
            for word in cell.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
                if word.starts_with("SHM_") && !word.ends_with('_') {
                    assert!(
                        header.contains(word),
                        "docs/hostile-inputs.md quotes {word}, which shm_ffi.h does not declare"
                    );
                }
            }
        }
    }
    eprintln!("{} C-interface rows, {named} tests named", rows.len());
}
