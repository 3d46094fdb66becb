//! Every name each C header declares compiles in C: the test reads `include/shm_ffi.h` and
//! `vent/include/shm_ffi_vent.h`, extracts every `#define` macro, every typedef, struct and
//! enum name, every enumerator and every function declaration, generates one C translation
//! unit that uses each of them (evaluates each object-like macro, takes `sizeof` of each type,
//! assigns each enumerator to a variable of its enum type, takes the address of each function)
//! and compiles it with the system C compiler (`$CC`, default `cc`):
//! `cc -std=c99 -Wall -Wextra -Werror -pedantic -c`.
//!
//! A macro the header defines to something C does not know (the Rust table `ALL_STATUSES`,
//! whose items are Rust paths, once reached the header that way) then fails to compile; the
//! second test proves it does, on a copy of the header with such a macro added. Every `shm_`
//! and `SHM_` name of the header must be one the extraction found, so a declaration it cannot
//! read fails the test rather than going unchecked. Without a C compiler the tests say so and
//! pass (CI has one).
#![allow(clippy::expect_used, clippy::unwrap_used, clippy::panic)] // test code: a failure is a panic

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

/// What a header declares.
#[derive(Debug, Default)]
struct Declared {
    /// Object-like macros with a value (name, value).
    macros: Vec<(String, String)>,
    /// Macros defined to nothing (the include guard).
    empty_macros: Vec<String>,
    /// Function-like macros (none today: each would need a use written for it).
    function_macros: Vec<String>,
    /// Typedef names.
    typedefs: Vec<String>,
    /// `struct` tags.
    structs: Vec<String>,
    /// `enum` tags with their enumerators.
    enums: Vec<(String, Vec<String>)>,
    /// Functions.
    functions: Vec<String>,
}

impl Declared {
    fn names(&self) -> BTreeSet<String> {
        let mut all = BTreeSet::new();
        all.extend(self.macros.iter().map(|(n, _)| n.clone()));
        all.extend(self.empty_macros.iter().cloned());
        all.extend(self.function_macros.iter().cloned());
        all.extend(self.typedefs.iter().cloned());
        all.extend(self.structs.iter().cloned());
        for (tag, values) in &self.enums {
            all.insert(tag.clone());
            all.extend(values.iter().cloned());
        }
        all.extend(self.functions.iter().cloned());
        all
    }
}

/// The header without its comments (`//` to the end of the line, `/* */`).
fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while !rest.is_empty() {
        let line = rest.find("//");
        let block = rest.find("/*");
        match (line, block) {
            (Some(l), b) if b.is_none_or(|b| l < b) => {
                out.push_str(&rest[..l]);
                rest = rest[l..].find('\n').map_or("", |e| &rest[l + e..]);
            }
            (_, Some(b)) => {
                out.push_str(&rest[..b]);
                let end = rest[b + 2..]
                    .find("*/")
                    .expect("an unterminated /* comment");
                out.push(' ');
                rest = &rest[b + 2 + end + 2..];
            }
            _ => {
                out.push_str(rest);
                rest = "";
            }
        }
    }
    out
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The identifiers of `s`, in order.
fn identifiers(s: &str) -> Vec<&str> {
    s.split(|c: char| !is_ident_char(c))
        .filter(|w| w.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_'))
        .collect()
}

/// The last identifier of `s`.
fn last_ident(s: &str) -> String {
    identifiers(s)
        .last()
        .unwrap_or_else(|| panic!("no identifier in {s:?}"))
        .to_string()
}

/// Extracts what `text` (a cbindgen header) declares.
fn parse(text: &str) -> Declared {
    let text = strip_comments(text);
    let mut d = Declared::default();
    // Directives: the macros; C++-only sections (`#ifdef __cplusplus` .. `#endif`) dropped.
    let mut code = String::new();
    let mut cplusplus = 0usize;
    for line in text.lines() {
        let t = line.trim();
        if let Some(dir) = t.strip_prefix('#') {
            let dir = dir.trim_start();
            if cplusplus > 0 {
                if dir.starts_with("if") {
                    cplusplus += 1;
                } else if dir.starts_with("endif") {
                    cplusplus -= 1;
                }
                continue;
            }
            if dir.starts_with("ifdef __cplusplus") || dir.starts_with("if defined(__cplusplus)") {
                cplusplus = 1;
            } else if let Some(def) = dir.strip_prefix("define") {
                let def = def.trim_start();
                let name: String = def.chars().take_while(|&c| is_ident_char(c)).collect();
                let after = &def[name.len()..];
                if after.starts_with('(') {
                    d.function_macros.push(name);
                } else if after.trim().is_empty() {
                    d.empty_macros.push(name);
                } else {
                    d.macros.push((name, after.trim().to_string()));
                }
            }
            continue;
        }
        if cplusplus == 0 {
            code.push_str(line);
            code.push('\n');
        }
    }
    // Declarations: the top-level statements (`;` outside braces).
    let mut depth = 0usize;
    let mut stmt = String::new();
    for c in code.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth = depth.checked_sub(1).expect("unbalanced braces"),
            _ => {}
        }
        if c == ';' && depth == 0 {
            declaration(
                stmt.split_whitespace().collect::<Vec<_>>().join(" "),
                &mut d,
            );
            stmt.clear();
        } else {
            stmt.push(c);
        }
    }
    assert!(
        stmt.trim().is_empty(),
        "text after the last declaration: {stmt:?}"
    );
    d
}

