//! A small seeded generator (SplitMix64) and normal deviates: deterministic across platforms and
//! dependency versions, which the bit-identical-output rule needs.

/// SplitMix64.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rng(pub u64);

impl Rng {
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn moments_and_determinism() {
        let mut r = Rng(42);
        let xs: Vec<f64> = (0..20000).map(|_| r.normal()).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(
            mean.abs() < 0.03 && (var - 1.0).abs() < 0.05,
            "{mean} {var}"
        );
        // determinism: the same seed gives the same deviates bit for bit, a copy taken
        // mid-stream continues the same way, another seed does not
        let bits = |mut r: Rng, n: usize| -> Vec<u64> {
            (0..n)
                .map(|k| match k % 3 {
                    0 => r.next_u64(),
                    1 => r.uniform().to_bits(),
                    _ => r.normal().to_bits(),
                })
                .collect()
        };
        let a = bits(Rng(42), 3000);
        assert!(
            a == bits(Rng(42), 3000),
            "the same seed gave other deviates"
        );
        let mut r = Rng(42);
        for _ in 0..1000 {
            r.normal();
        }
        let copy = r;
        assert!(
            bits(r, 100) == bits(copy, 100),
            "a copy continued otherwise"
        );
        assert!(
            a != bits(Rng(43), 3000),
            "another seed gave the same deviates"
        );
        // the same values everywhere: the deviates from state 0 follow from SplitMix64's
        // reference outputs (below) by the documented formulas alone, bit for bit
        let unit = |x: u64| (x >> 11) as f64 / (1u64 << 53) as f64;
        let (x0, x1) = (0xe220_a839_7b1d_cdafu64, 0x6e78_9e6a_a1b9_65f4u64);
        assert_eq!(Rng(0).uniform().to_bits(), unit(x0).to_bits());
        let u1 = 1.0 - unit(x0);
        let want = (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * unit(x1)).cos();
        assert_eq!(Rng(0).normal().to_bits(), want.to_bits());
    }

    #[test]
    fn splitmix64_known_answers() {
        // the reference sequence of SplitMix64 from state 0 (Vigna's splitmix64.c)
        let mut r = Rng(0);
        assert_eq!(r.next_u64(), 0xe220_a839_7b1d_cdaf);
        assert_eq!(r.next_u64(), 0x6e78_9e6a_a1b9_65f4);
        assert_eq!(r.next_u64(), 0x06c4_5d18_8009_454f);
        assert_eq!(r.next_u64(), 0xf88b_b8a8_724c_81ec);
    }
}
