//! The sandbox's random numbers: the Rust twin of `shaders/sandbox/random.wgsl`
//! (`#import sandbox::random`). Each function gives the same bits as its WGSL namesake, so a
//! GPU simulation and its CPU reference draw the same numbers (tests/it/random.rs checks it on
//! the GPU). Stateless: a draw is a hash of what it is for (an index, a draw number, a step).

/// 2^32 divided by the golden ratio (`sandbox::common::GOLDEN`): its multiples spread evenly
/// over the 32-bit integers.
pub const GOLDEN: u32 = 0x9E37_79B9;

/// PCG's output permutation of one LCG step on a 32-bit state (Jarzynski and Olano, "Hash
/// Functions for GPU Rendering", 2020).
pub fn pcg(x: u32) -> u32 {
    let state = x.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// The top 24 bits of a hash as a number in [0, 1), exact in `f32`.
pub fn unit_float(h: u32) -> f32 {
    (h >> 8) as f32 / 16_777_216.0
}

/// Draw `k` (0 to 7) of item `id`: uniform in [0, 1). Items never share a draw.
pub fn random(id: u32, k: u32) -> f32 {
    unit_float(pcg(id.wrapping_mul(8).wrapping_add(k)))
}

/// Draw `k` (0 to 3) of item `id` at time step `step` of a run seeded with `seed`: uniform in
/// [0, 1), a fresh number every step.
pub fn random_step(seed: u32, id: u32, step: u32, k: u32) -> f32 {
    unit_float(pcg(
        pcg(id.wrapping_mul(4).wrapping_add(k) ^ seed).wrapping_add(step.wrapping_mul(GOLDEN))
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pcg_gives_the_reference_values() {
        // From an independent implementation (Python integers masked to 32 bits).
        assert_eq!(pcg(0), 129_708_002);
        assert_eq!(pcg(1), 2_831_084_092);
        assert_eq!(pcg(u32::MAX), 3_861_530_882);
        assert_eq!(pcg(12_345), 4_099_845_390);
    }

    #[test]
    fn unit_float_keeps_the_top_24_bits_in_zero_to_one() {
        assert_eq!(unit_float(0), 0.0);
        assert_eq!(unit_float(0xff), 0.0);
        assert_eq!(unit_float(0x100), 1.0 / 16_777_216.0);
        assert_eq!(unit_float(0x8000_0000), 0.5);
        let top = unit_float(u32::MAX);
        assert!(top < 1.0 && top == 1.0 - 1.0 / 16_777_216.0);
    }

    #[test]
    fn pcg_is_a_permutation_on_a_sample_and_flips_half_the_bits() {
        let n = 1 << 16;
        let mut seen: Vec<u32> = (0..n).map(pcg).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(
            seen.len(),
            n as usize,
            "no two inputs of the sample collide"
        );
        // Avalanche: changing one input bit changes about half the output bits.
        let flips: u32 = (0..4096u32)
            .flat_map(|x| (0..32).map(move |b| (pcg(x) ^ pcg(x ^ (1 << b))).count_ones()))
            .sum();
        let mean = flips as f64 / (4096.0 * 32.0);
        assert!((mean - 16.0).abs() < 0.5, "{mean} bits flip on average");
    }

    fn chi_square(draws: impl Iterator<Item = f32>, bins: usize) -> (f64, usize) {
        let mut counts = vec![0usize; bins];
        let mut n = 0;
        for x in draws {
            assert!((0.0..1.0).contains(&x), "{x} is out of [0, 1)");
            counts[(x * bins as f32) as usize] += 1;
            n += 1;
        }
        let expected = n as f64 / bins as f64;
        (
            counts
                .iter()
                .map(|&c| (c as f64 - expected).powi(2) / expected)
                .sum(),
            n,
        )
    }

    #[test]
    fn draws_are_uniform_and_their_mean_and_variance_match() {
        // 20 bins, 19 degrees of freedom: chi-square above 43.8 has a probability of 0.1 %.
        for k in 0..8 {
            let (chi, _) = chi_square((0..40_000).map(|i| random(i, k)), 20);
            assert!(chi < 43.8, "draw {k}: chi-square {chi}");
        }
        for (seed, step) in [(0, 0), (7, 1), (0xdead_beef, u32::MAX)] {
            let (chi, _) = chi_square((0..40_000).map(|i| random_step(seed, i, step, 0)), 20);
            assert!(chi < 43.8, "seed {seed} step {step}: chi-square {chi}");
        }
        let xs: Vec<f64> = (0..100_000).map(|i| random(i, 3) as f64).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 0.002, "variance {var}");
    }

    #[test]
    fn draws_of_neighbours_and_of_steps_do_not_correlate() {
        let corr = |a: &[f64], b: &[f64]| {
            let n = a.len() as f64;
            let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
            let cov: f64 = a
                .iter()
                .zip(b)
                .map(|(x, y)| (x - ma) * (y - mb))
                .sum::<f64>()
                / n;
            let (va, vb) = (
                a.iter().map(|x| (x - ma).powi(2)).sum::<f64>() / n,
                b.iter().map(|y| (y - mb).powi(2)).sum::<f64>() / n,
            );
            cov / (va * vb).sqrt()
        };
        let n = 20_000;
        let d0: Vec<f64> = (0..n).map(|i| random(i, 0) as f64).collect();
        let d1: Vec<f64> = (0..n).map(|i| random(i, 1) as f64).collect();
        let next: Vec<f64> = (1..=n).map(|i| random(i, 0) as f64).collect();
        let s0: Vec<f64> = (0..n).map(|i| random_step(5, i, 10, 0) as f64).collect();
        let s1: Vec<f64> = (0..n).map(|i| random_step(5, i, 11, 0) as f64).collect();
        for (what, c) in [
            ("draws 0 and 1", corr(&d0, &d1)),
            ("neighbours", corr(&d0, &next)),
            ("steps", corr(&s0, &s1)),
        ] {
            assert!(c.abs() < 0.03, "{what}: correlation {c}");
        }
    }

    #[test]
    fn the_seed_and_the_step_change_every_draw() {
        let same = |f: &dyn Fn(u32) -> f32, g: &dyn Fn(u32) -> f32| {
            (0..1000).filter(|&i| f(i) == g(i)).count()
        };
        assert!(same(&|i| random_step(1, i, 0, 0), &|i| random_step(2, i, 0, 0)) < 5);
        assert!(same(&|i| random_step(1, i, 0, 0), &|i| random_step(1, i, 1, 0)) < 5);
        assert!(same(&|i| random_step(1, i, 0, 0), &|i| random_step(1, i, 0, 1)) < 5);
        // Draw k of item id and draw 0 of item id + k / 8 are different inputs of the hash.
        assert_ne!(random(0, 1), random(1, 0));
    }
}
