//! The plant a [`super::Predictor`] runs, identified online: θ = (m, d₁, d₂, f) by recursive
//! least squares on τ = m·a + d₁·v + d₂·v|v| + f (or its integral over a window), starting from
//! the description's values, and how much of the estimate's spread the residuals bear out.
//!
//! The predictor's process noise carries the uncertainty of m (m·Δa = Δτ − …): the less sure m
//! is, the more a measurement moves (v, a), and the more of its noise reaches s. The covariance P
//! starts at the description's spread (half of each value) and shrinks only as fast as the
//! residual σ it is given allows, a modelling allowance above the measurements' own noise. On a
//! DOF its description gets right, P still says m is known to 10 % after a step (the Shoebox's
//! yaw, m within 1 %), and the filter that trusts the model so little lets the gyro's noise
//! cut the law's switching cycles. So each residual r is also evidence: of r², the part the
//! measurement's own noise does not explain, against φᵀPφ, what the spread predicts. Its running
//! mean scales the P_m the predictor uses (never above P_m itself): a model the residuals do not
//! contradict is trusted; one they do (the paper's heavy vehicle on the light description,
//! r ≈ m·Δv/2) keeps its whole spread.

/// θ = (m, d₁, d₂, f), its covariance, and the evidence for that covariance.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Identification {
    theta: [f64; 4],
    p: [[f64; 4]; 4],
    prior_trace: f64,
    /// The description's values: the estimate is kept within a factor of four of them.
    nominal: [f64; 3],
    evidence: Evidence,
}

/// Running mean of min(1, (r² − σ_meas²)⁺ / φᵀPφ): the share of P's spread the residuals show.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Evidence {
    mean: f64,
    weight: f64,
}

impl Evidence {
    /// Samples the mean remembers: a step's identification windows are a few to tens.
    const MEMORY: f64 = 20.0;
    /// The prior (the whole spread is real) counts as this many samples: the first residual all
    /// but replaces it, so a model the first step confirms is trusted from then on.
    const PRIOR_WEIGHT: f64 = 0.01;

    fn new() -> Self {
        Self {
            mean: 1.0,
            weight: Self::PRIOR_WEIGHT,
        }
    }

    fn add(&mut self, sample: f64) {
        let w = self.weight;
        self.mean = (w * self.mean + sample) / (w + 1.0);
        self.weight = (w + 1.0).min(Self::MEMORY);
    }
}

impl Identification {
    /// Starting from the description's m, d₁ and d₂ (f = 0), for an actuator of gain `gain`.
    pub(super) fn new(inertia: f64, linear_drag: f64, quadratic_drag: f64, gain: f64) -> Self {
        let m = inertia;
        // The drag's prior spread: the description's value, or what stops a DOF of this mass
        // from 1 m/s in about a second where the description has none.
        let d_scale = (linear_drag + quadratic_drag).max(0.5 * m);
        let force = gain.max(d_scale);
        let prior = [
            (0.5 * m).powi(2),
            (0.5 * d_scale).powi(2),
            (0.5 * d_scale).powi(2),
            (0.05 * force).powi(2),
        ];
        let mut p = [[0.0; 4]; 4];
        for (i, row) in p.iter_mut().enumerate() {
            row[i] = prior[i];
        }
        Self {
            theta: [m, linear_drag, quadratic_drag, 0.0],
            p,
            prior_trace: prior.iter().sum(),
            nominal: [m, linear_drag, quadratic_drag],
            evidence: Evidence::new(),
        }
    }

    /// The estimate (m, d₁, d₂, f).
    pub(super) fn theta(&self) -> [f64; 4] {
        self.theta
    }

    /// The variance of m as far as the residuals bear it out.
    pub(super) fn inertia_variance(&self) -> f64 {
        self.p[0][0] * self.evidence.mean
    }

    /// One regression sample: `target` = θ·φ with residual σ `noise`, of which `measured` is the
    /// measurements' own noise (the rest is what the model may miss).
    pub(super) fn update(
        &mut self,
        phi: [f64; 4],
        target: f64,
        forgetting: f64,
        noise: f64,
        measured: f64,
    ) {
        let mut p_phi = [0.0; 4];
        for (i, out) in p_phi.iter_mut().enumerate() {
            *out = (0..4).map(|j| self.p[i][j] * phi[j]).sum();
        }
        let spread = (0..4).map(|i| phi[i] * p_phi[i]).sum::<f64>();
        let denom = forgetting * noise * noise + spread;
        if !(denom.is_finite() && denom > 0.0) {
            return;
        }
        let residual = target - (0..4).map(|i| self.theta[i] * phi[i]).sum::<f64>();
        if spread > 0.0 {
            let unexplained = (residual * residual - measured * measured).max(0.0);
            self.evidence.add((unexplained / spread).min(1.0));
        }
        for (i, th) in self.theta.iter_mut().enumerate() {
            *th += p_phi[i] / denom * residual;
        }
        let mut trace = 0.0;
        for i in 0..4 {
            for j in 0..4 {
                self.p[i][j] = (self.p[i][j] - p_phi[i] * p_phi[j] / denom) / forgetting;
            }
            trace += self.p[i][i];
        }
        if trace > self.prior_trace {
            let k = self.prior_trace / trace;
            self.p.iter_mut().flatten().for_each(|x| *x *= k);
        }
        let [m, d1, d2] = self.nominal;
        self.theta[0] = self.theta[0].clamp(0.25 * m, 4.0 * m);
        self.theta[1] = self.theta[1].clamp(0.0, 4.0 * d1.max(0.25 * m));
        self.theta[2] = self.theta[2].clamp(0.0, 4.0 * d2.max(0.25 * m));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use crate::sim::sensing::gaussian;

    /// Windows of a 17 kg·m² DOF (d₁ = 4) accelerating from rest, identified from a description
    /// of inertia `described`; returns the share of m's variance the residuals bear out.
    fn evidence_after_a_step(described: f64) -> f64 {
        let (m, d1, noise) = (17.0, 4.0, 0.05);
        let mut id = Identification::new(described, d1, 0.0, 1.0);
        let mut rng = Rng::new(5);
        for k in 0..8 {
            // Δv, ∫v, ∫v|v| and T of a 0.1 s window; ∫τ with the velocity's noise times m.
            let (dv, v) = (0.05 - 0.005 * k as f64, 0.03 * k as f64);
            let phi = [dv, 0.1 * v, 0.1 * v * v, 0.1];
            let target = m * dv + d1 * 0.1 * v + gaussian(&mut rng, noise);
            id.update(phi, target, 0.995, 0.11, noise);
        }
        id.inertia_variance() / id.p[0][0]
    }

    #[test]
    fn residuals_within_the_noise_trust_the_model() {
        let share = evidence_after_a_step(17.0);
        assert!(share < 0.25, "share of m's variance kept: {share}");
    }

    #[test]
    fn residuals_of_a_wrong_mass_keep_its_spread() {
        let share = evidence_after_a_step(8.0);
        assert!(share > 0.4, "share of m's variance kept: {share}");
    }
}
