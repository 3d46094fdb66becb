//! The two boards a campaign runs on: what QEMU command runs a firmware, and how long a tick of
//! the firmware's injection timer is.

/// A firmware target under QEMU.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Board {
    /// Cortex-M4F, QEMU `mps2-an386` (injection by the CMSDK timer 0).
    M4f,
    /// RV32IMAC, QEMU `virt` (injection by the CLINT machine timer).
    Rv32,
}

impl Board {
    /// The name on the command line and in `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::M4f => "m4f",
            Self::Rv32 => "rv32",
        }
    }

    /// The board a `summary.json` names.
    pub fn from_name(s: &str) -> Option<Self> {
        [Self::M4f, Self::Rv32].into_iter().find(|b| b.name() == s)
    }

    /// The Rust target triple.
    pub fn triple(self) -> &'static str {
        match self {
            Self::M4f => "thumbv7em-none-eabihf",
            Self::Rv32 => "riscv32imac-unknown-none-elf",
        }
    }

    /// Instructions per tick of the injection timer under `-icount shift=0` (the CMSDK timer at
    /// 25 MHz; the CLINT's `mtime` at 10 MHz).
    pub fn instructions_per_tick(self) -> u64 {
        match self {
            Self::M4f => 40,
            Self::Rv32 => 100,
        }
    }

    /// The QEMU program and its arguments before `-semihosting-config` (the same machines and
    /// clock as `.cargo/config.toml`'s runners).
    pub fn qemu(self) -> (&'static str, &'static [&'static str]) {
        match self {
            Self::M4f => (
                "qemu-system-arm",
                &[
                    "-cpu",
                    "cortex-m4",
                    "-machine",
                    "mps2-an386",
                    "-nographic",
                    "-monitor",
                    "none",
                    "-serial",
                    "none",
                ],
            ),
            Self::Rv32 => (
                "qemu-system-riscv32",
                &[
                    "-machine",
                    "virt",
                    "-nographic",
                    "-monitor",
                    "none",
                    "-serial",
                    "none",
                    "-bios",
                    "none",
                ],
            ),
        }
    }

    /// The folder of a configuration's campaign on this board under `base`
    /// (`<base>/<config>`, `<base>/rv32/<config>`).
    fn folder(self, base: &std::path::Path, config: &str) -> std::path::PathBuf {
        match self {
            Self::M4f => base.join(config),
            Self::Rv32 => base.join("rv32").join(config),
        }
    }

    /// Where the committed campaign of `config` on this board is (what `cargo budget` reads).
    #[cfg(test)]
    pub fn committed(self, config: &str) -> std::path::PathBuf {
        self.folder(std::path::Path::new("results/fault-campaign"), config)
    }

    /// The default output of a campaign: under `results/fault-campaign/latest/` (ignored by
    /// git), so that a run never replaces the committed one unless `--out` names it.
    pub fn default_out(self, config: &str) -> std::path::PathBuf {
        self.folder(
            std::path::Path::new("results/fault-campaign/latest"),
            config,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_output_is_never_the_committed_campaign() {
        for b in [Board::M4f, Board::Rv32] {
            for c in ["ext78", "cuprite"] {
                let (d, k) = (b.default_out(c), b.committed(c));
                assert_ne!(d, k);
                assert!(!d.starts_with(&k) && !k.starts_with(&d), "{d:?} {k:?}");
                assert!(d.starts_with("results/fault-campaign/latest"), "{d:?}");
            }
        }
    }

    #[test]
    fn a_board_is_found_by_its_own_name_only() {
        for b in [Board::M4f, Board::Rv32] {
            assert_eq!(Board::from_name(b.name()), Some(b));
        }
        assert_eq!(Board::from_name("thumbv7em-none-eabihf"), None);
    }
}
