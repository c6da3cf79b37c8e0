//! The hysteresis relay g(s) of the paper's control law.

/// Relay g(s) with a hysteresis loop of half-width Δs.
///
/// g becomes +1 when s > Δs, −1 when s < −Δs and otherwise holds its last value. It is 0 until
/// the first time s leaves the band, so a vehicle at rest on its setpoint is not pushed either way.
/// With the signs of the law (e = v_d − v), g = +1 drives s down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Relay {
    /// Δs: half-width of the hysteresis band, in the units of s (those of de/dt).
    delta_s: f64,
    g: i8,
}

impl Relay {
    pub fn new(delta_s: f64) -> Self {
        Self { delta_s, g: 0 }
    }

    /// Current output g: −1, +1, or 0 before the first switch.
    pub fn output(&self) -> i8 {
        self.g
    }

    pub fn delta_s(&self) -> f64 {
        self.delta_s
    }

    pub fn set_delta_s(&mut self, delta_s: f64) {
        self.delta_s = delta_s;
    }

    /// Feed the current s and return the new g.
    pub fn update(&mut self, s: f64) -> i8 {
        if s > self.delta_s {
            self.g = 1;
        } else if s < -self.delta_s {
            self.g = -1;
        }
        self.g
    }

    /// The threshold whose crossing made the relay take the value `g`.
    pub fn threshold_for(&self, g: i8) -> f64 {
        if g > 0 {
            self.delta_s
        } else {
            -self.delta_s
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_inside_the_band_and_switches_outside() {
        // Given a relay of half-width 0.1
        let mut r = Relay::new(0.1);
        // then it stays 0 until s leaves the band for the first time
        assert_eq!(r.update(0.05), 0);
        assert_eq!(r.update(-0.09), 0);
        // and switches only past the band's edges, holding inside it
        assert_eq!(r.update(0.11), 1);
        assert_eq!(r.update(0.0), 1);
        assert_eq!(r.update(-0.1), 1, "the edge itself does not switch");
        assert_eq!(r.update(-0.1001), -1);
        assert_eq!(r.update(0.09), -1);
        assert_eq!(r.update(0.1001), 1);
    }

    #[test]
    fn thresholds() {
        let r = Relay::new(0.01);
        assert_eq!(r.threshold_for(1), 0.01);
        assert_eq!(r.threshold_for(-1), -0.01);
    }
}
