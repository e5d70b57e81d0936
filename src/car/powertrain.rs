//! Powertrain: torque curve, gearbox, final drive and driveline losses, and
//! the tractive force they can put to the road at a given speed.

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Layout {
    Rwd,
    Fwd,
    Awd,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Differential {
    Open,
    Locked,
    Lsd,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Powertrain {
    pub layout: Layout,
    /// Share of drive torque to the front axle (awd only; rwd = 0, fwd = 1).
    pub torque_split_front: f64,
    /// Engine torque against rpm, sorted by rpm.
    pub torque_curve_rpm_nm: Vec<[f64; 2]>,
    pub gear_ratios: Vec<f64>,
    pub final_drive: f64,
    pub shift_rpm: f64,
    pub efficiency: f64,
    pub differential: Differential,
    /// Locking coefficient of a limited-slip differential, 0 (open) to 1 (locked).
    pub lsd_locking: f64,
    /// Rotating-mass factor per gear: effective mass `m*(1 + f)` when accelerating.
    pub rotating_mass_factor: Vec<f64>,
}

/// One gear's constants (see [`Powertrain::gear`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gear {
    /// 1-based gear.
    pub gear: u8,
    /// Overall ratio `i_g i_f`.
    pub ratio: f64,
    /// Rotating-mass factor.
    pub mass_factor: f64,
}

/// Engine operating point chosen for a road speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveState {
    /// 1-based gear.
    pub gear: u8,
    pub rpm: f64,
    /// Tractive force at full throttle [N] at the contact patches (all driven wheels).
    pub force_n: f64,
    /// Rotating-mass factor of this gear.
    pub mass_factor: f64,
}

impl Powertrain {
    /// Engine torque [N m] at `rpm`: linear interpolation of the curve, held
    /// flat below the first point (clutch slip from rest) and zero above the
    /// shift rpm (rev limiter).
    #[inline]
    pub fn torque_nm(&self, rpm: f64) -> f64 {
        let c = &self.torque_curve_rpm_nm;
        if rpm > self.shift_rpm + 1e-9 {
            return 0.0;
        }
        if rpm <= c[0][0] {
            return c[0][1];
        }
        for w in c.windows(2) {
            if rpm <= w[1][0] {
                let f = (rpm - w[0][0]) / (w[1][0] - w[0][0]);
                return w[0][1] + f * (w[1][1] - w[0][1]);
            }
        }
        c[c.len() - 1][1]
    }

    /// Highest speed [m/s] the gearing allows: shift rpm in top gear.
    pub fn max_speed_mps(&self, tyre_radius_m: f64) -> f64 {
        let top = *self.gear_ratios.last().expect("validated non-empty");
        self.shift_rpm * 2.0 * std::f64::consts::PI / 60.0 * tyre_radius_m
            / (top * self.final_drive)
    }

    /// Full-throttle state in a given gear (1-based) at road speed `v`.
    pub fn drive_in_gear(&self, gear: u8, v_mps: f64, tyre_radius_m: f64) -> DriveState {
        let i = (gear.max(1) as usize - 1).min(self.gear_ratios.len() - 1);
        let g = self.gear(i);
        self.drive_through(&g, v_mps, tyre_radius_m)
    }

    /// The gear of 0-based index `i` (in range): its number, overall
    /// ratio `i_g i_f` and rotating-mass factor.
    pub fn gear(&self, i: usize) -> Gear {
        Gear {
            gear: (i + 1) as u8,
            ratio: self.gear_ratios[i] * self.final_drive,
            mass_factor: self.rotating_mass_factor.get(i).copied().unwrap_or(0.0),
        }
    }

    /// Full-throttle state through gear `g` at road speed `v`: engine speed
    /// `rpm = v i_g i_f / r * 60/(2 pi)`, tractive force
    /// `F = T(rpm) i_g i_f eta / r` ([`Powertrain::drive_in_gear`] with
    /// the gear's constants looked up once).
    #[inline]
    pub fn drive_through(&self, g: &Gear, v_mps: f64, tyre_radius_m: f64) -> DriveState {
        let rpm = v_mps.max(0.0) * g.ratio / tyre_radius_m * 60.0 / (2.0 * std::f64::consts::PI);
        DriveState {
            gear: g.gear,
            rpm,
            force_n: self.torque_nm(rpm) * g.ratio * self.efficiency / tyre_radius_m,
            mass_factor: g.mass_factor,
        }
    }

