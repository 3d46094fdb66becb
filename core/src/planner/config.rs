//! Search parameters shared by both planners, validated once.

/// Search parameters. Defaults are documented on [`SearchConfig::DEFAULT`].
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct SearchConfig {
    /// UCB1 exploration constant c in Q + c·√(ln N / n). It should be of the order of the
    /// reward range, so that exploration and the value scale match.
    pub ucb_c: f32,
    /// Action progressive widening: a node visited N times may hold ⌈k_a·N^α_a⌉ actions.
    pub k_a: f32,
    /// Action progressive widening exponent α_a.
    pub alpha_a: f32,
    /// Observation progressive widening (POMCPOW): an edge visited N times may hold
    /// ⌈k_o·N^α_o⌉ observation children.
    pub k_o: f32,
    /// Observation progressive widening exponent α_o.
    pub alpha_o: f32,
    /// SHM branching threshold ε: branch on ỹ when P(ỹ | o_exp, s', a) > ε.
    pub epsilon: f32,
    /// Most particles a tree node keeps (bounds the O(particles) sampling work per visit).
    pub max_node_particles: u32,
}

impl SearchConfig {
    /// The defaults: c = 10 (RockSample rewards are ±10), action widening k_a = 32, α_a = 0
    /// (every action is available from the first visit, as in POMCP/UCB1 over a small discrete
    /// action set), observation widening k_o = 4, α_o = 1/4 (the values Sunberg and
    /// Kochenderfer used for continuous observations), ε = 10⁻⁴ (the paper's RockSample value),
    /// and at most 256 particles per POMCPOW observation node.
    pub const DEFAULT: Self = Self {
        ucb_c: 10.0,
        k_a: 32.0,
        alpha_a: 0.0,
        k_o: 4.0,
        alpha_o: 0.25,
        epsilon: 1e-4,
        max_node_particles: 256,
    };

    /// Checks that every field is finite and in range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let finite = [
            self.ucb_c,
            self.k_a,
            self.alpha_a,
            self.k_o,
            self.alpha_o,
            self.epsilon,
        ];
        if finite.iter().any(|v| !v.is_finite()) {
            return Err(ConfigError::NonFinite);
        }
        if self.ucb_c < 0.0 || self.k_a <= 0.0 || self.k_o <= 0.0 || self.max_node_particles == 0 {
            return Err(ConfigError::OutOfRange);
        }
        if !(0.0..=1.0).contains(&self.alpha_a) || !(0.0..=1.0).contains(&self.alpha_o) {
            return Err(ConfigError::OutOfRange);
        }
        if !(0.0..1.0).contains(&self.epsilon) {
            return Err(ConfigError::OutOfRange);
        }
        Ok(())
    }
}

impl Default for SearchConfig {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// A search configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ConfigError {
    /// A parameter is NaN or infinite.
    NonFinite,
    /// A parameter is outside its range (negative c, k ≤ 0, α outside [0, 1], ε outside [0, 1)).
    OutOfRange,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            Self::NonFinite => "search parameter is not finite",
            Self::OutOfRange => "search parameter out of range",
        })
    }
}

impl core::error::Error for ConfigError {}

/// ⌈k·N^α⌉ with N ≥ 1, as an integer limit (at least 1).
pub(crate) fn widening_limit(k: f32, alpha: f32, visits: u32) -> u32 {
    let n = (visits.max(1)) as f32;
    // n⁰ = 1 exactly (IEEE 754 pow), so α = 0, the common case, skips the `powf` call on
    // every node visit with the same result.
    let grown = if alpha == 0.0 {
        k
    } else {
        k * libm::powf(n, alpha)
    };
    let v = libm::ceilf(grown);
    if v >= u32::MAX as f32 {
        u32::MAX
    } else if v < 1.0 {
        1
    } else {
        v as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_takes_the_edges_of_every_range() {
        let ok = |c: SearchConfig| c.validate();
        assert_eq!(ok(SearchConfig::DEFAULT), Ok(()));
        let with = |f: fn(&mut SearchConfig)| {
            let mut c = SearchConfig::DEFAULT;
            f(&mut c);
            c.validate()
        };
        assert_eq!(with(|c| c.ucb_c = 0.0), Ok(()));
        assert_eq!(with(|c| c.ucb_c = -1.0), Err(ConfigError::OutOfRange));
        assert_eq!(with(|c| c.k_a = 0.0), Err(ConfigError::OutOfRange));
        assert_eq!(with(|c| c.k_o = 0.0), Err(ConfigError::OutOfRange));
        assert_eq!(
            with(|c| c.max_node_particles = 0),
            Err(ConfigError::OutOfRange)
        );
        assert_eq!(with(|c| c.alpha_a = 1.0), Ok(()));
        assert_eq!(with(|c| c.alpha_o = 1.5), Err(ConfigError::OutOfRange));
        assert_eq!(with(|c| c.epsilon = 0.0), Ok(()));
        assert_eq!(with(|c| c.epsilon = 1.0), Err(ConfigError::OutOfRange));
        assert_eq!(with(|c| c.ucb_c = f32::NAN), Err(ConfigError::NonFinite));
    }

    #[test]
    fn widening_limit_is_the_ceiling_of_k_n_to_the_alpha_at_least_one() {
        assert_eq!(widening_limit(4.0, 0.25, 16), 8);
        assert_eq!(widening_limit(2.5, 0.5, 4), 5);
        assert_eq!(widening_limit(32.0, 0.0, 1000), 32);
        assert_eq!(widening_limit(3.0, 0.5, 0), 3, "no visits count as one");
        assert_eq!(widening_limit(0.3, 0.0, 1), 1);
        assert_eq!(widening_limit(1e30, 0.0, 1), u32::MAX);
        assert_eq!(widening_limit(4e9, 0.0, 1), 4_000_000_000);
        // Below one (a zero or negative k, which `validate` refuses): still one.
        assert_eq!(widening_limit(0.0, 0.5, 9), 1);
        assert_eq!(widening_limit(-3.0, 0.0, 1), 1);
    }
}
