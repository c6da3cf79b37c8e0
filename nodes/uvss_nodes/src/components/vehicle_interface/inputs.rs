//! The vehicle interface's inputs, each checked: the odometry and the IMU (either of which may
//! be a control step) and the thruster commands that complete a step's wrench.

use super::*;

/// Why a message whose stamp `ns` is not after its topic's previous one, `last_ns`, is refused.
pub(super) fn not_after(ns: u64, last_ns: u64) -> String {
    format!(
        "`header.stamp` {:.6} s is not after the previous one, {:.6} s",
        ns as f64 * 1e-9,
        last_ns as f64 * 1e-9
    )
}

/// An odometry message: refused with the reason, or taken (the warning to give when it skipped
/// control steps). Without a driving IMU it is a control step.
pub(super) async fn on_odometry(
    st: &mut State,
    m: &Odometry,
    rate: f64,
    feedback: &[Option<Counted<DofFeedback>>],
    wrench_pub: &Counted<WrenchStamped>,
) -> Result<Option<String>, String> {
    let twist = odometry_body_twist(m, &st.params)?;
    let frame = st.params.body_frame(&m.child_frame_id);
    let orientation =
        frame.and_then(|f| crate::ros::frames::flu_in_enu(&m.pose.pose.orientation, f).ok());
    if st.stale {
        // After a silence any stamp starts afresh: a simulator reset counts from 0 again.
        st.last = None;
        st.odometry = None;
        st.odometry_previous = None;
        st.imu_ns = None;
        st.imu_previous_ns = None;
    }
    let ns = m.header.stamp.nanos();
    let previous = st.odometry.map(|o| o.ns);
    if let Some(last_ns) = previous.filter(|last_ns| ns <= *last_ns) {
        return Err(not_after(ns, last_ns));
    }
    let dt = previous.map_or(0.0, |last_ns| (ns - last_ns) as f64 * 1e-9);
    let estimate: [f64; 6] = std::array::from_fn(|i| st.estimators[i].update(twist[i], dt));
    st.odometry_previous = st.odometry.replace(OdometrySample {
        ns,
        twist,
        estimate,
        orientation,
        fresh: true,
    });
    let imu_drives = st.imu_alive_before(ns);
    let mut warning = None;
    if st.imu_driving && !imu_drives {
        st.imu_driving = false;
        st.imu_dropouts += 1;
        warning = Some(format!(
            "no IMU for {} s: the control steps follow the odometry (IMU dropouts: {})",
            st.params.imu_timeout_s, st.imu_dropouts
        ));
    }
    if imu_drives {
        // Linear DOFs: the IMU's steps carry this velocity; their dv/dt is measured.
        return Ok(None);
    }
    let k = stamp::step_of(&m.header.stamp, rate);
    let gap_warning = begin_step(st, k, ns, rate, wrench_pub).await?;
    let values: [DofValues; 6] = std::array::from_fn(|i| DofValues {
        velocity: twist[i],
        velocity_measured: true,
        acceleration: estimate[i],
        acceleration_measured: false,
    });
    if let Some(o) = st.odometry.as_mut() {
        o.fresh = false;
    }
    send_feedback(st, k, rate, &values, feedback).await;
    Ok(warning.or(gap_warning))
}

/// An IMU message: refused with the reason, or a control step (the warning to give when it
/// skipped control steps or the odometry runs ahead of it, and whether it took the steps over
/// from the odometry).
pub(super) async fn on_imu(
    st: &mut State,
    m: &Imu,
    rate: f64,
    feedback: &[Option<Counted<DofFeedback>>],
    wrench_pub: &Counted<WrenchStamped>,
) -> Result<(Option<String>, bool), String> {
    let ns = m.header.stamp.nanos();
    // The odometry this step takes: the newest stamped before it. One of this instant or later
    // waits for the next step, so that which of the two messages came first changes nothing.
    let odometry = [st.odometry, st.odometry_previous]
        .into_iter()
        .flatten()
        .find(|o| o.ns < ns);
    let v = odometry.map_or([0.0; 3], |o| [o.twist[0], o.twist[1], o.twist[2]]);
    let reading = crate::ros::imu::read(
        m,
        &st.params,
        odometry.and_then(|o| o.orientation).as_ref(),
        v,
    )?;
    if let Some(last_ns) = st.imu_ns.filter(|last_ns| ns <= *last_ns) {
        return Err(not_after(ns, last_ns));
    }
    if st.stale {
        // No odometry: the wrench stays zero until it comes again.
        return Ok((None, false));
    }
    let k = stamp::step_of(&m.header.stamp, rate);
    if !st.imu_alive_before(ns) || st.last == Some((k, ns)) {
        // The first message after a silence: the IMU drives from the next one on.
        accept_imu(st, ns, &reading);
        return Ok((None, false));
    }
    let gap_warning = begin_step(st, k, ns, rate, wrench_pub).await?;
    // ω's own estimator runs at the IMU's rate while it drives.
    let dt = st.imu_ns.map_or(0.0, |last| (ns - last) as f64 * 1e-9);
    accept_imu(st, ns, &reading);
    let ahead_warning = odometry_ahead(st, odometry.is_none(), ns);
    st.imu_messages += 1;
    let took_over = !st.imu_driving;
    st.imu_driving = true;
    let values = imu_values(
        st,
        &reading,
        &odometry.unwrap_or(OdometrySample::NONE),
        ns,
        dt,
    );
    // Every odometry stamped before this step is used, or was superseded unused.
    for o in [st.odometry.as_mut(), st.odometry_previous.as_mut()]
        .into_iter()
        .flatten()
    {
        if o.ns < ns {
            o.fresh = false;
        }
    }
    send_feedback(st, k, rate, &values, feedback).await;
    Ok((gap_warning.or(ahead_warning), took_over))
}

