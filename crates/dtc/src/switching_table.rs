//! Takahashi switching table for a PMSM with a three-level torque comparator (spec motor-control §3.5).

use pmsm::inverter::SwitchState;
use serde::{Deserialize, Serialize};

/// Choice of zero vector (spec §3.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ZeroVectorMode {
    /// V0 if the previous state has at most one leg high, V7 otherwise (one leg toggles). Default.
    #[default]
    MinSwitching,
    /// V7 for c_ψ = 1, V0 for c_ψ = 0: the table is then a pure function of (c_ψ, c_T, k) (ANN labels).
    Classic,
}

/// The active vector V_n for any integer n (indices mod 6 in 1..6).
#[inline]
fn active(n: i32) -> SwitchState {
    SwitchState::ACTIVE[(n - 1).rem_euclid(6) as usize]
}

/// Selects S(k) from c_ψ ∈ {0,1}, c_T ∈ {−1,0,1}, sector 1..=6 and the previous state:
/// c_ψ = 1: V_{k+1} / zero / V_{k−1}; c_ψ = 0: V_{k+2} / zero / V_{k−2}.
#[inline]
pub fn select(c_psi: u8, c_t: i8, sector: u8, prev: SwitchState, mode: ZeroVectorMode) -> SwitchState {
    let k = sector as i32;
    match (c_psi, c_t) {
        (1, 1) => active(k + 1),
        (1, -1) => active(k - 1),
        (_, 1) => active(k + 2),
        (_, -1) => active(k - 2),
        _ => match mode {
            ZeroVectorMode::MinSwitching => {
                if prev.legs_high() <= 1 {
                    SwitchState::V0
                } else {
                    SwitchState::V7
                }
            }
            ZeroVectorMode::Classic => {
                if c_psi == 1 {
                    SwitchState::V7
                } else {
                    SwitchState::V0
                }
            }
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use SwitchState as S;

    #[test]
    fn explicit_table_of_spec() {
        let rows: [((u8, i8), [S; 6]); 4] = [
            ((1, 1), [S::V2, S::V3, S::V4, S::V5, S::V6, S::V1]),
            ((1, -1), [S::V6, S::V1, S::V2, S::V3, S::V4, S::V5]),
            ((0, 1), [S::V3, S::V4, S::V5, S::V6, S::V1, S::V2]),
            ((0, -1), [S::V5, S::V6, S::V1, S::V2, S::V3, S::V4]),
        ];
        for ((cp, ct), row) in rows {
            for (i, want) in row.iter().enumerate() {
                assert_eq!(select(cp, ct, i as u8 + 1, S::V0, ZeroVectorMode::Classic), *want);
            }
        }
    }

    #[test]
    fn zero_vectors() {
        assert_eq!(select(1, 0, 3, S::V1, ZeroVectorMode::MinSwitching), S::V0);
        assert_eq!(select(1, 0, 3, S::V2, ZeroVectorMode::MinSwitching), S::V7);
        assert_eq!(select(1, 0, 3, S::V2, ZeroVectorMode::Classic), S::V7);
        assert_eq!(select(0, 0, 3, S::V2, ZeroVectorMode::Classic), S::V0);
        // MinSwitching toggles exactly one leg from any active state.
        for s in S::ACTIVE {
            assert_eq!(s.leg_changes(select(0, 0, 1, s, ZeroVectorMode::MinSwitching)), 1);
        }
    }
}
