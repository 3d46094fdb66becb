//! Reading a campaign firmware's output: the memory map, the injection, and the steps with
//! their instruction counts split from what must match the undisturbed run.

/// A region of the firmware's RAM a fault may hit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Region {
    /// Its name (`belief`, `tree`, `rng`, `control`, `scenario`, `checkpoint`, `stack`).
    pub name: String,
    /// First byte.
    pub addr: u32,
    /// Bytes.
    pub len: u32,
}

/// The value of `key=` in a line of `key=value` fields.
pub fn field<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    line.split_whitespace()
        .find_map(|tok| tok.strip_prefix(key)?.strip_prefix('='))
}

fn addr_len(v: &str) -> Option<(u32, u32)> {
    let (a, l) = v.split_once('+')?;
    Some((a.parse().ok()?, l.parse().ok()?))
}

/// The regions of the `LAYOUT` line: the belief, tree and generator as printed, the rest of the
/// agent (configuration, budget, seals, step count) as `control`, the scenario, the recovery
/// checkpoint buffer, and the stack's used part (`stack_used` bytes below its top).
pub fn regions(output: &str, stack_used: u32) -> Option<Vec<Region>> {
    let line = output.lines().find(|l| l.starts_with("LAYOUT "))?;
    let get = |k: &str| addr_len(field(line, k)?);
    let agent = get("agent")?;
    let parts = [get("belief")?, get("tree")?, get("rng")?];
    let mut out = vec![];
    for (name, (a, l)) in ["belief", "tree", "rng"].iter().zip(parts) {
        out.push(Region {
            name: (*name).into(),
            addr: a,
            len: l,
        });
    }
    // The agent's bytes outside the three parts, as (start, end) gaps.
    let mut spans: Vec<(u32, u32)> = parts.iter().map(|&(a, l)| (a, a + l)).collect();
    spans.sort_unstable();
    let mut gaps = vec![];
    let mut at = agent.0;
    for (s, e) in spans {
        if s > at {
            gaps.push((at, s));
        }
        at = at.max(e);
    }
    if agent.0 + agent.1 > at {
        gaps.push((at, agent.0 + agent.1));
    }
    // One `control` region per gap (usually one or two).
    for (s, e) in gaps {
        out.push(Region {
            name: "control".into(),
            addr: s,
            len: e - s,
        });
    }
    for name in ["scenario", "checkpoint"] {
        let (a, l) = get(name)?;
        out.push(Region {
            name: name.into(),
            addr: a,
            len: l,
        });
    }
    let (sa, sl) = get("stack")?;
    let used = stack_used.min(sl);
    out.push(Region {
        name: "stack".into(),
        addr: sa + sl - used,
        len: used,
    });
    Some(out)
}

/// One `STEP` line split into what must match the undisturbed run and what it measured.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Step {
    /// The line without the measurements and the recovery markers.
    pub key: String,
    /// Instructions of the planning step.
    pub instr: u64,
    /// Instructions of its search loop (`search=`; 0 if the line has none).
    pub search: u64,
    /// What an integrity check found, if one failed.
    pub recovered: Option<String>,
    /// ` unrecovered`, ` unsound`, ` illegal` markers.
    pub unrecovered: bool,
    /// The agent decided from an unsound belief.
    pub unsound: bool,
    /// The executor refused the decided action as illegal and ran the safe action.
    pub blocked: bool,
    /// The executed action was illegal.
    pub illegal: bool,
}

