//! The slow offset of a measured acceleration, found from the measured velocities alone.
//!
//! An accelerometer reads its DOF's acceleration plus an offset b: its own bias, and a g other
//! than the standard one the interface removes (9.81 against 9.80665 is 3.4 mm/s², local gravity
//! differs from standard by up to 0.03 m/s²). A filter that trusts the fast accelerations between
//! slow velocities carries b into its velocity, and the law holds the wrong velocity.
//!
//! Between two measured velocities the integral of the measured accelerations and the velocity's
//! change differ by b·Δt, whatever the vehicle did, so no model error enters: the samples
//! y = ∫a dt − v lie on a line y = y₀ + b·t. b is the slope of an exponentially weighted
//! least-squares line through them, shrunk towards 0 by its prior spread σ_b (the Bayesian
//! estimate with the velocity's noise σ_v), less twice the slope's standard error: the filter
//! integrates whatever error the offset has, so an offset is taken only as far as it stands out
//! of its own uncertainty; a noise-made one is worse than none. That error has two parts: the
//! velocities' scatter about the line (from its residuals), and the accelerometer's white noise,
//! whose integral wanders as a random walk and tilts a line over a span T by about
//! σ_a·√(1.2·Δt_a/T) (Δt_a the accelerometer's interval), which the residuals do not show.
//!
//! A velocity and an acceleration of one instant may reach the law one acceleration sample
//! apart; while the vehicle accelerates that puts a·Δt into y. So y is sampled only while the
//! vehicle does not accelerate (|a| below σ_v per 0.1 s): the integral across a manoeuvre
//! still counts, its ends do not.

/// The estimate of one DOF's acceleration offset. See the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationDrift {
    /// σ_b: the offset's spread before any measurement, m/s² (0: no estimate).
    prior_sd: f64,
    /// σ_v of a measured velocity.
    velocity_noise: f64,
    /// σ_a of a measured acceleration.
    acceleration_noise: f64,
    /// The interval between the two newest accelerations, s.
    acceleration_interval_s: f64,
    /// Time constant of the samples' weights, s.
    window_s: f64,
    clock_s: f64,
    /// ∫a dt up to the newest acceleration, and that acceleration with its time.
    integral: f64,
    newest: Option<(f64, f64)>,
    /// Time of the newest velocity sample; the sums below have their origin there.
    sampled_s: Option<f64>,
    sums: Sums,
    offset: f64,
}

/// Weighted sums of 1, t, t², y, t·y and y² over the samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Sums {
    w: f64,
    t: f64,
    tt: f64,
    y: f64,
    ty: f64,
    yy: f64,
}

impl Sums {
    /// Weights times `decay`, times measured from `shift` seconds later.
    fn age(&mut self, decay: f64, shift: f64) {
        let Self {
            w,
            t,
            tt,
            y,
            ty,
            yy,
        } = *self;
        *self = Self {
            w: decay * w,
            t: decay * (t - shift * w),
            tt: decay * (tt - 2.0 * shift * t + shift * shift * w),
            y: decay * y,
            ty: decay * (ty - shift * y),
            yy: decay * yy,
        };
    }

    /// The slope shrunk by `ridge` = σ_v²/σ_b² for the prior, less twice its standard error
    /// (the residuals' spread, at least σ_v, and `walk` = σ_a²·Δt_a of the accelerations'
    /// integral), towards 0.
    fn slope(&self, ridge: f64, velocity_noise: f64, walk: f64) -> f64 {
        if self.w <= 2.0 {
            return 0.0;
        }
        let spread = (self.tt - self.t * self.t / self.w).max(0.0) + ridge;
        let covariance = self.ty - self.t * self.y / self.w;
        let slope = covariance / spread;
        let residual = (self.yy - self.y * self.y / self.w - slope * covariance).max(0.0);
        let noise = (residual / (self.w - 2.0)).max(velocity_noise * velocity_noise);
        // A uniform span T has a variance of T²/12.
        let span = (12.0 * spread / self.w).sqrt().max(f64::EPSILON);
        let error = (noise / spread + 1.2 * walk / span).sqrt();
        slope.signum() * (slope.abs() - 2.0 * error).max(0.0)
    }
}

