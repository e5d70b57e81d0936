//! The time-history CSV of a run (`apex manoeuvre --channels`): one row per
//! step, the unit in each column name. Angles in degrees, signed with the
//! module's conventions (left positive; a slip angle is positive when its
//! tyre pushes left). Slip ratios are empty in the single-track model,
//! which has no wheel spins.

use super::simulate::Run;

/// Column names (units in the names).
pub const COLUMNS: &[&str] = &[
    "t_s",
    "x_m",
    "y_m",
    "heading_deg",
    "steer_road_deg",
    "steer_wheel_deg",
    "vx_mps",
    "vy_mps",
    "speed_kph",
    "beta_deg",
    "yaw_rate_deg_s",
    "yaw_rate_ref_deg_s",
    "ax_mps2",
    "ay_mps2",
    "alpha_f_deg",
    "alpha_r_deg",
    "alpha_fl_deg",
    "alpha_fr_deg",
    "alpha_rl_deg",
    "alpha_rr_deg",
    "kappa_fl",
    "kappa_fr",
    "kappa_rl",
    "kappa_rr",
    "load_fl_n",
    "load_fr_n",
    "load_rl_n",
    "load_rr_n",
    "fx_fl_n",
    "fx_fr_n",
    "fx_rl_n",
    "fx_rr_n",
    "fy_fl_n",
    "fy_fr_n",
    "fy_rl_n",
    "fy_rr_n",
    "brake_fl_nm",
    "brake_fr_nm",
    "brake_rl_nm",
    "brake_rr_nm",
    "drive_n",
    "drive_front_share",
    "path_deviation_m",
    "ref_x_m",
    "ref_y_m",
    "roll_deg",
    "esp_active",
];

/// The run as CSV text, one row per sample. The run must carry its
/// [`super::Detail`]s ([`super::simulate::run_plan_detailed`]): the
/// per-tyre columns come from them.
pub fn channels_csv(run: &Run, steering_ratio: f64) -> String {
    assert_eq!(
        run.detail.len(),
        run.samples.len(),
        "channels_csv needs a run from run_plan_detailed"
    );
    let mut w = csv::Writer::from_writer(Vec::with_capacity(run.samples.len() * 400));
    let _ = w.write_record(COLUMNS);
    let f = |x: f64, d: usize| {
        if x.is_finite() {
            format!("{x:.d$}")
        } else {
            String::new()
        }
    };
    let deg = |x: f64| f(x.to_degrees(), 4);
    for (s, d) in run.samples.iter().zip(&run.detail) {
        let mut row: Vec<String> = vec![
            f(s.t_s, 4),
            f(s.x_m, 4),
            f(s.y_m, 4),
            deg(s.psi_rad),
            deg(s.steer_rad),
            f(s.steer_rad.to_degrees() * steering_ratio, 3),
            f(s.vx_mps, 4),
            f(s.vy_mps, 4),
            f(s.vx_mps.hypot(s.vy_mps) * crate::format::KPH, 3),
            deg(s.beta_rad),
            deg(s.yaw_rate_rad_s),
            deg(s.yaw_rate_ref_rad_s),
            f(s.ax_mps2, 4),
            f(s.ay_mps2, 4),
            deg(s.alpha_axle_rad[0]),
            deg(s.alpha_axle_rad[1]),
        ];
        row.extend(d.alpha_rad.iter().map(|a| deg(*a)));
        row.extend(d.kappa.iter().map(|k| f(*k, 5)));
        row.extend(d.fz_n.iter().map(|x| f(*x, 1)));
        row.extend(d.fx_n.iter().map(|x| f(*x, 1)));
        row.extend(d.fy_n.iter().map(|x| f(*x, 1)));
        row.extend(d.brake_nm.iter().map(|x| f(*x, 1)));
        row.extend([
            f(d.drive_n, 1),
            f(d.drive_front_share, 3),
            f(s.path_deviation_m, 4),
            f(s.ref_x_m, 4),
            f(s.ref_y_m, 4),
            f(d.roll_deg, 3),
            (s.esp_active as u8).to_string(),
        ]);
        let _ = w.write_record(&row);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}
