//! Physically possible motion: the check every reader of poses applies, so that one corrupt
//! number in a log (a decimal point lost, `2.546269` read as `23546269`) is a skipped line,
//! not a robot that moved 23,000 km in half a second.

use serde::{Deserialize, Serialize};

/// The fastest motion a pose stream may show.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MotionLimits {
    /// Highest speed, metres per second.
    pub max_speed_m_s: f64,
    /// Highest turn rate, radians per second.
    pub max_turn_rate_rad_s: f64,
}

impl Default for MotionLimits {
    /// Generous for indoor robots: 5 m/s and a full turn a second.
    fn default() -> Self {
        MotionLimits {
            max_speed_m_s: 5.0,
            max_turn_rate_rad_s: std::f64::consts::TAU,
        }
    }
}

/// Steps between samples closer in time than this count as this long: logged timestamps
/// jitter by tens of milliseconds, and two messages may carry the same one.
pub const MIN_INTERVAL_S: f64 = 0.1;

/// One sample of a pose stream: its time, position and heading (or rotation angle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    /// Seconds.
    pub timestamp_s: f64,
    /// Metres.
    pub position_m: [f64; 3],
    /// The orientation, as a unit quaternion `[w, x, y, z]` (a planar heading `theta` is
    /// `[cos(theta/2), 0, 0, sin(theta/2)]`).
    pub orientation: [f64; 4],
}

impl PoseSample {
    /// A planar pose at height 0.
    pub fn planar(timestamp_s: f64, x: f64, y: f64, theta: f64) -> PoseSample {
        let half = 0.5 * theta;
        PoseSample {
            timestamp_s,
            position_m: [x, y, 0.0],
            orientation: [half.cos(), 0.0, 0.0, half.sin()],
        }
    }

    fn is_finite(&self) -> bool {
        self.timestamp_s.is_finite()
            && self.position_m.iter().all(|v| v.is_finite())
            && self.orientation.iter().all(|v| v.is_finite())
    }
}

/// How a step from one sample to another exceeds the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Excess {
    /// Distance moved, metres.
    pub distance_m: f64,
    /// Angle turned, radians.
    pub turn_rad: f64,
    /// Time between the two samples (at least [`MIN_INTERVAL_S`]), seconds.
    pub interval_s: f64,
}

impl MotionLimits {
    /// `None` when the step from `a` to `b` is physically possible, else what it took.
    pub fn excess(&self, a: &PoseSample, b: &PoseSample) -> Option<Excess> {
        let interval_s = (b.timestamp_s - a.timestamp_s).abs().max(MIN_INTERVAL_S);
        let distance_m = a
            .position_m
            .iter()
            .zip(&b.position_m)
            .map(|(p, q)| (q - p) * (q - p))
            .sum::<f64>()
            .sqrt();
        let turn_rad = rotation_between(&a.orientation, &b.orientation);
        let possible = distance_m <= self.max_speed_m_s * interval_s
            && turn_rad <= self.max_turn_rate_rad_s * interval_s;
        (!possible).then_some(Excess {
            distance_m,
            turn_rad,
            interval_s,
        })
    }

    /// An error message unless both limits are positive numbers.
    pub fn check(&self) -> Result<(), String> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if ok(self.max_speed_m_s) && ok(self.max_turn_rate_rad_s) {
            Ok(())
        } else {
            Err(format!(
                "the motion limits must be positive: max speed {} m/s, max turn rate {} rad/s",
                self.max_speed_m_s, self.max_turn_rate_rad_s
            ))
        }
    }
}

/// The angle of the rotation from one unit quaternion to another, radians in `[0, pi]`.
fn rotation_between(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let norm = |q: &[f64; 4]| q.iter().map(|v| v * v).sum::<f64>().sqrt();
    let dot: f64 = a.iter().zip(b).map(|(p, q)| p * q).sum();
    let cos_half = (dot.abs() / (norm(a) * norm(b))).min(1.0);
    2.0 * cos_half.acos()
}

/// A sample of a stream judged impossible, and why.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Implausible {
    /// Its index in the stream.
    pub index: usize,
    /// The accepted sample it was compared with, if any.
    pub reference: Option<usize>,
    /// The step from that sample; `None` when the sample itself is not finite.
    pub excess: Option<Excess>,
}

impl Implausible {
    /// What was wrong, for a warning, as a predicate of the pose ("moves 3 km and turns ...");
    /// `line_of` gives a sample's line in its file.
    pub fn describe(&self, line_of: impl Fn(usize) -> usize) -> String {
        match (self.excess, self.reference) {
            (Some(e), Some(r)) => format!(
                "moves {} and turns {:.2} rad in {:.2} s from line {}: not a possible motion",
                distance(e.distance_m),
                e.turn_rad,
                e.interval_s,
                line_of(r)
            ),
            (Some(e), None) => format!(
                "moves {} and turns {:.2} rad in {:.2} s to the next pose, which the \
                 poses after it confirm: not a possible motion",
                distance(e.distance_m),
                e.turn_rad,
                e.interval_s
            ),
            (None, _) => "or its time stamp is not a finite number".to_string(),
        }
    }
}

