//! Round scales (1, 2, 5 × 10ⁿ) for plot divisions and scale bars.

/// The value of the 1-2-5 series (0.1 … 50,000) nearest to `target`; ties go to the smaller.
pub fn round_1_2_5(target: f64) -> f64 {
    let mut best = 0.1;
    for exp in -1..5 {
        for base in [1.0, 2.0, 5.0] {
            let v = base * 10f64.powi(exp);
            if (v - target).abs() < (best - target).abs() {
                best = v;
            }
        }
    }
    best
}

/// The smallest value of the 1-2-5 series (0.1 … 50,000) at or above `target` (the largest
/// for a target beyond it).
pub fn round_up_1_2_5(target: f64) -> f64 {
    for exp in -1..5 {
        for base in [1.0, 2.0, 5.0] {
            let v = base * 10f64.powi(exp);
            if v >= target {
                return v;
            }
        }
    }
    50_000.0
}

#[cfg(test)]
mod tests {
    use super::{round_1_2_5, round_up_1_2_5};

    #[test]
    fn rounds_up_to_the_next_round_value() {
        assert_eq!(round_up_1_2_5(25.7), 50.0);
        assert_eq!(round_up_1_2_5(20.0), 20.0);
        assert_eq!(round_up_1_2_5(0.01), 0.1);
        assert_eq!(round_up_1_2_5(1e9), 50_000.0);
    }

    #[test]
    fn picks_the_nearest_round_value() {
        assert_eq!(round_1_2_5(3.2), 2.0);
        assert_eq!(round_1_2_5(3.6), 5.0);
        assert_eq!(round_1_2_5(0.01), 0.1);
        assert_eq!(round_1_2_5(1e9), 50_000.0);
        assert_eq!(round_1_2_5(140.0), 100.0);
        assert_eq!(round_1_2_5(1.5), 1.0);
    }
}
