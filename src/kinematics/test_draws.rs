//! Seeded random draws for the crate's unit tests: SplitMix64, the same stream on every
//! machine (the integration tests have theirs in `tests/common`).

/// SplitMix64 from `seed`: its 64-bit outputs.
pub(crate) fn split_mix(seed: u64) -> impl FnMut() -> u64 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

/// Uniform draws in [a, b) from SplitMix64 from `seed` (53 bits of each output).
pub(crate) fn uniform(seed: u64) -> impl FnMut(f64, f64) -> f64 {
    let mut next = split_mix(seed);
    move |a, b| a + (b - a) * (next() >> 11) as f64 / (1u64 << 53) as f64
}
