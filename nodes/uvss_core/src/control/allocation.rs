//! Thruster allocation: from the body wrench the velocity controllers command to one thrust per
//! thruster, through the pseudo-inverse of the thrust allocation matrix (TAM: row per DOF,
//! column per thruster, the body force or torque of one newton of that thruster's thrust).
//! Thrusts beyond a thruster's limits are not clipped one by one, which would bend the wrench's
//! direction, but scaled all together, so that the wrench delivered is the commanded one shrunk.

use nalgebra::{DMatrix, DVector};

use crate::plant::DOF_NAMES;

/// Why a TAM or its limits cannot allocate.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AllocationError {
    #[error("the TAM's {dof} row has {got} entries, the other rows {expected}")]
    RowLength {
        dof: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("the TAM has no thrusters")]
    NoThrusters,
    #[error("the TAM has a non-finite entry in its {0} row")]
    NotFinite(&'static str),
    #[error("the TAM's rows of the controlled DOFs ({dofs}) have rank {rank}: they need {needed}")]
    Rank {
        dofs: String,
        rank: usize,
        needed: usize,
    },
    #[error("{got} thrust limits for {thrusters} thrusters")]
    LimitCount { got: usize, thrusters: usize },
    #[error("thruster {index}: limits [{min}, {max}] do not hold zero thrust inside")]
    Limits { index: usize, min: f64, max: f64 },
}

/// Allocates wrenches of the controlled DOFs to thrusters.
#[derive(Debug, Clone)]
pub struct Allocator {
    /// Rows of the controlled DOFs only.
    tam: DMatrix<f64>,
    pinv: DMatrix<f64>,
    controlled: Vec<usize>,
    limits: Vec<(f64, f64)>,
}

/// Thrusts for one wrench.
#[derive(Debug, Clone, PartialEq)]
pub struct Allocation {
    /// Per thruster, N.
    pub thrusts: Vec<f64>,
    /// The factor every thrust was scaled by to keep within the limits: 1 unsaturated.
    pub scale: f64,
}

/// Singular values below this share of the largest count as zero (rank and pseudo-inverse).
const RANK_TOLERANCE: f64 = 1e-9;

impl Allocator {
    /// `rows[d]`: the TAM row of DOF `d` (surge … yaw, in the frame of the wrenches to allocate);
    /// `controlled[d]`: whether
    /// the controllers command DOF `d`; `limits[i]`: thruster `i`'s (min, max) thrust in N.
    pub fn new(
        rows: &[Vec<f64>; 6],
        controlled: [bool; 6],
        limits: &[(f64, f64)],
    ) -> Result<Self, AllocationError> {
        let thrusters = rows[0].len();
        if thrusters == 0 {
            return Err(AllocationError::NoThrusters);
        }
        for (d, row) in rows.iter().enumerate() {
            if row.len() != thrusters {
                return Err(AllocationError::RowLength {
                    dof: DOF_NAMES[d],
                    got: row.len(),
                    expected: thrusters,
                });
            }
            if !row.iter().all(|v| v.is_finite()) {
                return Err(AllocationError::NotFinite(DOF_NAMES[d]));
            }
        }
        if limits.len() != thrusters {
            return Err(AllocationError::LimitCount {
                got: limits.len(),
                thrusters,
            });
        }
        for (index, &(min, max)) in limits.iter().enumerate() {
            if !(min.is_finite() && max.is_finite() && min <= 0.0 && max > 0.0) {
                return Err(AllocationError::Limits { index, min, max });
            }
        }
        let controlled: Vec<usize> = (0..6).filter(|d| controlled[*d]).collect();
        let tam = DMatrix::from_fn(controlled.len(), thrusters, |r, c| rows[controlled[r]][c]);
        let svd = tam.clone().svd(true, true);
        let tolerance = svd.singular_values.max() * RANK_TOLERANCE;
        let rank = svd.rank(tolerance);
        let rank_error = || AllocationError::Rank {
            dofs: controlled
                .iter()
                .map(|d| DOF_NAMES[*d])
                .collect::<Vec<_>>()
                .join(", "),
            rank,
            needed: controlled.len(),
        };
        if controlled.is_empty() || rank < controlled.len() {
            return Err(rank_error());
        }
        // Fails only without U and V, which were asked for.
        let pinv = svd.pseudo_inverse(tolerance).map_err(|_| rank_error())?;
        Ok(Self {
            tam,
            pinv,
            controlled,
            limits: limits.to_vec(),
        })
    }

    /// Thrusts for `wrench` (surge … yaw; uncontrolled DOFs ignored), scaled together into the
    /// limits. A non-finite wrench allocates zero thrust.
    pub fn allocate(&self, wrench: &[f64; 6]) -> Allocation {
        let w = DVector::from_iterator(
            self.controlled.len(),
            self.controlled.iter().map(|d| wrench[*d]),
        );
        if !w.iter().all(|v| v.is_finite()) {
            return Allocation {
                thrusts: vec![0.0; self.limits.len()],
                scale: 0.0,
            };
        }
        let thrusts = &self.pinv * w;
        let scale = thrusts
            .iter()
            .zip(&self.limits)
            .map(|(&t, &(min, max))| {
                if t > max {
                    max / t
                } else if t < min {
                    min / t
                } else {
                    1.0
                }
            })
            .fold(1.0, f64::min);
        Allocation {
            thrusts: thrusts.iter().map(|t| t * scale).collect(),
            scale,
        }
    }

