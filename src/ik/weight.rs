//! How much of a retarget's correction each frame gets: none far from the contact, all of it there,
//! rising before and easing out after, smoothly. A browser repeats a motion (a loop by itself, a
//! motion that plays once when the file's clock wraps), so the weight is read on the motion's cycle:
//! what rises before a contact at the start rises at the end of the cycle before, what eases out
//! after a contact at the end eases out over the start. No frame's weight steps, the wrap's included.

/// A weight over the fractions 0 to 1 of a motion's cycle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weight {
    /// Where the weight is 1 (a fraction of the cycle).
    pub contact: f64,
    /// How long it rises before the contact, and falls after it (fractions of the cycle).
    pub rise: f64,
    pub fall: f64,
    /// The correction stays after the contact until the last `fall` of the cycle, where it eases out
    /// so that the motion ends as it began (unless the contact is too late for that: then it eases out
    /// over the start, as without HOLD).
    pub hold: bool,
    /// Every frame gets all of it (a loop moved whole).
    pub whole: bool,
}

/// 0 to 1 with no slope at either end.
pub fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

impl Weight {
    /// The weight for a contact at `contact` whose limb sets off at `from` (both fractions), rising and
    /// falling over at least `shortest` of the cycle: as long as it rose it falls, over half the cycle
    /// at most.
    pub fn new(contact: f64, from: f64, shortest: f64, hold: bool, whole: bool) -> Weight {
        let shortest = shortest.clamp(1e-6, 0.5);
        let rise = (contact - from).max(shortest);
        let fall = rise.min(0.5).max(shortest);
        Weight { contact, rise, fall, hold, whole }
    }

    pub fn at(&self, f: f64) -> f64 {
        if self.whole {
            return 1.0;
        }
        let before = (self.contact - f).rem_euclid(1.0);
        let after = (f - self.contact).rem_euclid(1.0);
        let up = if before <= self.rise { smoothstep(1.0 - before / self.rise) } else { 0.0 };
        let release = 1.0 - self.fall;
        let down = if self.hold && self.contact <= release {
            if f < self.contact {
                0.0
            } else if f <= release {
                1.0
            } else {
                1.0 - smoothstep((f - release) / self.fall)
            }
        } else if after <= self.fall {
            1.0 - smoothstep(after / self.fall)
        } else {
            0.0
        };
        up.max(down)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn weights(w: &Weight) -> Vec<f64> {
        (0..=1000).map(|k| w.at(k as f64 / 1000.0)).collect()
    }

    /// No two neighbouring fractions a thousandth apart differ by more than the steepest a smoothstep
    /// over `span` allows, and the cycle closes.
    fn assert_smooth(w: &Weight) {
        let ws = weights(w);
        let steepest = 1.5 / w.rise.min(w.fall) / 1000.0 + 1e-9;
        for (k, p) in ws.windows(2).enumerate() {
            assert!((p[1] - p[0]).abs() <= steepest, "{w:?}: {} → {} at {k}", p[0], p[1]);
        }
        assert!((ws[0] - ws[1000]).abs() < 1e-9, "{w:?}: the cycle does not close: {} vs {}", ws[0], ws[1000]);
    }

    #[test]
    fn the_weight_is_one_at_the_contact_and_never_steps() {
        for contact in [0.0, 0.05, 0.22, 0.4, 0.6, 0.95, 1.0] {
            for from in [0.0, 0.1, contact * 0.5] {
                for hold in [false, true] {
                    let w = Weight::new(contact, from, 0.1, hold, false);
                    assert!((w.at(contact) - 1.0).abs() < 1e-12, "{w:?}");
                    assert_smooth(&w);
                }
            }
        }
    }

    #[test]
    fn a_contact_in_the_middle_leaves_the_ends_as_they_were() {
        let w = Weight::new(0.4, 0.1, 0.1, false, false);
        assert_eq!(w.at(0.0), 0.0);
        assert_eq!(w.at(0.1), 0.0);
        assert_eq!(w.at(1.0), 0.0);
        assert!(w.at(0.25) > 0.0 && w.at(0.25) < 1.0);
        // It eases out over as long as it rose.
        assert_eq!(w.at(0.7), 0.0);
        assert!(w.at(0.69) > 0.0);
    }

    #[test]
    fn hold_keeps_the_correction_to_the_last_stretch() {
        let w = Weight::new(0.4, 0.2, 0.1, true, false);
        assert_eq!(w.at(0.5), 1.0);
        assert_eq!(w.at(0.8), 1.0);
        assert!(w.at(0.9) < 1.0 && w.at(0.9) > 0.0);
        assert_eq!(w.at(1.0), 0.0);
    }

    #[test]
    fn a_contact_at_the_end_eases_out_over_the_start() {
        let w = Weight::new(1.0, 0.7, 0.1, false, false);
        assert_eq!(w.at(0.0), 1.0);
        assert!(w.at(0.1) < 1.0 && w.at(0.1) > 0.0);
        assert_eq!(w.at(0.5), 0.0);
    }
}
