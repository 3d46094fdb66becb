//! Grid geometry shared by the RockSample-style scenarios: positions, moves, rock layouts.

use rand_core::RngCore;

/// Largest grid side any scenario accepts (positions are `u8`).
pub const MAX_SIDE: u8 = 64;

/// Largest number of rocks on a map (rock qualities are bits of a `u32`; 5 + 16 actions ≤ 32).
pub const MAX_ROCKS: usize = 16;

/// A cell (x, y), 0-indexed, x to the east, y to the north.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Cell {
    /// Column, east-positive.
    pub x: u8,
    /// Row, north-positive.
    pub y: u8,
}

impl Cell {
    /// The cell as one word, for integrity seals.
    pub const fn word(&self) -> u32 {
        (self.x as u32) | (self.y as u32) << 8
    }

    /// A cell.
    pub const fn new(x: u8, y: u8) -> Self {
        Self { x, y }
    }

    /// Euclidean distance to `other`.
    pub fn distance(&self, other: &Cell) -> f32 {
        let dx = f32::from(self.x) - f32::from(other.x);
        let dy = f32::from(self.y) - f32::from(other.y);
        libm::sqrtf(dx * dx + dy * dy)
    }

    /// Manhattan distance to `other`.
    pub fn manhattan(&self, other: &Cell) -> u32 {
        u32::from(self.x.abs_diff(other.x)) + u32::from(self.y.abs_diff(other.y))
    }
}

/// The four moves, in action order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Move {
    /// y + 1.
    North,
    /// y − 1.
    South,
    /// x + 1 (off the east edge is the exit).
    East,
    /// x − 1.
    West,
}

impl Move {
    /// The move of a RockSample-style action index: 0 North, 1 South, 2 East, 3 West.
    pub fn from_action(a: u8) -> Option<Self> {
        match a {
            0 => Some(Self::North),
            1 => Some(Self::South),
            2 => Some(Self::East),
            3 => Some(Self::West),
            _ => None,
        }
    }
}

/// Where a move leads on a `width × height` grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveOutcome {
    /// A new cell inside the grid.
    To(Cell),
    /// Stepping off the east edge: the exit.
    Exit,
    /// Blocked by the north, south or west edge: the rover stays.
    Blocked,
}

/// Applies a move.
pub fn apply_move(c: Cell, m: Move, width: u8, height: u8) -> MoveOutcome {
    match m {
        Move::North if c.y + 1 < height => MoveOutcome::To(Cell::new(c.x, c.y + 1)),
        Move::South if c.y > 0 => MoveOutcome::To(Cell::new(c.x, c.y - 1)),
        Move::East if c.x + 1 < width => MoveOutcome::To(Cell::new(c.x + 1, c.y)),
        Move::East => MoveOutcome::Exit,
        Move::West if c.x > 0 => MoveOutcome::To(Cell::new(c.x - 1, c.y)),
        _ => MoveOutcome::Blocked,
    }
}

/// A rock layout: up to [`MAX_ROCKS`] distinct cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RockLayout {
    cells: [Cell; MAX_ROCKS],
    len: u8,
}

/// The action both RockSamples give to sampling the rock under the rover (actions 0–3 are the
/// moves of [`Move::from_action`]).
pub const SAMPLE_ACTION: u8 = 4;

/// What a move or the sample action does on the grid, before any scenario's rewards.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GridAction {
    /// The rover moved to this cell.
    Moved(Cell),
    /// The rover stepped off the east edge: the exit.
    Exited,
    /// A move into the north, south or west edge: the rover stays.
    Blocked,
    /// The sample action, on the rock with this index if the rover stands on one.
    Sample(Option<usize>),
    /// Any other action (sensing): the grid does not change.
    Other,
}

/// The grid dynamics both RockSamples share, written once: action `a` of a rover at `rover` on
/// a `size` × `size` grid whose rocks are `layout`.
pub fn grid_action(layout: &RockLayout, rover: Cell, a: u8, size: u8) -> GridAction {
    if let Some(m) = Move::from_action(a) {
        return match apply_move(rover, m, size, size) {
            MoveOutcome::To(c) => GridAction::Moved(c),
            MoveOutcome::Exit => GridAction::Exited,
            MoveOutcome::Blocked => GridAction::Blocked,
        };
    }
    if a == SAMPLE_ACTION {
        return GridAction::Sample(layout.rock_at(rover));
    }
    GridAction::Other
}

/// Sampling rock `i` with the quality bits `good` (bit i set: good): the bits after (a sampled
/// good rock turns bad) and the reward, +`reward` for a good rock and −`reward` for a bad one.
pub fn sample_rock(good: u32, i: usize, reward: f32) -> (u32, f32) {
    let bit = 1u32.checked_shl(i as u32).unwrap_or(0);
    if good & bit != 0 {
        (good & !bit, reward)
    } else {
        (good, -reward)
    }
}

