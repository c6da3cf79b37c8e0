//! The plant a [`super::Predictor`] runs, identified online: θ = (m, d₁, d₂, f) by recursive
//! least squares on τ = m·a + d₁·v + d₂·v|v| + f (or its integral over a window), starting from
//! the description's values, and how much of the estimate's spread the residuals bear out.
//!
//! The predictor's process noise carries the uncertainty of m (m·Δa = Δτ − …): the less sure m
//! is, the more each measurement moves (v, a), and the more of its noise reaches s. The
//! covariance P starts at the description's spread (half of each value) and shrinks only as
//! fast as the residual σ it is given allows, a modelling allowance above the measurements' own
//! noise; so on a DOF its description gets right, P keeps saying m is uncertain long after the
//! residuals show it is not. The residuals are the evidence: were θ's error spread as k·P, a
//! residual's square would exceed its measurement noise's by k·φᵀPφ on average. The predictor
//! uses k·P_m, k estimated over the samples the identification remembers, each weighed by m's
//! share of its spread, and kept within [0, 1]: a model the residuals do not contradict is
//! trusted, one they do keeps its spread. The evidence is of measured values (not the
//! filter's estimates, which a trusted model makes agree with itself).

use super::predictor::PredictorParams;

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

/// Σ w·(r² − σ_meas²) and Σ w·φᵀPφ, w the share of m in φᵀPφ, both forgotten as the estimate
/// forgets its samples.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct Evidence {
    unexplained: f64,
    spread: f64,
}

impl Evidence {
    /// k = Σ (r² − σ_meas²) / Σ φᵀPφ within [0, 1]; 1 (the whole spread) before any sample.
    fn share(&self) -> f64 {
        let k = self.unexplained / self.spread;
        if k.is_finite() {
            k.clamp(0.0, 1.0)
        } else {
            1.0
        }
    }
}

impl Identification {
    /// Starting from the description's m, d₁ and d₂ (f = 0).
    pub(super) fn new(params: &PredictorParams) -> Self {
        let m = params.inertia;
        // The drag's prior spread: the description's value, or what stops a DOF of this mass
        // from 1 m/s in about a second where the description has none.
        let d_scale = (params.linear_drag + params.quadratic_drag).max(0.5 * m);
        let force = params.actuator_gain.max(d_scale);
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
            theta: [m, params.linear_drag, params.quadratic_drag, 0.0],
            p,
            prior_trace: prior.iter().sum(),
            nominal: [m, params.linear_drag, params.quadratic_drag],
            evidence: Evidence::default(),
        }
    }

    /// The estimate (m, d₁, d₂, f).
    pub(super) fn theta(&self) -> [f64; 4] {
        self.theta
    }

    /// The variance of m as far as the residuals bear it out.
    pub(super) fn inertia_variance(&self) -> f64 {
        self.p[0][0] * self.evidence.share()
    }

    /// P·φ and φᵀPφ.
    fn spread(&self, phi: &[f64; 4]) -> ([f64; 4], f64) {
        let mut p_phi = [0.0; 4];
        for (i, out) in p_phi.iter_mut().enumerate() {
            *out = (0..4).map(|j| self.p[i][j] * phi[j]).sum();
        }
        (p_phi, (0..4).map(|i| phi[i] * p_phi[i]).sum())
    }

    fn residual(&self, phi: &[f64; 4], target: f64) -> f64 {
        target - (0..4).map(|i| self.theta[i] * phi[i]).sum::<f64>()
    }

    /// Evidence from measured values: `target` = θ·φ up to the measurements' own noise
    /// `sigma_measured`. Taken before the [`Self::update`] of the same message, so that the
    /// residual is a prediction's.
    pub(super) fn weigh(
        &mut self,
        phi: [f64; 4],
        target: f64,
        forgetting: f64,
        sigma_measured: f64,
    ) {
        let (_, spread) = self.spread(&phi);
        let unexplained = self.residual(&phi, target).powi(2) - sigma_measured.powi(2);
        // Weighed by m's share of the spread: a sample of a DOF at rest (a ≈ 0) tells of the
        // bias and the drag, not of m.
        let weight = (phi[0] * phi[0] * self.p[0][0] / spread).clamp(0.0, 1.0);
        if weight.is_finite() && unexplained.is_finite() {
            let e = &mut self.evidence;
            e.unexplained = forgetting * e.unexplained + weight * unexplained;
            e.spread = forgetting * e.spread + weight * spread;
        }
    }

    /// One regression sample: `target` = θ·φ with residual σ `sigma_residual`.
    pub(super) fn update(
        &mut self,
        phi: [f64; 4],
        target: f64,
        forgetting: f64,
        sigma_residual: f64,
    ) {
        let (p_phi, spread) = self.spread(&phi);
        let denom = forgetting * sigma_residual * sigma_residual + spread;
        if !(denom.is_finite() && denom > 0.0) {
            return;
        }
        let residual = self.residual(&phi, target);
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

    /// The share of m's variance the residuals bear out after the eight 0.1 s windows of a step
    /// of a 17 kg·m² DOF (d₁ = 4, velocities of 2 mm/s noise), identified from a description of
    /// inertia `described`.
    fn share_after_a_step(described: f64, seed: u64) -> f64 {
        let (m, d1) = (17.0, 4.0);
        let sigma = m * std::f64::consts::SQRT_2 * 0.002;
        let mut id = Identification::new(&PredictorParams {
            inertia: described,
            linear_drag: d1,
            quadratic_drag: 0.0,
            actuator_gain: 1.0,
            ..PredictorParams::default()
        });
        let mut rng = Rng::new(seed);
        for k in 0..8 {
            // Δv, ∫v, ∫v|v| and T of a window; ∫τ with the velocity's noise times m.
            let (dv, v) = (0.05 - 0.005 * k as f64, 0.03 * k as f64);
            let phi = [dv, 0.1 * v, 0.1 * v * v, 0.1];
            let target = m * dv + d1 * 0.1 * v + gaussian(&mut rng, sigma);
            id.weigh(phi, target, 0.995, sigma);
            id.update(phi, target, 0.995, 0.1_f64.hypot(sigma));
        }
        id.inertia_variance() / id.p[0][0]
    }

    fn median(mut x: Vec<f64>) -> f64 {
        x.sort_by(f64::total_cmp);
        x[x.len() / 2]
    }

    #[test]
    fn residuals_within_the_noise_trust_the_model() {
        let shares: Vec<f64> = (1..=32)
            .map(|seed| share_after_a_step(17.0, seed))
            .collect();
        let m = median(shares.clone());
        assert!(m < 0.1, "median share of m's variance kept {m}: {shares:?}");
    }

    #[test]
    fn residuals_of_a_wrong_mass_keep_its_spread() {
        // 8 against 17: the first windows' residuals are the mass's error.
        let shares: Vec<f64> = (1..=32).map(|seed| share_after_a_step(8.0, seed)).collect();
        let worst = shares.iter().copied().fold(1.0, f64::min);
        assert!(
            worst > 0.9,
            "share of m's variance kept down to {worst}: {shares:?}"
        );
    }
}