impl AccelerationDrift {
    pub fn new(prior_sd: f64, velocity_noise: f64, acceleration_noise: f64, window_s: f64) -> Self {
        Self {
            prior_sd,
            velocity_noise,
            acceleration_noise,
            acceleration_interval_s: 0.0,
            window_s,
            clock_s: 0.0,
            integral: 0.0,
            newest: None,
            sampled_s: None,
            sums: Sums::default(),
            offset: 0.0,
        }
    }

    /// The estimated offset, m/s²: what to take off each measured acceleration.
    pub fn offset(&self) -> f64 {
        self.offset
    }

    pub fn advance(&mut self, h: f64) {
        if h > 0.0 && h.is_finite() {
            self.clock_s += h;
        }
    }

    /// An acceleration measured now.
    pub fn acceleration(&mut self, a: f64) {
        if !(self.prior_sd > 0.0 && a.is_finite()) {
            return;
        }
        if let Some((t, last)) = self.newest {
            self.acceleration_interval_s = self.clock_s - t;
            self.integral += 0.5 * (a + last) * (self.clock_s - t);
        }
        self.newest = Some((self.clock_s, a));
    }

    /// A velocity measured now, while the vehicle's acceleration is `a`.
    pub fn velocity(&mut self, v: f64, a: f64) {
        let steady = a.abs() < self.velocity_noise / 0.1;
        if !(self.prior_sd > 0.0 && v.is_finite() && steady) {
            return;
        }
        let Some((t, a)) = self.newest else {
            return;
        };
        let y = self.integral + a * (self.clock_s - t) - v;
        if let Some(sampled) = self.sampled_s {
            let shift = self.clock_s - sampled;
            self.sums.age((-shift / self.window_s).exp(), shift);
        }
        self.sampled_s = Some(self.clock_s);
        self.sums.w += 1.0;
        self.sums.y += y;
        self.sums.yy += y * y;
        let ridge = (self.velocity_noise / self.prior_sd).powi(2);
        let walk = self.acceleration_noise.powi(2) * self.acceleration_interval_s;
        self.offset = self.sums.slope(ridge, self.velocity_noise, walk);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A vehicle stepped between 0 and 0.3 m/s every 4 s (first order, 0.3 s), read by an
    /// accelerometer with `offset` at 100 Hz and a velocity at 8 Hz with seeded noise that
    /// reaches the estimate one acceleration sample late.
    fn estimate(offset: f64, seconds: f64) -> f64 {
        let mut drift = AccelerationDrift::new(0.05, 0.005, 0.003, 10.0);
        let mut seed = 7_u64;
        let mut noise = move || {
            // Uniform on ±√3·σ: σ = 5 mm/s.
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * 3f64.sqrt() * 0.005
        };
        let (h, tau) = (0.01, 0.3);
        let (mut v, mut v_before) = (0.0, 0.0);
        for k in 0..(seconds / h) as usize {
            let target = if (k / 400) % 2 == 1 { 0.3 } else { 0.0 };
            let a = (target - v) / tau;
            drift.advance(if k == 0 { 0.0 } else { h });
            drift.acceleration(a + offset);
            if k % 12 == 0 {
                drift.velocity(v_before + noise(), a);
            }
            v_before = v;
            v += h * a;
        }
        drift.offset()
    }

    #[test]
    fn the_offset_is_found_while_the_vehicle_manoeuvres() {
        let found = estimate(0.0034, 28.5);
        assert!((found - 0.0034).abs() < 5e-4, "offset {found}");
        let none = estimate(0.0, 28.5);
        assert!(none.abs() < 5e-4, "offset {none} without one");
    }

    #[test]
    fn one_instant_says_nothing() {
        let mut drift = AccelerationDrift::new(0.05, 0.005, 0.003, 10.0);
        drift.acceleration(0.5);
        for v in [0.1, 0.3, -0.2] {
            drift.velocity(v, 0.0);
        }
        assert_eq!(drift.offset(), 0.0);
    }

    #[test]
    fn without_a_prior_nothing_is_estimated() {
        let mut drift = AccelerationDrift::new(0.0, 0.005, 0.02, 10.0);
        for _ in 0..100 {
            drift.advance(0.01);
            drift.acceleration(1.0);
            drift.velocity(0.0, 0.0);
        }
        assert_eq!(drift.offset(), 0.0);
    }
}
