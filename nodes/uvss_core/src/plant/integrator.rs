//! Fixed-step integration.

use nalgebra::SVector;

/// One classical Runge–Kutta (RK4) step of dx/dt = f(x) over `dt_s`, inputs held constant.
#[inline]
pub fn rk4<const N: usize>(
    x: &SVector<f64, N>,
    dt_s: f64,
    f: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
) -> SVector<f64, N> {
    let k1 = f(x);
    let k2 = f(&(x + k1 * (0.5 * dt_s)));
    let k3 = f(&(x + k2 * (0.5 * dt_s)));
    let k4 = f(&(x + k3 * dt_s));
    x + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt_s / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    #[test]
    fn exponential_decay_is_fourth_order() {
        // dx/dt = -x from 1 over 1 s: error shrinks ~16x when the step halves.
        let run = |n: usize| {
            let mut x = Vector1::new(1.0);
            for _ in 0..n {
                x = rk4(&x, 1.0 / n as f64, |x| -x);
            }
            (x[0] - (-1.0f64).exp()).abs()
        };
        let ratio = run(10) / run(20);
        assert!((14.0..18.0).contains(&ratio), "ratio {ratio}");
    }
}