    /// Best gear at road speed `v`: the one giving the most tractive force
    /// `F = T(rpm)*i_g*i_f*eta/r` with `rpm = v*i_g*i_f/r * 60/(2 pi)` within
    /// the shift rpm (an ideal driver shifting for maximum thrust).
    pub fn drive(&self, v_mps: f64, tyre_radius_m: f64) -> DriveState {
        let mut best = DriveState {
            gear: self.gear_ratios.len() as u8,
            rpm: 0.0,
            force_n: 0.0,
            mass_factor: 0.0,
        };
        let mut found = false;
        for (i, &g) in self.gear_ratios.iter().enumerate() {
            let ratio = g * self.final_drive;
            let rpm = v_mps.max(0.0) * ratio / tyre_radius_m * 60.0 / (2.0 * std::f64::consts::PI);
            if rpm > self.shift_rpm + 1e-9 {
                continue;
            }
            let f = self.torque_nm(rpm) * ratio * self.efficiency / tyre_radius_m;
            let mf = self.rotating_mass_factor.get(i).copied().unwrap_or(0.0);
            // Compare forces net of the rotating-mass penalty.
            if !found || f / (1.0 + mf) > best.force_n / (1.0 + best.mass_factor) {
                best = DriveState {
                    gear: (i + 1) as u8,
                    rpm,
                    force_n: f,
                    mass_factor: mf,
                };
                found = true;
            }
        }
        if !found {
            // Above the top-gear limit: on the limiter, no thrust.
            let g = *self.gear_ratios.last().expect("validated non-empty") * self.final_drive;
            best.rpm = v_mps * g / tyre_radius_m * 60.0 / (2.0 * std::f64::consts::PI);
            best.mass_factor = self.rotating_mass_factor.last().copied().unwrap_or(0.0);
        }
        best
    }

    /// [`Powertrain::drive`]'s gear at each of the speeds `i step` for
    /// `i < n`, found in one sweep with the same arithmetic, so the same
    /// gears (the vehicle model builds this table per car, and the
    /// troubleshooter builds a model per probe of its remedy search):
    ///
    /// - a gear past the shift rpm stays past it at every higher speed, so
    ///   the sweep stops looking at it;
    /// - a gear's engine speed only grows, so its place on the torque
    ///   curve is carried forward instead of searched from the start;
    /// - a gear is not evaluated where even the curve's highest torque
    ///   would not beat the best gear so far: `drive` keeps the first gear
    ///   of the highest `F / (1 + f)`, and that figure at the highest
    ///   torque, put through the same operations, bounds it exactly
    ///   (rounding is monotonic; an interpolated torque is at most one ulp
    ///   above the highest point).
    pub fn best_gears(&self, step_mps: f64, n: usize, tyre_radius_m: f64) -> Vec<u8> {
        struct Sweep {
            ratio: f64,
            mass_factor: f64,
            /// `F / (1 + f)` at the highest torque (infinite: no bound).
            bound: f64,
            /// The first torque-curve window its rpm can still be in.
            window: usize,
        }
        let c = &self.torque_curve_rpm_nm;
        let gears = self.gear_ratios.len();
        let t_top = c.iter().map(|p| p[1]).fold(0.0, f64::max).next_up();
        let bounded = c.iter().all(|p| p[1].is_finite() && p[1] >= 0.0)
            && self.efficiency >= 0.0
            && tyre_radius_m > 0.0;
        let mut sweep: Vec<Sweep> = (0..gears)
            .map(|i| {
                let ratio = self.gear_ratios[i] * self.final_drive;
                let mass_factor = self.rotating_mass_factor.get(i).copied().unwrap_or(0.0);
                let bound = if bounded && ratio > 0.0 && 1.0 + mass_factor > 0.0 {
                    t_top * ratio * self.efficiency / tyre_radius_m / (1.0 + mass_factor)
                } else {
                    f64::INFINITY
                };
                Sweep {
                    ratio,
                    mass_factor,
                    bound,
                    window: 0,
                }
            })
            .collect();
        // Gears below `live` are past the shift rpm for good.
        let mut live = 0;
        let mut out = Vec::with_capacity(n);
        for k in 0..n {
            let v_mps = k as f64 * step_mps;
            // The best gear so far and its `F / (1 + f)`.
            let mut best: Option<(usize, f64)> = None;
            for (i, g) in sweep.iter_mut().enumerate().skip(live) {
                if best.is_some_and(|(_, q)| g.bound <= q) {
                    continue;
                }
                let rpm =
                    v_mps.max(0.0) * g.ratio / tyre_radius_m * 60.0 / (2.0 * std::f64::consts::PI);
                if rpm > self.shift_rpm + 1e-9 {
                    if i == live {
                        live += 1;
                    }
                    continue;
                }
                // `torque_nm(rpm)`, its window search resumed where it stopped.
                let t = if rpm <= c[0][0] {
                    c[0][1]
                } else {
                    while g.window + 1 < c.len() && rpm > c[g.window + 1][0] {
                        g.window += 1;
                    }
                    match c.get(g.window + 1) {
                        Some(b) => {
                            let a = c[g.window];
                            let f = (rpm - a[0]) / (b[0] - a[0]);
                            a[1] + f * (b[1] - a[1])
                        }
                        None => c[c.len() - 1][1],
                    }
                };
                let q = t * g.ratio * self.efficiency / tyre_radius_m / (1.0 + g.mass_factor);
                if best.is_none_or(|(_, bq)| q > bq) {
                    best = Some((i, q));
                }
            }
            out.push(best.map_or(gears as u8, |(i, _)| (i + 1) as u8));
        }
        out
    }

    /// Share of drive force to the front axle for the layout.
    pub fn front_share(&self) -> f64 {
        match self.layout {
            Layout::Rwd => 0.0,
            Layout::Fwd => 1.0,
            Layout::Awd => self.torque_split_front,
        }
    }

    /// Effective locking of the differential: 0 open, 1 locked.
    pub fn locking(&self) -> f64 {
        match self.differential {
            Differential::Open => 0.0,
            Differential::Locked => 1.0,
            Differential::Lsd => self.lsd_locking,
        }
    }
}