/// Every `STEP` line of an output.
pub fn steps(output: &str) -> Vec<Step> {
    output
        .lines()
        .filter(|l| l.starts_with("STEP "))
        .map(|l| {
            let mut key = vec![];
            let mut s = Step {
                key: String::new(),
                instr: 0,
                search: 0,
                recovered: None,
                unrecovered: false,
                unsound: false,
                blocked: false,
                illegal: false,
            };
            for tok in l.split_whitespace() {
                if let Some(v) = tok.strip_prefix("instr=") {
                    s.instr = v.parse().unwrap_or(u64::MAX);
                } else if let Some(v) = tok.strip_prefix("search=") {
                    s.search = v.parse().unwrap_or(u64::MAX);
                } else if ["upd=", "ckpt=", "sim="].iter().any(|k| tok.starts_with(k)) {
                } else if let Some(v) = tok.strip_prefix("recovered=") {
                    s.recovered = Some(v.into());
                } else if tok == "unrecovered" {
                    s.unrecovered = true;
                } else if tok == "unsound" {
                    s.unsound = true;
                } else if tok == "illegal" {
                    s.illegal = true;
                } else if tok == "blocked" {
                    s.blocked = true;
                } else {
                    key.push(tok);
                }
            }
            s.key = key.join(" ");
            s
        })
        .collect()
}

/// The lines that must match the undisturbed run besides the steps (`INIT`, `EPISODE`).
pub fn episode_lines(output: &str) -> Vec<&str> {
    output
        .lines()
        .filter(|l| l.starts_with("INIT ") || l.starts_with("EPISODE "))
        .collect()
}