/// An IMU message taken: its stamp kept, its acceleration recorded.
fn accept_imu(st: &mut State, ns: u64, reading: &crate::ros::imu::ImuReading) {
    st.imu_previous_ns = st.imu_ns.replace(ns);
    if let Some(a) = reading.acceleration {
        st.accelerations.push(ns, a);
    }
}

/// The warning, once, when both odometries kept are stamped at or after the IMU's `ns`: the
/// odometry's clock runs ahead of the IMU's by over an odometry period, and its velocities
/// are never taken.
fn odometry_ahead(st: &mut State, none_before: bool, ns: u64) -> Option<String> {
    let newest = st.odometry?;
    if !none_before || st.odometry_previous.is_none() || st.odometry_ahead_warned {
        return None;
    }
    st.odometry_ahead_warned = true;
    Some(format!(
        "the odometry's stamps run ahead of the IMU's ({:.6} s against {:.6} s): \
         its velocities wait for an IMU step after them, and none has come",
        newest.ns as f64 * 1e-9,
        ns as f64 * 1e-9
    ))
}

/// Each DOF's feedback of an IMU step at `ns`, `dt_s` after the previous one, on `odometry`.
fn imu_values(
    st: &mut State,
    reading: &crate::ros::imu::ImuReading,
    odometry: &OdometrySample,
    ns: u64,
    dt_s: f64,
) -> [DofValues; 6] {
    let velocity = carried_velocity(st, odometry, ns);
    std::array::from_fn(|i| {
        if i < 3 {
            let a = reading.acceleration.map(|a| a[i]);
            DofValues {
                velocity: velocity[i],
                velocity_measured: odometry.fresh,
                // Without an orientation yet: the odometry's estimate.
                acceleration: a.unwrap_or(odometry.estimate[i]),
                acceleration_measured: a.is_some(),
            }
        } else {
            let w = reading.angular_velocity[i - 3];
            DofValues {
                velocity: w,
                velocity_measured: true,
                acceleration: st.estimators[i].update(w, dt_s),
                acceleration_measured: false,
            }
        }
    })
}

/// The odometry's linear velocity, when fresh, carried from its stamp to the IMU's `ns` with
/// the IMU's accelerations in between ([`AccelerationRecord`]); as measured where the record
/// does not reach back to it or has a gap, and where the velocity went out before.
fn carried_velocity(st: &State, odometry: &OdometrySample, ns: u64) -> [f64; 3] {
    let v = [odometry.twist[0], odometry.twist[1], odometry.twist[2]];
    if !odometry.fresh {
        return v;
    }
    match st.accelerations.velocity_change(odometry.ns, ns) {
        Some(dv) => std::array::from_fn(|i| v[i] + dv[i]),
        None => v,
    }
}

/// A thruster command of DOF `i`: when it completes its step, the step's wrench goes out.
pub(super) async fn on_command(
    shell: &Shell,
    st: &mut State,
    i: usize,
    m: &ThrusterCommand,
    rate: f64,
    wrench_pub: &Counted<WrenchStamped>,
) {
    if !m.command.is_finite() {
        shell.reject(&format!(
            "{}/thruster_command: `command` = {} is not finite",
            DOF_NAMES[i], m.command
        ));
        return;
    }
    let Some((step, got)) = st.pending.as_mut() else {
        return;
    };
    if m.step != *step || st.stale {
        return;
    }
    got[i] = Some(m.command);
    st.saturated[i] = m.saturated;
    let complete = (0..6).all(|d| !st.controlled[d] || got[d].is_some());
    if complete {
        let (step, got) = (*step, *got);
        st.pending = None;
        apply(st, step, &got, rate, wrench_pub).await;
    }
}
