//! Parsing of the firmware's trace (see `shm_missions::trace`).

/// What the budget needs from one firmware run.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Instructions of every planning step, in order.
    pub step_instructions: Vec<u64>,
    /// Per planning step (when the firmware reports `sim=` and `search=`): the instructions of
    /// its longest simulation and of everything outside its search loop.
    pub step_parts: Vec<StepParts>,
    /// Episodes summarised.
    pub episodes: u64,
    /// Measured stack high-water mark, bytes.
    pub stack_used: Option<u64>,
    /// Stack region size, bytes.
    pub stack_region: Option<u64>,
    /// `size_of` of the tree and the belief on the target, from the header.
    pub tree_bytes: Option<u64>,
    /// See `tree_bytes`.
    pub belief_bytes: Option<u64>,
    /// `RESULT ok=1` was printed.
    pub ok: bool,
    /// Steps whose search ran out of a pool at least once.
    pub steps_with_full_pool: u64,
    /// `PANIC` or `ERROR` lines.
    pub failures: Vec<String>,
}

/// The two measured parts of a planning step the worst-case bound is built from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepParts {
    /// Instructions of the step's longest simulation (`sim=`).
    pub sim_max: u64,
    /// The step's instructions outside its search loop (`instr=` minus `search=`): seals,
    /// clearing the tree, the final choice.
    pub overhead: u64,
}

/// The value of `key=` in a line of `key=value` fields.
pub fn field<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    line.split_whitespace()
        .find_map(|tok| tok.strip_prefix(key)?.strip_prefix('='))
}

fn num(line: &str, key: &str) -> Option<u64> {
    field(line, key)?.parse().ok()
}

/// Parses a trace.
pub fn parse(text: &str) -> Trace {
    let mut t = Trace::default();
    for line in text.lines() {
        let line = line.trim();
        let Some(kind) = line.split_whitespace().next() else {
            continue;
        };
        match kind {
            "FW" => {
                t.tree_bytes = num(line, "tree_bytes");
                t.belief_bytes = num(line, "belief_bytes");
            }
            "STEP" => {
                if let Some(i) = num(line, "instr") {
                    t.step_instructions.push(i);
                    if let (Some(sim_max), Some(search)) = (num(line, "sim"), num(line, "search")) {
                        t.step_parts.push(StepParts {
                            sim_max,
                            overhead: i.saturating_sub(search),
                        });
                    }
                }
                if num(line, "full").unwrap_or(0) > 0 {
                    t.steps_with_full_pool += 1;
                }
            }
            "EPISODE" => t.episodes += 1,
            "STACK" => {
                t.stack_used = num(line, "used");
                t.stack_region = num(line, "region");
            }
            "RESULT" => t.ok = num(line, "ok") == Some(1),
            "PANIC" | "ERROR" => t.failures.push(line.to_string()),
            _ => {}
        }
    }
    t
}

/// The median (the upper median for an even count) and the maximum.
pub fn median_and_worst(v: &[u64]) -> Option<(u64, u64)> {
    if v.is_empty() {
        return None;
    }
    let mut s = v.to_vec();
    s.sort_unstable();
    Some((s[s.len() / 2], s[s.len() - 1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_a_trace() {
        let text = "FW cfg=x target=t counter=c episodes=1 tree_bytes=10 belief_bytes=20\n\
            INIT cfg=x ep=0 digest=0x1\n\
            STEP cfg=x ep=0 t=0 a=1 r=0 digest=0x2 sims=5 nodes=1 edges=1 parts=1 depth=1 full=0 instr=300 sim=20 search=250\n\
            STEP cfg=x ep=0 t=1 a=1 r=0 digest=0x2 sims=5 nodes=1 edges=1 parts=1 depth=1 full=2 instr=100\n\
            STEP cfg=x ep=0 t=2 a=1 r=0 digest=0x2 sims=5 nodes=1 edges=1 parts=1 depth=1 full=0 instr=200\n\
            EPISODE cfg=x ep=0 steps=3\nSTACK cfg=x used=1000 region=4000\nRESULT cfg=x ok=1 worst_instr=300\n";
        let t = parse(text);
        assert_eq!(t.step_instructions, vec![300, 100, 200]);
        assert_eq!(
            t.step_parts,
            vec![StepParts {
                sim_max: 20,
                overhead: 50
            }],
            "only the step with sim= and search= has parts"
        );
        assert_eq!(t.episodes, 1);
        assert_eq!(t.stack_used, Some(1000));
        assert_eq!(t.tree_bytes, Some(10));
        assert_eq!(t.steps_with_full_pool, 1);
        assert!(t.ok);
        assert_eq!(median_and_worst(&t.step_instructions), Some((200, 300)));
    }
}
