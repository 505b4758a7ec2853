//! What the bound tests check against: members of the bounded family (3.4).

use models::joint::{CORNER_COUNT, UncertaintySpec};

/// Every corner of the family and six seeded random draws, as (spec, seed).
pub fn family_specs() -> Vec<(UncertaintySpec, u64)> {
    let mut v: Vec<_> = (0..CORNER_COUNT)
        .map(|i| (UncertaintySpec::Corner(i), 0))
        .collect();
    v.extend((1..=6).map(|seed| (UncertaintySpec::Draw, seed)));
    v
}
