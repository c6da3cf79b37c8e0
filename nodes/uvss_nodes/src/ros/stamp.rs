//! Control steps and their time stamps: step k of a run at rate f is t_k = k/f, exactly in
//! nanoseconds, so every node derives the same step from the same stamp.

use uvss_msgs::{Header, Time};

/// The control period in integer nanoseconds (rates that do not divide 1 s are rounded).
pub fn period_ns(rate_hz: f64) -> u64 {
    (1e9 / rate_hz).round() as u64
}

/// The header of step `k`.
pub fn header(k: u64, rate_hz: f64, frame_id: &str) -> Header {
    Header {
        stamp: Time::from_nanos(k * period_ns(rate_hz)),
        frame_id: frame_id.to_string(),
    }
}

/// The step a stamp belongs to (nearest).
pub fn step_of(stamp: &Time, rate_hz: f64) -> u64 {
    let p = period_ns(rate_hz);
    (stamp.nanos() + p / 2) / p
}

/// Nanoseconds of the wall clock since the Unix epoch.
pub fn wall_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The wall clock as a stamp, for nodes without a sim clock of their own.
pub fn wall() -> Time {
    Time::from_nanos(wall_ns())
}