    /// The wrench (surge … yaw; zero in uncontrolled DOFs) that `thrusts` deliver.
    pub fn wrench_of(&self, thrusts: &[f64]) -> [f64; 6] {
        let t = DVector::from_column_slice(thrusts);
        let w = &self.tam * t;
        let mut out = [0.0; 6];
        for (r, d) in self.controlled.iter().enumerate() {
            out[*d] = w[r];
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// BlueROV2 Heavy, FSD, as auv_controllers ships it; limits −40 / +60 N.
    fn bluerov2_heavy() -> ([Vec<f64>; 6], Vec<(f64, f64)>) {
        let rows = [
            vec![-0.707, -0.707, 0.707, 0.707, 0.0, 0.0, 0.0, 0.0],
            vec![0.707, -0.707, 0.707, -0.707, 0.0, 0.0, 0.0, 0.0],
            vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
            vec![0.0, 0.0, 0.0, 0.0, -0.21805, 0.21805, -0.21805, 0.21805],
            vec![0.0, 0.0, 0.0, 0.0, -0.12, -0.12, 0.12, 0.12],
            vec![0.1888, -0.1888, -0.1888, 0.1888, 0.0, 0.0, 0.0, 0.0],
        ];
        (rows, vec![(-40.0, 60.0); 8])
    }

    /// The angle between two wrenches, from the chord of their unit vectors (acos of the dot
    /// product loses its digits near zero).
    fn angle(a: &[f64; 6], b: &[f64; 6]) -> f64 {
        let norm = |v: &[f64; 6]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (na, nb) = (norm(a), norm(b));
        let chord = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x / na - y / nb).powi(2))
            .sum::<f64>()
            .sqrt();
        2.0 * (chord / 2.0).asin()
    }

    #[test]
    fn an_unsaturated_wrench_is_reproduced() {
        let (rows, limits) = bluerov2_heavy();
        let a = Allocator::new(&rows, [true; 6], &limits).unwrap();
        for w in [
            [10.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [-5.0, 3.0, 12.0, 0.5, -0.8, 2.0],
            [0.0, 0.0, 0.0, 0.0, 0.0, -4.0],
        ] {
            let out = a.allocate(&w);
            assert_eq!(out.scale, 1.0);
            let delivered = a.wrench_of(&out.thrusts);
            for d in 0..6 {
                assert!((delivered[d] - w[d]).abs() < 1e-9, "{w:?} → {delivered:?}");
            }
        }
    }

    #[test]
    fn saturation_keeps_the_direction_and_the_limits() {
        let (rows, limits) = bluerov2_heavy();
        let a = Allocator::new(&rows, [true; 6], &limits).unwrap();
        // A combined surge and yaw step far beyond what the thrusters give.
        let w = [400.0, 0.0, 0.0, 0.0, 0.0, 60.0];
        let out = a.allocate(&w);
        assert!(out.scale < 1.0 && out.scale > 0.0, "{}", out.scale);
        assert!(out
            .thrusts
            .iter()
            .all(|t| (-40.0 - 1e-9..=60.0 + 1e-9).contains(t)));
        assert!(out
            .thrusts
            .iter()
            .any(|t| (t - 60.0).abs() < 1e-9 || (t + 40.0).abs() < 1e-9));
        let delivered = a.wrench_of(&out.thrusts);
        assert!(angle(&delivered, &w) < 1e-9, "{delivered:?}");
    }

    #[test]
    fn uncontrolled_dofs_are_left_out() {
        let (rows, limits) = bluerov2_heavy();
        let controlled = [true, false, false, false, false, true];
        let a = Allocator::new(&rows, controlled, &limits).unwrap();
        let out = a.allocate(&[10.0, 99.0, 99.0, 99.0, 99.0, 1.0]);
        let delivered = a.wrench_of(&out.thrusts);
        assert!((delivered[0] - 10.0).abs() < 1e-9 && (delivered[5] - 1.0).abs() < 1e-9);
        // The commands of the uncontrolled DOFs change no thruster.
        let without = a.allocate(&[10.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        assert_eq!(out.thrusts, without.thrusts);
    }

    #[test]
    fn bad_tams_and_limits_are_named() {
        let (rows, limits) = bluerov2_heavy();
        let mut short = rows.clone();
        short[2].pop();
        assert!(matches!(
            Allocator::new(&short, [true; 6], &limits),
            Err(AllocationError::RowLength {
                dof: "heave",
                got: 7,
                expected: 8
            })
        ));
        // Only the four horizontal thrusters: heave, roll and pitch cannot be commanded.
        let mut flat = rows.clone();
        for row in flat.iter_mut() {
            row.truncate(4);
        }
        let err = Allocator::new(&flat, [true; 6], &limits[..4]).unwrap_err();
        assert!(
            matches!(
                err,
                AllocationError::Rank {
                    rank: 3,
                    needed: 6,
                    ..
                }
            ),
            "{err}"
        );
        assert!(
            Allocator::new(&flat, [true, true, false, false, false, true], &limits[..4]).is_ok()
        );
        assert!(matches!(
            Allocator::new(&rows, [true; 6], &limits[..7]),
            Err(AllocationError::LimitCount {
                got: 7,
                thrusters: 8
            })
        ));
        let mut inverted = limits.clone();
        inverted[3] = (10.0, 60.0);
        assert!(matches!(
            Allocator::new(&rows, [true; 6], &inverted),
            Err(AllocationError::Limits { index: 3, .. })
        ));
        let mut nan = rows;
        nan[5][0] = f64::NAN;
        assert!(matches!(
            Allocator::new(&nan, [true; 6], &limits),
            Err(AllocationError::NotFinite("yaw"))
        ));
    }

    #[test]
    fn a_non_finite_wrench_allocates_nothing() {
        let (rows, limits) = bluerov2_heavy();
        let a = Allocator::new(&rows, [true; 6], &limits).unwrap();
        let out = a.allocate(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(out.thrusts.iter().all(|t| *t == 0.0));
    }
}