/// Records one top-level declaration (whitespace collapsed, without its `;`).
fn declaration(s: String, d: &mut Declared) {
    let (typedef, rest) = match s.strip_prefix("typedef ") {
        Some(r) => (true, r),
        None => (false, s.as_str()),
    };
    let aggregate = ["enum ", "struct ", "union "]
        .into_iter()
        .find(|k| rest.starts_with(k));
    if let (Some(kind), Some(open)) = (aggregate, rest.find('{')) {
        let tag = rest[kind.len()..open].trim().to_string();
        let close = rest.rfind('}').expect("a closing brace");
        if kind == "enum " {
            let values = rest[open + 1..close]
                .split(',')
                .map(str::trim)
                .filter(|v| !v.is_empty())
                .map(|v| v.split('=').next().unwrap().trim().to_string())
                .collect();
            d.enums.push((tag, values));
        } else {
            assert_eq!(kind, "struct ", "a union: extend the test");
            d.structs.push(tag);
        }
        if typedef {
            d.typedefs.push(last_ident(&rest[close + 1..]));
        }
        return;
    }
    if typedef {
        // A function-pointer typedef names itself as `(*name)`; any other, last.
        let name = match rest.find("(*") {
            Some(at) => last_ident(&rest[..at + 2 + rest[at + 2..].find(')').unwrap()]),
            None => last_ident(rest),
        };
        d.typedefs.push(name);
        return;
    }
    let open = s
        .find('(')
        .unwrap_or_else(|| panic!("a declaration that is no function: {s:?}; extend the test"));
    d.functions.push(last_ident(&s[..open]));
}

/// One translation unit that includes `header` and uses every name it declares.
fn translation_unit(header: &str, d: &Declared) -> String {
    assert!(
        d.function_macros.is_empty(),
        "function-like macros {:?}: write a use for each in this test",
        d.function_macros
    );
    let mut c = String::new();
    writeln!(
        c,
        "/* Generated by ffi/tests/header_use.rs: every name of {header}. */"
    )
    .unwrap();
    writeln!(c, "#include \"{header}\"").unwrap();
    for m in &d.empty_macros {
        writeln!(c, "#ifndef {m}\n#error \"{m} is not defined\"\n#endif").unwrap();
    }
    writeln!(c, "void shm_header_use(void);").unwrap();
    writeln!(c, "void shm_header_use(void) {{").unwrap();
    for (m, _) in &d.macros {
        writeln!(c, "    (void)({m});").unwrap();
    }
    for t in &d.typedefs {
        writeln!(c, "    (void)sizeof({t});").unwrap();
    }
    for s in &d.structs {
        writeln!(c, "    (void)sizeof(struct {s});").unwrap();
    }
    for (i, (tag, values)) in d.enums.iter().enumerate() {
        writeln!(c, "    {{\n        enum {tag} e{i};").unwrap();
        writeln!(c, "        (void)sizeof(enum {tag});").unwrap();
        for v in values {
            writeln!(c, "        e{i} = {v};\n        (void)e{i};").unwrap();
        }
        writeln!(c, "    }}").unwrap();
    }
    for f in &d.functions {
        writeln!(c, "    (void)&{f};").unwrap();
    }
    writeln!(c, "}}").unwrap();
    c
}

/// The C compiler, or `None` (with a message) if there is none.
fn compiler() -> Option<String> {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    match Command::new(&cc).arg("--version").output() {
        Ok(o) if o.status.success() => Some(cc),
        _ => {
            eprintln!("no C compiler `{cc}` found: the header check is skipped (CI has one)");
            None
        }
    }
}

