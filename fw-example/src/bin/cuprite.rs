//! Firmware: Cuprite exploration with the trained model blob embedded (validated at start), 20 fixed-seed episodes, then a checkpoint-and-restart check.
#![cfg_attr(target_os = "none", no_std, no_main)]
#![forbid(unsafe_code)]

#[cfg(target_os = "none")]
mod firmware {
    use fw_example::configs::cuprite as cfg;
    use fw_example::fw::{self, counter::Counter, stack, Resources};
    use static_cell::ConstStaticCell;

    static TREE: ConstStaticCell<cfg::Tree> = ConstStaticCell::new(cfg::Tree::new());
    static BELIEF: ConstStaticCell<cfg::Belief> = ConstStaticCell::new(cfg::Belief::new());
    static CHECKPOINT: ConstStaticCell<[u8; cfg::CHECKPOINT_BYTES]> =
        ConstStaticCell::new([0; cfg::CHECKPOINT_BYTES]);
    static SCENARIO: ConstStaticCell<cfg::Scenario> = ConstStaticCell::new(cfg::PLACEHOLDER);

    #[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
    #[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
    fn main() -> ! {
        stack::paint();
        let Some(mut counter) = Counter::take() else {
            fw::exit(false)
        };
        // `try_take`: `take` would carry a panic path for the second call.
        let (Some(tree), Some(belief), Some(buf), Some(p)) = (
            TREE.try_take(),
            BELIEF.try_take(),
            CHECKPOINT.try_take(),
            SCENARIO.try_take(),
        ) else {
            fw::exit(false)
        };
        // Built in place in its static: no copy of the scenario on the stack.
        if !cfg::init_problem(p) {
            fw::exit(false)
        }
        let res = Resources {
            tree: size_of::<cfg::Tree>(),
            belief: size_of::<cfg::Belief>(),
        };
        let mut job = cfg::Job {
            problem: p,
            tree,
            belief,
            buf,
        };
        let ok = fw::run(cfg::NAME, cfg::EPISODES, res, &mut counter, &mut job);
        fw::exit(ok)
    }
}

#[cfg(not(target_os = "none"))]
fn main() {
    println!("{}", fw_example::HOST_STUB_MESSAGE);
}
