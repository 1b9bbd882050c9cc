//! Seeded randomness that does not depend on thread count.
//!
//! Every random function in oac takes `&mut impl rand::Rng`; generators and
//! evaluations take a `seed: u64` and build their generator here. For parallel work
//! (rayon), each work item gets its own generator derived from `(seed, index)` with
//! [`item_rng`], so the numbers an item sees are the same however the items are
//! scheduled onto threads.
//!
//! ```
//! use oac_core::rng::{item_rng, rng_from_seed};
//! use rand::RngExt;
//!
//! let a: f64 = rng_from_seed(7).random();
//! let b: f64 = rng_from_seed(7).random();
//! assert_eq!(a, b);
//! // Item 3's stream is the same whether or not items 0..3 were drawn first.
//! let x: u64 = item_rng(7, 3).random();
//! assert_eq!(x, item_rng(7, 3).random::<u64>());
//! ```

use rand::SeedableRng;

/// The generator used throughout oac: ChaCha with 8 rounds (fast, portable, and
/// reproducible across platforms and crate versions).
pub type OacRng = rand_chacha::ChaCha8Rng;

/// A generator seeded from a `u64`.
pub fn rng_from_seed(seed: u64) -> OacRng {
    OacRng::seed_from_u64(seed)
}

/// The generator of work item `index` under `seed`.
///
/// All items of one `seed` share a ChaCha key derived from `seed` (but different from
/// the key of [`rng_from_seed`]`(seed)`, so no item repeats the base generator's
/// numbers), and item `index` uses ChaCha's 64-bit stream `index`: the streams of
/// different items never overlap, and item `i` draws the same numbers whatever
/// thread runs it.
pub fn item_rng(seed: u64, index: u64) -> OacRng {
    let mut rng = OacRng::seed_from_u64(splitmix64(seed ^ ITEM_KEY_TWEAK));
    rng.set_stream(index);
    rng
}

/// Separates the items' key from the base generator's key (an arbitrary odd constant).
const ITEM_KEY_TWEAK: u64 = 0xA076_1D64_78BD_642F;

/// A seed for work item `index` under `seed`, for nested generators that take a
/// `u64` seed themselves (a dataset generator calling a sub-generator, say).
///
/// Mixes both words with SplitMix64's finaliser, so neighbouring `(seed, index)`
/// pairs give unrelated seeds, and `item_seed(s, i) != s` in general.
pub fn item_seed(seed: u64, index: u64) -> u64 {
    splitmix64(splitmix64(seed) ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// SplitMix64's output function (Steele, Lea, Flood 2014).
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;
    use rayon::prelude::*;

    fn draw(seed: u64, n: usize) -> Vec<f64> {
        (0..n as u64)
            .into_par_iter()
            .map(|i| {
                let mut rng = item_rng(seed, i);
                (0..100).map(|_| rng.random::<f64>()).sum::<f64>()
            })
            .collect()
    }

    #[test]
    fn parallel_results_do_not_depend_on_thread_count() {
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let four = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap();
        let a = one.install(|| draw(42, 64));
        let b = four.install(|| draw(42, 64));
        assert_eq!(a, b);
        // Items draw different numbers from each other and from another seed.
        assert_ne!(a[0], a[1]);
        assert_ne!(a, four.install(|| draw(43, 64)));
    }

    #[test]
    fn item_streams_differ_from_the_base_stream_and_each_other() {
        let draw = |mut r: OacRng| -> Vec<u64> { (0..8).map(|_| r.random()).collect() };
        let base = draw(rng_from_seed(5));
        let items: Vec<_> = (0..16).map(|i| draw(item_rng(5, i))).collect();
        for (i, item) in items.iter().enumerate() {
            assert_ne!(item, &base, "item {i} repeats the base generator");
            for other in &items[i + 1..] {
                assert_ne!(item, other);
            }
        }
        // Reproducible.
        assert_eq!(draw(item_rng(5, 3)), items[3]);
    }

    #[test]
    fn item_seeds_are_distinct_for_nearby_inputs() {
        let mut seen = std::collections::HashSet::new();
        for s in 0..32 {
            for i in 0..32 {
                assert!(seen.insert(item_seed(s, i)), "collision at ({s}, {i})");
            }
        }
    }
}