/// A layout or map description was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum LayoutError {
    /// More rocks than [`MAX_ROCKS`] or more than the grid has cells.
    TooManyRocks,
    /// A grid side of zero or above [`MAX_SIDE`].
    BadSize,
    /// A rock or the start lies outside the grid.
    OutOfGrid,
    /// Two rocks share a cell.
    Duplicate,
    /// Another number of rocks than the scenario needs (Cuprite has exactly ten).
    WrongRockCount,
}

impl core::fmt::Display for LayoutError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::TooManyRocks => "too many rocks",
            Self::WrongRockCount => "wrong number of rocks for the scenario",
            Self::BadSize => "grid size out of range",
            Self::OutOfGrid => "cell outside the grid",
            Self::Duplicate => "two rocks share a cell",
        })
    }
}

impl core::error::Error for LayoutError {}

impl RockLayout {
    /// Folds the layout into an integrity seal.
    pub fn seal(&self, s: &mut shm_core::integrity::Seal) {
        for c in &self.cells {
            s.u32(c.word());
        }
        s.u32(u32::from(self.len));
    }

    /// A layout without rocks.
    pub const EMPTY: Self = Self {
        cells: [Cell::new(0, 0); MAX_ROCKS],
        len: 0,
    };

    /// A validated layout on a `width × height` grid.
    pub fn new(cells: &[Cell], width: u8, height: u8) -> Result<Self, LayoutError> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(LayoutError::BadSize);
        }
        if cells.len() > MAX_ROCKS {
            return Err(LayoutError::TooManyRocks);
        }
        let mut out = [Cell::default(); MAX_ROCKS];
        for (i, c) in cells.iter().enumerate() {
            if c.x >= width || c.y >= height {
                return Err(LayoutError::OutOfGrid);
            }
            if cells[..i].contains(c) {
                return Err(LayoutError::Duplicate);
            }
            out[i] = *c;
        }
        Ok(Self {
            cells: out,
            len: cells.len() as u8,
        })
    }

    /// `k` distinct cells drawn uniformly on the grid, avoiding `avoid`.
    pub fn random<R: RngCore>(
        k: usize,
        width: u8,
        height: u8,
        avoid: Cell,
        rng: &mut R,
    ) -> Result<Self, LayoutError> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(LayoutError::BadSize);
        }
        let cells_total = usize::from(width) * usize::from(height);
        if k > MAX_ROCKS || k + 1 > cells_total {
            return Err(LayoutError::TooManyRocks);
        }
        let mut out = [Cell::default(); MAX_ROCKS];
        let mut n = 0usize;
        while n < k {
            let x = shm_core::rng::below(rng, usize::from(width)) as u8;
            let y = shm_core::rng::below(rng, usize::from(height)) as u8;
            let c = Cell::new(x, y);
            if c != avoid && !out[..n].contains(&c) {
                out[n] = c;
                n += 1;
            }
        }
        Ok(Self {
            cells: out,
            len: k as u8,
        })
    }

    /// The rock cells.
    pub fn cells(&self) -> &[Cell] {
        &self.cells[..usize::from(self.len).min(MAX_ROCKS)]
    }

    /// Number of rocks.
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Whether there are no rocks.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The rock at `c`, if any.
    pub fn rock_at(&self, c: Cell) -> Option<usize> {
        self.cells().iter().position(|r| *r == c)
    }

    /// Cell of rock `i`.
    pub fn cell(&self, i: usize) -> Option<Cell> {
        self.cells().get(i).copied()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn grid_actions_move_exit_block_and_sample() {
        let layout = RockLayout::new(&[Cell::new(1, 1)], 3, 3).unwrap();
        let at = |x, y| Cell::new(x, y);
        assert_eq!(
            grid_action(&layout, at(1, 1), 0, 3),
            GridAction::Moved(at(1, 2))
        );
        assert_eq!(grid_action(&layout, at(1, 0), 1, 3), GridAction::Blocked);
        assert_eq!(grid_action(&layout, at(2, 1), 2, 3), GridAction::Exited);
        assert_eq!(grid_action(&layout, at(0, 1), 3, 3), GridAction::Blocked);
        assert_eq!(
            grid_action(&layout, at(1, 1), SAMPLE_ACTION, 3),
            GridAction::Sample(Some(0))
        );
        assert_eq!(
            grid_action(&layout, at(0, 0), SAMPLE_ACTION, 3),
            GridAction::Sample(None)
        );
        assert_eq!(grid_action(&layout, at(0, 0), 9, 3), GridAction::Other);
    }

    #[test]
    fn sampling_a_good_rock_pays_and_turns_it_bad() {
        assert_eq!(sample_rock(0b101, 2, 10.0), (0b001, 10.0));
        assert_eq!(sample_rock(0b101, 1, 10.0), (0b101, -10.0));
        assert_eq!(sample_rock(0b101, 40, 10.0), (0b101, -10.0));
    }
}