fn distance(m: f64) -> String {
    if m >= 1e4 {
        format!("{:.0} km", m / 1e3)
    } else {
        format!("{m:.2} m")
    }
}

/// The samples of a stream (in file order) that no robot within `limits` could have logged.
///
/// A sample is judged against the last accepted one. A step beyond the limits drops the
/// sample, unless the next sample continues from it and not from the accepted one: then the
/// stream really jumped (an odometry reset, two logs joined) and the sample starts the new
/// stretch. The first sample must be confirmed by the second; a first sample the following
/// ones disagree with is dropped. So one corrupt number costs one sample, whatever its place.
pub fn implausible_samples(samples: &[PoseSample], limits: &MotionLimits) -> Vec<Implausible> {
    let mut out = Vec::new();
    let finite: Vec<bool> = samples.iter().map(PoseSample::is_finite).collect();
    let ok = |a: usize, b: usize| limits.excess(&samples[a], &samples[b]).is_none();
    let mut reference: Option<usize> = None;
    for i in 0..samples.len() {
        if !finite[i] {
            out.push(Implausible {
                index: i,
                reference,
                excess: None,
            });
            continue;
        }
        let next = (i + 1..samples.len()).find(|&j| finite[j]);
        match reference {
            None => {
                // The first: kept when the next agrees with it, or when the one after the
                // next disagrees with the next as well (nothing tells which is wrong).
                let confirmed = match next {
                    None => true,
                    Some(n) => {
                        let after = (n + 1..samples.len()).find(|&j| finite[j]);
                        ok(i, n) || after.is_none_or(|a| !ok(n, a))
                    }
                };
                if confirmed {
                    reference = Some(i);
                } else {
                    out.push(Implausible {
                        index: i,
                        reference: None,
                        excess: next.and_then(|n| limits.excess(&samples[i], &samples[n])),
                    });
                }
            }
            Some(r) => match limits.excess(&samples[r], &samples[i]) {
                None => reference = Some(i),
                Some(excess) => {
                    let jumped = next.is_some_and(|n| ok(i, n) && !ok(r, n));
                    if jumped {
                        reference = Some(i);
                    } else {
                        out.push(Implausible {
                            index: i,
                            reference: Some(r),
                            excess: Some(excess),
                        });
                    }
                }
            },
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A robot driving along x at 1 m/s, a sample every 0.5 s.
    fn drive(n: usize) -> Vec<PoseSample> {
        (0..n)
            .map(|i| PoseSample::planar(i as f64 * 0.5, i as f64 * 0.5, 2.5, 0.1))
            .collect()
    }

    fn dropped(samples: &[PoseSample]) -> Vec<usize> {
        implausible_samples(samples, &MotionLimits::default())
            .iter()
            .map(|d| d.index)
            .collect()
    }

    #[test]
    fn a_smooth_drive_keeps_every_sample() {
        assert!(dropped(&drive(50)).is_empty());
    }

    #[test]
    fn one_corrupt_sample_anywhere_is_dropped_alone() {
        for k in [0, 1, 10, 48, 49] {
            let mut s = drive(50);
            s[k].position_m[1] = 23_546_269.0;
            assert_eq!(dropped(&s), vec![k], "corrupt sample {k}");
        }
    }

    #[test]
    fn a_jump_the_next_samples_confirm_starts_a_new_stretch() {
        let mut s = drive(20);
        for p in &mut s[10..] {
            p.position_m[0] += 500.0;
        }
        assert!(dropped(&s).is_empty());
    }

    #[test]
    fn a_turn_too_fast_is_dropped() {
        let mut s = drive(10);
        s[5] = PoseSample::planar(s[5].timestamp_s, s[5].position_m[0], 2.5, 0.1 + 3.1);
        // 3.1 rad in 0.5 s is under 2 pi rad/s; in 0.1 s it is not.
        assert!(dropped(&s).is_empty());
        let mut fast = drive(10);
        for (i, p) in fast.iter_mut().enumerate() {
            *p = PoseSample::planar(i as f64 * 0.05, i as f64 * 0.05, 2.5, 0.1);
        }
        fast[5] = PoseSample::planar(0.25, 0.25, 2.5, 0.1 + 3.1);
        assert_eq!(dropped(&fast), vec![5]);
    }

    #[test]
    fn samples_at_one_time_may_differ_a_little() {
        let s = vec![
            PoseSample::planar(1.0, 0.0, 0.0, 0.0),
            PoseSample::planar(1.0, 0.3, 0.0, 0.0),
            PoseSample::planar(1.0, 0.2, 0.0, 0.0),
        ];
        assert!(dropped(&s).is_empty());
    }

    #[test]
    fn non_finite_samples_are_dropped_and_skipped_over() {
        let mut s = drive(10);
        s[3].timestamp_s = f64::NAN;
        s[6].position_m[0] = f64::INFINITY;
        assert_eq!(dropped(&s), vec![3, 6]);
    }

    #[test]
    fn the_message_names_the_reference_line() {
        let mut s = drive(5);
        s[2].position_m[1] = 23_546_269.0;
        let d = implausible_samples(&s, &MotionLimits::default());
        let text = d[0].describe(|i| 100 + i);
        assert!(text.contains("23546 km"), "{text}");
        assert!(text.contains("from line 101"), "{text}");
    }
}
