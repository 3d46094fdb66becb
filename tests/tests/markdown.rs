//! The README and every page of `docs/` parse as the CommonMark a reader's renderer sees: every
//! fenced code block is closed by its own fence line, and every `## ` heading of the source is
//! a heading of the parse (not text swallowed by a code block). A fence that closes mid-line
//! (three backticks after text) does not close the block: everything after it would render as
//! code, which is what these checks catch.

#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)]

use pulldown_cmark::{CodeBlockKind, Event, HeadingLevel, Parser, Tag, TagEnd};
use std::path::{Path, PathBuf};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The Markdown files checked: the README and `docs/*.md`.
fn pages() -> Vec<PathBuf> {
    let mut v = vec![workspace().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(workspace().join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    v.extend(docs);
    v
}

/// What is wrong with `text` as CommonMark: unclosed fenced blocks (with the line they open
/// on) and `## ` lines of the source outside a code block that the parse does not make
/// headings.
fn problems(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let line_of = |offset: usize| text[..offset].matches('\n').count() + 1;
    let mut heading_lines = Vec::new();
    let mut code_ranges = Vec::new();
    for (event, range) in Parser::new(text).into_offset_iter() {
        match event {
            Event::Start(Tag::CodeBlock(kind)) => {
                code_ranges.push(range.clone());
                if let CodeBlockKind::Fenced(_) = kind {
                    let block = &text[range.clone()];
                    let opener = block.trim_start().chars().next().unwrap_or('`');
                    let last = block.trim_end().lines().last().unwrap_or("").trim();
                    let closed = block.trim_end().lines().count() > 1
                        && last.len() >= 3
                        && last.chars().all(|c| c == opener);
                    if !closed {
                        out.push(format!(
                            "line {}: a fenced code block that is never closed (it runs to the end of the page)",
                            line_of(range.start)
                        ));
                    }
                    // A fence line with an info string inside the block is the next block's
                    // opener: the block above it was not closed where it was meant to be.
                    let fence: String = block
                        .trim_start()
                        .chars()
                        .take_while(|&c| c == opener)
                        .collect();
                    for (k, l) in block.lines().enumerate().skip(1) {
                        let t = l.trim_start();
                        if t.starts_with(&fence)
                            && t.trim_start_matches(opener)
                                .trim()
                                .chars()
                                .next()
                                .is_some_and(char::is_alphanumeric)
                        {
                            out.push(format!(
                                "line {}: `{}` opens a code block inside the one from line {} (that one was not closed where it was meant to be)",
                                line_of(range.start) + k,
                                t,
                                line_of(range.start)
                            ));
                        }
                    }
                }
            }
            Event::Start(Tag::Heading {
                level: HeadingLevel::H2,
                ..
            }) => heading_lines.push(line_of(range.start)),
            Event::End(TagEnd::Heading(_)) => {}
            _ => {}
        }
    }
    let mut offset = 0;
    for (i, line) in text.split_inclusive('\n').enumerate() {
        let in_code = code_ranges.iter().any(|r| r.contains(&offset));
        if line.starts_with("## ") && !in_code && !heading_lines.contains(&(i + 1)) {
            out.push(format!(
                "line {}: `{}` is not a heading",
                i + 1,
                line.trim_end()
            ));
        } else if line.starts_with("## ") && in_code {
            out.push(format!(
                "line {}: the heading `{}` is inside a code block",
                i + 1,
                line.trim_end()
            ));
        }
        offset += line.len();
    }
    out
}

#[test]
fn every_page_closes_its_code_fences_and_keeps_its_headings() {
    let mut failures = Vec::new();
    for p in pages() {
        let text = std::fs::read_to_string(&p).unwrap();
        for m in problems(&text) {
            failures.push(format!("{}: {m}", p.display()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_fence_closed_mid_line_is_caught() {
    // The control: the README's own fault (a closing fence after text on its line).
    let good = "## A\n\n```bash\ncargo fw-arm\n```\n\n## B\n\ntext\n";
    assert!(problems(good).is_empty(), "{:?}", problems(good));
    let broken = "## A\n\n```bash\ncargo fw-arm   # runs it```\n\n## B\n\ntext\n";
    let p = problems(broken);
    assert!(
        p.iter().any(|m| m.contains("never closed")) && p.iter().any(|m| m.contains("## B")),
        "{p:?}"
    );
    // The same fault before a later block: the later block's closing fence closes the broken
    // one, so the page "balances", and the later opener is seen inside it.
    let later =
        "## A\n\n```bash\ncargo budget   # checks```\n\ntext\n\n```bash\ncargo fw-arm\n```\n";
    let p = problems(later);
    assert!(
        p.iter().any(|m| m.contains("opens a code block inside")),
        "{p:?}"
    );
}
