//! The three maps of Table I: grid side, rock count and layout seed.

/// The three maps of Table I.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum MapId {
    /// 5 × 5, 4 rocks, layout seed 55.
    M5x5,
    /// 7 × 7, 8 rocks, layout seed 77.
    M7x7,
    /// 15 × 15, 15 rocks, layout seed 1515.
    M15x15,
}

impl MapId {
    /// All three, in table order.
    pub const ALL: [MapId; 3] = [MapId::M5x5, MapId::M7x7, MapId::M15x15];

    /// (grid side n, rocks k, layout seed).
    pub const fn spec(self) -> (u8, usize, u64) {
        match self {
            MapId::M5x5 => (5, 4, 55),
            MapId::M7x7 => (7, 8, 77),
            MapId::M15x15 => (15, 15, 1515),
        }
    }

    /// "5x5", "7x7" or "15x15".
    pub const fn name(self) -> &'static str {
        match self {
            MapId::M5x5 => "5x5",
            MapId::M7x7 => "7x7",
            MapId::M15x15 => "15x15",
        }
    }
}