/// Compiles the use of every name of the header at `include/name`; the compiler's status and
/// its messages.
fn compile(cc: &str, include: &Path, name: &str, tag: &str) -> (bool, String, Declared) {
    let text = std::fs::read_to_string(include.join(name)).expect("the header");
    let d = parse(&text);
    let dir = std::env::temp_dir().join(format!("shm-header-use-{}-{tag}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let source = dir.join("use.c");
    std::fs::write(&source, translation_unit(name, &d)).expect("write the C file");
    let out = Command::new(cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c"])
        .arg("-I")
        .arg(include)
        .arg(&source)
        .arg("-o")
        .arg(dir.join("use.o"))
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cc}: {e}"));
    let _ = std::fs::remove_dir_all(&dir);
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
        d,
    )
}

fn headers() -> [(PathBuf, &'static str); 2] {
    let ffi = Path::new(env!("CARGO_MANIFEST_DIR"));
    [
        (ffi.join("include"), "shm_ffi.h"),
        (ffi.join("vent/include"), "shm_ffi_vent.h"),
    ]
}

#[test]
#[cfg_attr(miri, ignore = "runs a C compiler")]
fn every_macro_type_enumerator_and_function_of_each_header_compiles_in_c() {
    let Some(cc) = compiler() else { return };
    for (include, name) in headers() {
        let (ok, messages, d) = compile(&cc, &include, name, "committed");
        assert!(
            ok,
            "{name}: the use of its names does not compile:\n{messages}"
        );
        // Every shm_/SHM_ name of the header is one of those the uses cover, and the
        // extraction found what the header is known to hold.
        let names = d.names();
        let text = std::fs::read_to_string(include.join(name)).expect("the header");
        for id in identifiers(&strip_comments(&text)) {
            if id.starts_with("shm_") || id.starts_with("SHM_") {
                assert!(names.contains(id), "{name}: {id} was not extracted");
            }
        }
        for known in [
            "SHM_MAX_RESUMES",
            "SHM_WRITE_UNIT",
            "SHM_CHECKPOINT_HEADER_BYTES",
            "shm_status",
            "SHM_STATUS_CHECKPOINT_OTHER_CONFIGURATION",
            "SHM_OBSERVATION_ERROR_WRONG_LENGTH",
            "shm_decision",
            "shm_storage",
            "shm_execute_fn",
            "shm_on_event_fn",
            "shm_status_message",
            "shm_episode_seeds",
        ] {
            assert!(names.contains(known), "{name}: {known} not extracted");
        }
        let agent = if name == "shm_ffi.h" { "ext78" } else { "vent" };
        for f in [
            "init",
            "observe",
            "last_observation_error",
            "mission_resume",
        ] {
            let f = format!("shm_{agent}_{f}");
            assert!(d.functions.contains(&f), "{name}: {f} not extracted");
        }
        let statuses = d
            .enums
            .iter()
            .find(|(t, _)| t == "shm_status")
            .map(|(_, v)| v.len());
        assert_eq!(
            statuses,
            Some(shm_ffi::status::ALL_STATUSES.len()),
            "{name}"
        );
        eprintln!(
            "{name}: {} macros, {} typedefs, {} structs, {} enums ({} enumerators), {} functions compile",
            d.macros.len() + d.empty_macros.len(),
            d.typedefs.len(),
            d.structs.len(),
            d.enums.len(),
            d.enums.iter().map(|(_, v)| v.len()).sum::<usize>(),
            d.functions.len()
        );
    }
}

#[test]
#[cfg_attr(miri, ignore = "runs a C compiler")]
fn a_macro_naming_what_c_does_not_declare_fails_the_check() {
    let Some(cc) = compiler() else { return };
    let (include, name) = &headers()[0];
    let text = std::fs::read_to_string(include.join(name)).expect("the header");
    let dir = std::env::temp_dir().join(format!("shm-header-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a scratch directory");
    let guard = "#define SHM_FFI_H\n";
    for (what, bad) in [
        (
            "an undeclared identifier",
            "#define SHM_BAD_MACRO SHM_NOT_DECLARED_ANYWHERE\n",
        ),
        (
            "Rust paths",
            "#define ALL_STATUSES [ShmStatus::Ok, ShmStatus::NullPointer]\n",
        ),
    ] {
        assert!(text.contains(guard));
        let copy = text.replacen(guard, &format!("{guard}{bad}"), 1);
        std::fs::write(dir.join(name), copy).expect("write the copy");
        let (ok, messages, d) = compile(&cc, &dir, name, "bad");
        assert!(
            d.macros.iter().any(|(_, v)| bad.contains(v.as_str())),
            "{what}"
        );
        assert!(!ok, "a macro of {what} compiled");
        assert!(messages.contains("error"), "{what}: {messages}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
