//! Task metrics of the thesis: full crank revolutions in the turning direction (§2.3.3: 10),
//! door open–close cycles covering an angle range (8–138°, §2.3.4.1: 30) and drawer cycles covering
//! a length (0.36 m, §2.4.3.1).
//!
//! Revolutions: `⌊max_t d (s(t) − s(0)) / 2π⌋` on the unwrapped angle, d = ±1. Range cycles: a
//! cycle is counted each time the signal, having been at or below `low`, reaches `high` and comes
//! back to `low` (hysteresis, so noise near a threshold cannot count twice). Excursion cycles: the
//! same with thresholds relative to the running extremes, for a length L: out when
//! `x − min ≥ L`, back when `max − x ≥ L`.

/// Full revolutions of an unwrapped angle (rad) in direction `direction` (±1).
pub fn crank_revolutions(angle: &[f64], direction: f64) -> usize {
    let Some(&s0) = angle.first() else { return 0 };
    let d = if direction < 0.0 { -1.0 } else { 1.0 };
    let best = angle.iter().map(|s| d * (s - s0)).fold(0.0, f64::max);
    (best / std::f64::consts::TAU).floor() as usize
}

/// Cycles low → high → low of `signal` (e.g. door angle in rad, thresholds 8° and 138°).
pub fn range_cycles(signal: &[f64], low: f64, high: f64) -> usize {
    let (mut armed, mut up, mut cycles) = (false, false, 0);
    for &x in signal {
        if !armed && x <= low {
            armed = true;
        } else if armed && !up && x >= high {
            up = true;
        } else if up && x <= low {
            cycles += 1;
            up = false;
        }
    }
    cycles
}

/// Out-and-back excursions of at least `length` (e.g. drawer displacement, 0.36 m).
pub fn excursion_cycles(signal: &[f64], length: f64) -> usize {
    let Some(&first) = signal.first() else { return 0 };
    let (mut min, mut max, mut out, mut cycles) = (first, first, false, 0);
    for &x in signal {
        if !out {
            min = min.min(x);
            if x - min >= length {
                out = true;
                max = x;
            }
        } else {
            max = max.max(x);
            if max - x >= length {
                cycles += 1;
                out = false;
                min = x;
            }
        }
    }
    cycles
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn revolutions_count_only_full_turns_in_the_turning_direction() {
        let angle: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.0205).collect(); // 20.5 rad
        assert_eq!(crank_revolutions(&angle, 1.0), 3); // 20.5 / 2π = 3.26
        assert_eq!(crank_revolutions(&angle, -1.0), 0);
    }

    #[test]
    fn door_cycles_need_the_whole_range() {
        let deg = |d: f64| d.to_radians();
        let full: Vec<f64> = [0.0, 70.0, 140.0, 70.0, 5.0, 139.0, 7.0].iter().map(|d| deg(*d)).collect();
        assert_eq!(range_cycles(&full, deg(8.0), deg(138.0)), 2);
        let short: Vec<f64> = [0.0, 137.0, 0.0].iter().map(|d| deg(*d)).collect();
        assert_eq!(range_cycles(&short, deg(8.0), deg(138.0)), 0);
    }

    #[test]
    fn drawer_cycles_need_the_length_each_way() {
        assert_eq!(excursion_cycles(&[0.0, 0.2, 0.4, 0.1, 0.0, 0.37, 0.0], 0.36), 2);
        assert_eq!(excursion_cycles(&[0.0, 0.35, 0.0], 0.36), 0);
    }
}
