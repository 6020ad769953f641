//! Small summary statistics shared by the LLM client's batch summaries and the traces.

/// Nearest-rank percentile `q` (in [0, 1]) of `sorted` values; `None` when empty.
///
/// The rank is ⌈q·n⌉ clamped to 1..=n, so q = 0 gives the minimum and q = 1 the maximum.
pub fn percentile<T: Copy>(sorted: &[T], q: f64) -> Option<T> {
    if sorted.is_empty() {
        return None;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    Some(sorted[rank - 1])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_on_integers_and_floats() {
        let v: Vec<u32> = (1..=20).collect();
        assert_eq!(percentile(&v, 0.5), Some(10));
        assert_eq!(percentile(&v, 0.95), Some(19));
        assert_eq!(percentile(&v, 0.0), Some(1));
        assert_eq!(percentile(&v, 1.0), Some(20));
        assert_eq!(percentile(&[2.5_f64], 0.5), Some(2.5));
        assert_eq!(percentile::<f64>(&[], 0.5), None);
        let ms: Vec<std::time::Duration> = (1..=20).map(std::time::Duration::from_millis).collect();
        assert_eq!(
            percentile(&ms, 0.95),
            Some(std::time::Duration::from_millis(19))
        );
    }
}