/// The output of a run as its mission reported it across processor resets, and the number of
/// resets.
///
/// Every boot of a campaign firmware prints its `LAYOUT` line first; a reset can cut the line
/// being printed, so a `LAYOUT` inside a line starts a boot too. A boot that resumes the
/// mission (`RESUME cfg=… ep=E t=T`) repeats every report from step `T` of episode `E` on: the
/// reports the earlier boots had made from there (the steps after the last committed
/// checkpoint, at most one, and a summary) are dropped, and the resumed boot's follow. A boot
/// without `RESUME` started the mission again (a reset before its first checkpoint), so
/// everything before it is dropped.
pub fn across_resets(output: &str) -> (String, u32) {
    /// Marks where a boot began in the kept lines (no output line holds a NUL).
    const BOOT: &str = "\0BOOT";
    let mut kept: Vec<&str> = vec![];
    let mut resets = 0;
    let lines = output.lines().flat_map(|l| match l.find("LAYOUT ") {
        Some(i) if i > 0 => vec![&l[..i], &l[i..]],
        _ => vec![l],
    });
    let mut boots = 0;
    for line in lines {
        if line.starts_with("LAYOUT ") {
            boots += 1;
            if boots > 1 {
                resets += 1;
                // Until a RESUME says otherwise, this boot starts the mission again.
                kept.push(BOOT);
            }
            kept.push(line);
            continue;
        }
        if line.starts_with("RESUME ") && field(line, "error").is_none() {
            let at = |l: &str, k: &str| field(l, k).and_then(|v| v.parse::<u64>().ok());
            let (e, t) = (at(line, "ep").unwrap_or(0), at(line, "t").unwrap_or(0));
            // The resumed boot's own header lines go, and the earlier boots' reports from
            // step T of episode E on (and any end-of-run lines).
            let boot = kept.iter().rposition(|l| *l == BOOT).unwrap_or(kept.len());
            kept.truncate(boot);
            kept.retain(|l| {
                let (le, lt) = (at(l, "ep").unwrap_or(0), at(l, "t").unwrap_or(0));
                if l.starts_with("STEP ") {
                    (le, lt) < (e, t)
                } else if l.starts_with("EPISODE ") {
                    le < e
                } else {
                    *l != BOOT && !l.starts_with("STACK ") && !l.starts_with("RESULT ")
                }
            });
            continue;
        }
        kept.push(line);
    }
    // Boots that did not resume: the mission started again from there.
    if let Some(b) = kept.iter().rposition(|l| *l == BOOT) {
        kept.drain(..=b);
    }
    let mut out = kept.join("\n");
    out.push('\n');
    (out, resets)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn regions_split_the_agent_into_its_parts_and_the_rest() {
        let out = "LAYOUT cfg=x agent=1000+100 belief=1010+20 tree=1040+40 rng=1090+4 \
                   scenario=5000+10 checkpoint=6000+30 stack=7000+1000\n";
        let r = regions(out, 200).unwrap();
        let names: Vec<_> = r.iter().map(|r| (r.name.as_str(), r.addr, r.len)).collect();
        assert_eq!(
            names,
            vec![
                ("belief", 1010, 20),
                ("tree", 1040, 40),
                ("rng", 1090, 4),
                ("control", 1000, 10),
                ("control", 1030, 10),
                ("control", 1080, 10),
                ("control", 1094, 6),
                ("scenario", 5000, 10),
                ("checkpoint", 6000, 30),
                ("stack", 7800, 200),
            ]
        );
    }

    #[test]
    fn steps_split_measurements_and_markers_from_the_line() {
        let out = "STEP cfg=x ep=0 t=3 a=1 r=0 digest=0x1 full=0 recovered=belief instr=7 upd=2 ckpt=3 sim=1 search=5\n\
                   STEP cfg=x ep=0 t=4 a=9 r=0 digest=0x2 full=0 unsound illegal instr=8 upd=1 ckpt=1\n";
        let s = steps(out);
        assert_eq!(s[0].key, "STEP cfg=x ep=0 t=3 a=1 r=0 digest=0x1 full=0");
        assert_eq!(s[0].recovered.as_deref(), Some("belief"));
        assert_eq!((s[0].instr, s[0].search, s[1].search), (7, 5, 0));
        assert!(s[1].unsound && s[1].illegal && !s[1].unrecovered);
    }

    const GOLDEN: &str = "LAYOUT cfg=x\nFW cfg=x\nINIT cfg=x ep=0\n\
        STEP cfg=x ep=0 t=0 a=1\nSTEP cfg=x ep=0 t=1 a=2\nSTEP cfg=x ep=0 t=2 a=3\n\
        EPISODE cfg=x ep=0 steps=3\nSTACK cfg=x\nRESULT cfg=x ok=1\n";

    #[test]
    fn a_run_without_a_reset_is_its_own_output() {
        assert_eq!(across_resets(GOLDEN), (GOLDEN.to_string(), 0));
    }

    #[test]
    fn a_resumed_boot_repeats_the_reports_from_its_step_on() {
        // Reset while step 2 was printed (cut line), after step 1's checkpoint was committed.
        let run = "LAYOUT cfg=x\nINJECT ticks=1\nFW cfg=x\nINIT cfg=x ep=0\n\
            STEP cfg=x ep=0 t=0 a=1\nSTEP cfg=x ep=0 t=1 a=2\nSTEP cfg=x ep=0 t=2 a=LAYOUT cfg=x\n\
            FW cfg=x\nRESUME cfg=x ep=0 t=2 resumes=0\n\
            STEP cfg=x ep=0 t=2 a=3\nEPISODE cfg=x ep=0 steps=3\nSTACK cfg=x\nRESULT cfg=x ok=1\n";
        let (out, resets) = across_resets(run);
        assert_eq!(resets, 1);
        assert_eq!(steps(&out), steps(GOLDEN));
        assert_eq!(episode_lines(&out), episode_lines(GOLDEN));
        assert_eq!(out.matches("RESULT").count(), 1);
        // Reset after the summary: the resumed boot reports it again, once.
        let run = GOLDEN.replace(
            "STACK cfg=x\nRESULT cfg=x ok=1\n",
            "LAYOUT cfg=x\nFW cfg=x\nRESUME cfg=x ep=0 t=3 resumes=0\n\
             EPISODE cfg=x ep=0 steps=3\nSTACK cfg=x\nRESULT cfg=x ok=1\n",
        );
        let (out, _) = across_resets(&run);
        assert_eq!(episode_lines(&out), episode_lines(GOLDEN));
        assert_eq!(steps(&out), steps(GOLDEN));
    }

    #[test]
    fn a_boot_without_resume_starts_the_mission_again() {
        let run =
            format!("LAYOUT cfg=x\nINJECT ticks=1\nFW cfg=x\nINIT cfg=x ep=0 digest=0x9\n{GOLDEN}");
        let (out, resets) = across_resets(&run);
        assert_eq!((out.as_str(), resets), (GOLDEN, 1));
    }
}
