//! REP 103 at the edges: the core works in NED (world) and FRD (body), ROS topics carry ENU and
//! FLU. Both changes are reflections, their own inverses.

use uvss_core::nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector6};

pub use uvss_core::external::BODY_SIGN;

/// A body 6-vector (velocity, acceleration, generalised force) FRD ↔ FLU.
pub fn body(v: &Vector6<f64>) -> Vector6<f64> {
    Vector6::from_fn(|i, _| v[i] * BODY_SIGN[i])
}

/// NED ↔ ENU for a position.
pub fn world_position(p: [f64; 3]) -> [f64; 3] {
    [p[1], p[0], -p[2]]
}

fn world_flip() -> Matrix3<f64> {
    Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0)
}

fn body_flip() -> Matrix3<f64> {
    Matrix3::from_diagonal(&uvss_core::nalgebra::Vector3::new(1.0, -1.0, -1.0))
}

/// Attitude of FRD in NED (ZYX Euler φ, θ, ψ) as the quaternion of FLU in ENU.
pub fn attitude_to_enu(phi: f64, theta: f64, psi: f64) -> UnitQuaternion<f64> {
    let r_ned_frd = uvss_core::plant::fossen::rotation(phi, theta, psi);
    let r = world_flip() * r_ned_frd * body_flip();
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
}

/// The ENU yaw of FLU (counter-clockwise from east) for heading ψ (NED, clockwise from north),
/// in (−π, π].
pub fn enu_yaw_of_heading(psi: f64) -> f64 {
    let y = std::f64::consts::FRAC_PI_2 - psi;
    y.sin().atan2(y.cos())
}

/// Heading ψ (NED, clockwise from north) of an ENU quaternion of FLU.
pub fn heading_ned(q: &UnitQuaternion<f64>) -> f64 {
    let r = world_flip() * q.to_rotation_matrix().matrix() * body_flip();
    r[(1, 0)].atan2(r[(0, 0)])
}

/// The body twist (surge … yaw, FLU) of odometry whose twist is in a body frame `params` knows,
/// or why it cannot be used: an unknown `child_frame_id` or a non-finite component, named.
/// The orientation `q` of a body frame of kind `frame` as the FLU body's orientation in ENU: an
/// FLU frame's is taken as given in ENU, an FRD frame's in NED (as odometry in `odom_ned` and
/// FRD IMUs give it). Refused when not finite or not of unit norm (within 1 %).
pub fn flu_in_enu(
    q: &uvss_msgs::Quaternion,
    frame: uvss_core::external::BodyFrame,
) -> Result<UnitQuaternion<f64>, String> {
    let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
    if !(norm.is_finite() && (norm - 1.0).abs() < 0.01) {
        return Err(format!(
            "orientation ({}, {}, {}, {}) is not a unit quaternion (norm {norm})",
            q.x, q.y, q.z, q.w
        ));
    }
    let uq =
        UnitQuaternion::from_quaternion(uvss_core::nalgebra::Quaternion::new(q.w, q.x, q.y, q.z));
    Ok(match frame {
        uvss_core::external::BodyFrame::Flu => uq,
        uvss_core::external::BodyFrame::Frd => {
            let r = world_flip() * uq.to_rotation_matrix().matrix() * body_flip();
            UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r))
        }
    })
}

pub fn odometry_body_twist(
    m: &uvss_msgs::Odometry,
    params: &uvss_core::external::InterfaceParams,
) -> Result<[f64; 6], String> {
    let Some(frame) = params.body_frame(&m.child_frame_id) else {
        return Err(format!(
            "`child_frame_id` `{}` is neither an FLU frame (`{}`) nor an FRD one (`{}`)",
            m.child_frame_id, params.flu_frame, params.frd_frame
        ));
    };
    let twist = crate::ros::node_util::twist_array(&m.twist.twist);
    if let Some((field, v)) =
        crate::ros::node_util::first_non_finite(&twist, &crate::ros::node_util::TWIST_FIELDS)
    {
        return Err(format!("`twist.twist.{field}` = {v} is not finite"));
    }
    Ok(frame.to_flu(twist))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_north_facing_is_enu_yaw_ninety_degrees() {
        let q = attitude_to_enu(0.0, 0.0, 0.0);
        // FRD facing north = FLU facing +y (north) in ENU: yaw +90°
        let (_, _, yaw) = q.euler_angles();
        assert!((yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        // heading east in NED (ψ = 90°) is ENU yaw 0
        let (_, _, yaw) = attitude_to_enu(0.0, 0.0, std::f64::consts::FRAC_PI_2).euler_angles();
        assert!(yaw.abs() < 1e-12);
    }

    #[test]
    fn a_ned_heading_is_the_yaw_of_its_enu_quaternion() {
        for psi in [-2.0, -0.3, 0.0, 0.7, 3.0] {
            let (_, _, yaw) = attitude_to_enu(0.0, 0.0, psi).euler_angles();
            let d = enu_yaw_of_heading(psi) - yaw;
            assert!(d.sin().abs() < 1e-12 && d.cos() > 0.0, "{psi}");
        }
    }

    #[test]
    fn an_frd_orientation_in_ned_is_the_same_attitude_in_enu() {
        for (phi, theta, psi) in [(0.0, 0.0, 0.0), (0.3, -0.2, 1.1), (-1.0, 0.4, -2.5)] {
            let q_enu = attitude_to_enu(phi, theta, psi);
            let r = uvss_core::plant::fossen::rotation(phi, theta, psi);
            let q_ned = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
            let msg = |q: &UnitQuaternion<f64>| uvss_msgs::Quaternion {
                x: q.i,
                y: q.j,
                z: q.k,
                w: q.w,
            };
            let frd = flu_in_enu(&msg(&q_ned), uvss_core::external::BodyFrame::Frd).unwrap();
            let flu = flu_in_enu(&msg(&q_enu), uvss_core::external::BodyFrame::Flu).unwrap();
            assert!(frd.angle_to(&q_enu) < 1e-9 && flu.angle_to(&q_enu) < 1e-9);
        }
        let bad = uvss_msgs::Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 2.0,
        };
        let e = flu_in_enu(&bad, uvss_core::external::BodyFrame::Flu).unwrap_err();
        assert!(e.contains("not a unit quaternion"), "{e}");
    }

    #[test]
    fn heading_round_trips() {
        for psi in [-2.0, -0.3, 0.0, 0.7, 3.0] {
            let q = attitude_to_enu(0.1, -0.2, psi);
            assert!((heading_ned(&q) - psi).abs() < 1e-12, "{psi}");
        }
    }

    #[test]
    fn reflections_are_involutions() {
        let v = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert_eq!(body(&body(&v)), v);
        assert_eq!(
            world_position(world_position([1.0, 2.0, 3.0])),
            [1.0, 2.0, 3.0]
        );
    }
}
