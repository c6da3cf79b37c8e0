//! `sensor_msgs/Imu` at the suite's edge (REP 145): the checks and the body quantities the
//! velocity controllers take from it, in FLU.

use uvss_core::external::{body_acceleration, InterfaceParams};
use uvss_core::nalgebra::{UnitQuaternion, Vector3};
use uvss_msgs::Imu;

/// What one IMU message gives, FLU.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuReading {
    /// ω, rad/s.
    pub angular_velocity: [f64; 3],
    /// dv/dt of the body velocity, m/s²: `None` while no orientation is known to take gravity
    /// out of the specific force.
    pub acceleration: Option<[f64; 3]>,
}

fn vector(v: &uvss_msgs::Vector3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// Read `m`: its frame is the interface's FLU or FRD body frame (by the odometry's rule), its
/// values are finite, and its orientation, when it has one (`orientation_covariance[0]` is not
/// −1), is a unit quaternion; else `odometry_orientation` (the FLU body in ENU) removes gravity.
/// `v` is the body velocity (FLU) for the rotating frame's term.
pub fn read(
    m: &Imu,
    params: &InterfaceParams,
    odometry_orientation: Option<&UnitQuaternion<f64>>,
    v: [f64; 3],
) -> Result<ImuReading, String> {
    let Some(frame) = params.body_frame(&m.header.frame_id) else {
        return Err(format!(
            "`header.frame_id` `{}` is neither an FLU frame (`{}`) nor an FRD one (`{}`)",
            m.header.frame_id, params.flu_frame, params.frd_frame
        ));
    };
    for (field, value) in [
        ("angular_velocity", &m.angular_velocity),
        ("linear_acceleration", &m.linear_acceleration),
    ] {
        for (axis, x) in [("x", value.x), ("y", value.y), ("z", value.z)] {
            if !x.is_finite() {
                return Err(format!("`{field}.{axis}` = {x} is not finite"));
            }
        }
    }
    let own = if m.orientation_covariance[0] == -1.0 {
        None
    } else {
        Some(
            crate::ros::frames::flu_in_enu(&m.orientation, frame)
                .map_err(|e| format!("`orientation`: {e}"))?,
        )
    };
    let flu = |v: Vector3<f64>| -> Vector3<f64> {
        let six = frame.to_flu([v.x, v.y, v.z, 0.0, 0.0, 0.0]);
        Vector3::new(six[0], six[1], six[2])
    };
    let omega_six = frame.to_flu([
        0.0,
        0.0,
        0.0,
        m.angular_velocity.x,
        m.angular_velocity.y,
        m.angular_velocity.z,
    ]);
    let omega = Vector3::new(omega_six[3], omega_six[4], omega_six[5]);
    let orientation = own.as_ref().or(odometry_orientation);
    let acceleration = orientation.map(|q| {
        let a = body_acceleration(
            flu(vector(&m.linear_acceleration)),
            q,
            omega,
            Vector3::from(v),
        );
        [a.x, a.y, a.z]
    });
    Ok(ImuReading {
        angular_velocity: [omega.x, omega.y, omega.z],
        acceleration,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use uvss_msgs::{Header, Quaternion};

    fn imu(frame: &str, f: [f64; 3], own_orientation: bool) -> Imu {
        let mut m = Imu {
            header: Header {
                frame_id: frame.into(),
                ..Header::default()
            },
            orientation: Quaternion::default(),
            linear_acceleration: uvss_msgs::Vector3 {
                x: f[0],
                y: f[1],
                z: f[2],
            },
            ..Imu::default()
        };
        if !own_orientation {
            m.orientation_covariance[0] = -1.0;
        }
        m
    }

    #[test]
    fn level_and_still_reads_zero_in_flu_and_frd() {
        let p = InterfaceParams::default();
        let g = uvss_core::external::GRAVITY;
        let flu = read(&imu("base_link", [0.0, 0.0, g], true), &p, None, [0.0; 3]).unwrap();
        assert!(
            flu.acceleration.unwrap().iter().all(|a| a.abs() < 1e-12),
            "{flu:?}"
        );
        // An FRD accelerometer reads −g along its z (down), its orientation in NED.
        let frd = read(
            &imu("vehicle/base_link_frd", [0.0, 0.0, -g], true),
            &p,
            None,
            [0.0; 3],
        )
        .unwrap();
        assert!(
            frd.acceleration.unwrap().iter().all(|a| a.abs() < 1e-9),
            "{frd:?}"
        );
    }

    #[test]
    fn without_an_orientation_the_odometrys_removes_gravity() {
        let p = InterfaceParams::default();
        let g = uvss_core::external::GRAVITY;
        let m = imu("base_link", [0.3, 0.0, g], false);
        assert_eq!(read(&m, &p, None, [0.0; 3]).unwrap().acceleration, None);
        let level = UnitQuaternion::identity();
        let a = read(&m, &p, Some(&level), [0.0; 3])
            .unwrap()
            .acceleration
            .unwrap();
        assert!((a[0] - 0.3).abs() < 1e-12 && a[2].abs() < 1e-12, "{a:?}");
    }

    #[test]
    fn bad_messages_are_named() {
        let p = InterfaceParams::default();
        let e = read(&imu("camera_link", [0.0; 3], true), &p, None, [0.0; 3]).unwrap_err();
        assert!(e.contains("camera_link"), "{e}");
        let e = read(
            &imu("base_link", [f64::NAN, 0.0, 0.0], true),
            &p,
            None,
            [0.0; 3],
        )
        .unwrap_err();
        assert!(e.contains("linear_acceleration.x"), "{e}");
        let mut m = imu("base_link", [0.0; 3], true);
        m.orientation.w = 0.5;
        let e = read(&m, &p, None, [0.0; 3]).unwrap_err();
        assert!(e.contains("unit quaternion"), "{e}");
        m.angular_velocity.z = f64::INFINITY;
        let e = read(&m, &p, None, [0.0; 3]).unwrap_err();
        assert!(e.contains("angular_velocity.z"), "{e}");
    }
}
