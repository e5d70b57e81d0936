//! The [`Lap`]: per-station channels of one lap, simulated or (later)
//! recorded, with its corners and sectors. Everything downstream (TUI,
//! troubleshooter, reports, replays) reads only this.

use serde::Serialize;

// Lap against a reference by distance (time delta, corner deltas).
mod delta;

/// Which constraint set the speed at a station.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Limit {
    /// Front axle saturated (cornering or, for fwd/awd, traction): understeer at the limit.
    Front,
    /// Rear axle saturated (cornering or traction): oversteer at the limit.
    Rear,
    /// Engine power (full throttle, tyres not saturated).
    Power,
    /// Braking, front axle saturates first.
    BrakingFront,
    /// Braking, rear axle saturates first.
    BrakingRear,
    /// Braking with both axles at their combined limit together (ideal
    /// brake distribution: no fixed bias).
    Braking,
    /// Gearing or drag: the car cannot go faster.
    TopSpeed,
    /// Not at a limit (recorded laps, part throttle).
    #[default]
    None,
}

impl Limit {
    pub fn as_str(&self) -> &'static str {
        match self {
            Limit::Front => "front",
            Limit::Rear => "rear",
            Limit::Power => "power",
            Limit::BrakingFront => "braking-front",
            Limit::BrakingRear => "braking-rear",
            Limit::Braking => "braking",
            Limit::TopSpeed => "top-speed",
            Limit::None => "none",
        }
    }
}

/// Where a lap came from.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum LapSource {
    Simulated,
    /// A lap read from a data logger's file. `channels` says which of the
    /// [`Sample`] fields hold recorded (or derived-from-recorded) values;
    /// the others are `NaN` (gear `0`, limit [`Limit::None`]) and must be
    /// reported as missing, never as zeros.
    Recorded {
        file: String,
        channels: ChannelSet,
    },
}

/// One group of [`Sample`] fields, for saying which ones a lap carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// `s_m`, `t_s`, `v_mps`: every lap has them.
    Motion,
    /// `x_m`, `y_m` from a real path (GPS), not integrated curvature.
    Position,
    /// `curvature_per_m`.
    Curvature,
    /// `ax_mps2`.
    LongAccel,
    /// `ay_mps2`.
    LatAccel,
    Throttle,
    Brake,
    Gear,
    Rpm,
    /// `alpha_f_deg`, `alpha_r_deg` (and so the balance).
    SlipAngles,
    SteerRoad,
    SteerWheel,
    /// `load_n`.
    WheelLoads,
    /// `limit`.
    Limit,
    /// `util_front`, `util_rear`.
    Utilisation,
}

impl Channel {
    pub const ALL: [Channel; 15] = [
        Channel::Motion,
        Channel::Position,
        Channel::Curvature,
        Channel::LongAccel,
        Channel::LatAccel,
        Channel::Throttle,
        Channel::Brake,
        Channel::Gear,
        Channel::Rpm,
        Channel::SlipAngles,
        Channel::SteerRoad,
        Channel::SteerWheel,
        Channel::WheelLoads,
        Channel::Limit,
        Channel::Utilisation,
    ];

    pub fn as_str(&self) -> &'static str {
        match self {
            Channel::Motion => "motion",
            Channel::Position => "position",
            Channel::Curvature => "curvature",
            Channel::LongAccel => "long_accel",
            Channel::LatAccel => "lat_accel",
            Channel::Throttle => "throttle",
            Channel::Brake => "brake",
            Channel::Gear => "gear",
            Channel::Rpm => "rpm",
            Channel::SlipAngles => "slip_angles",
            Channel::SteerRoad => "steer_road",
            Channel::SteerWheel => "steer_wheel",
            Channel::WheelLoads => "wheel_loads",
            Channel::Limit => "limit",
            Channel::Utilisation => "utilisation",
        }
    }
}

/// A set of [`Channel`]s (a bit set), serialised as the list of names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct ChannelSet(u32);

impl ChannelSet {
    pub const EMPTY: ChannelSet = ChannelSet(0);

    /// Every channel: what a simulated lap carries.
    pub fn all() -> ChannelSet {
        Channel::ALL
            .iter()
            .fold(ChannelSet::EMPTY, |s, &c| s.with(c))
    }

    pub fn with(self, c: Channel) -> ChannelSet {
        ChannelSet(self.0 | (1 << c as u32))
    }

    pub fn insert(&mut self, c: Channel) {
        *self = self.with(c);
    }

    pub fn has(&self, c: Channel) -> bool {
        self.0 & (1 << c as u32) != 0
    }

    pub fn iter(&self) -> impl Iterator<Item = Channel> + '_ {
        Channel::ALL.into_iter().filter(|c| self.has(*c))
    }

    /// The channels of `ChannelSet::all()` this set lacks.
    pub fn missing(&self) -> Vec<Channel> {
        Channel::ALL.into_iter().filter(|c| !self.has(*c)).collect()
    }
}

impl Serialize for ChannelSet {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(self.iter().map(|c| c.as_str()))
    }
}

/// One station of a lap. Units are in the names; angles in degrees for
/// display, slip angles positive in the direction of the turn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Default)]
pub struct Sample {
    pub s_m: f64,
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub curvature_per_m: f64,
    pub v_mps: f64,
    /// Longitudinal acceleration [m/s^2], positive = speeding up.
    pub ax_mps2: f64,
    /// Lateral acceleration [m/s^2], positive = to the left.
    pub ay_mps2: f64,
    /// 0..1.
    pub throttle: f64,
    /// 0..1 (share of the braking the tyres can give at this point).
    pub brake: f64,
    pub gear: u8,
    pub rpm: f64,
    pub alpha_f_deg: f64,
    pub alpha_r_deg: f64,
    /// Peak-grip slip angle of each axle at this station's loads, cambers
    /// and friction-ellipse derates [deg] (0 when unknown, as on a recorded
    /// lap): the reference of [`Sample::balance_norm_deg`].
    pub alpha_f_peak_deg: f64,
    pub alpha_r_peak_deg: f64,
    pub steer_road_deg: f64,
    pub steer_wheel_deg: f64,
    /// Wheel loads [N]: front-left, front-right, rear-left, rear-right.
    pub load_n: [f64; 4],
    pub limit: Limit,
    /// Friction-ellipse utilisation of the front/rear axle (1 = at the limit).
    pub util_front: f64,
    pub util_rear: f64,
}

/// Lateral acceleration below which a station counts as straight for the
/// handling label [m/s^2] (0.05 g): the slip angles there are tiny and their
/// difference says nothing about balance.
pub const STRAIGHT_LATERAL_MPS2: f64 = 0.05 * crate::G_MPS2;

/// Normalised balance below this magnitude is called neutral [deg].
pub const NEUTRAL_DEG: f64 = 0.2;

/// Normalised balance [deg, + = understeer]: each axle's slip angle as a
/// share of its own peak-grip slip angle, front minus rear, scaled back to
/// degrees by the mean of the two peaks,
///
/// `b_n = (|alpha_f|/alpha*_f - |alpha_r|/alpha*_r) (alpha*_f + alpha*_r)/2`.
///
/// With equal peaks it is `|alpha_f| - |alpha_r|` exactly; with unequal
/// ones it is unbiased: an axle at its peak and the other below it always
/// reads toward that axle (front at its peak = understeer), which the raw
/// difference does not when the rear peaks at a larger angle (Milliken,
/// RCVD ch. 5, defines understeer by the axles' approach to their limits,
/// and the slip-angle difference only for linear tyres). Falls back to the
/// raw difference when a peak is unknown (not positive).
pub fn normalised_balance_deg(
    alpha_f_deg: f64,
    alpha_r_deg: f64,
    peak_f_deg: f64,
    peak_r_deg: f64,
) -> f64 {
    if !(peak_f_deg > 0.0 && peak_r_deg > 0.0) {
        return alpha_f_deg.abs() - alpha_r_deg.abs();
    }
    (alpha_f_deg.abs() / peak_f_deg - alpha_r_deg.abs() / peak_r_deg)
        * 0.5
        * (peak_f_deg + peak_r_deg)
}

/// What the car is doing at a station, for labels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Handling {
    Understeer,
    Oversteer,
    Neutral,
    /// On a straight, the front or rear tyres at their traction limit.
    TractionLimitedFront,
    TractionLimitedRear,
}

impl Handling {
    pub fn as_str(&self) -> &'static str {
        match self {
            Handling::Understeer => "understeer",
            Handling::Oversteer => "oversteer",
            Handling::Neutral => "neutral",
            Handling::TractionLimitedFront => "traction-limited (front)",
            Handling::TractionLimitedRear => "traction-limited (rear)",
        }
    }
}

impl Sample {
    /// Balance `|alpha_f| - |alpha_r|` [deg]: positive = understeer (the
    /// literature's measure; biased when the axles' peak slip angles differ,
    /// see [`Sample::balance_norm_deg`]).
    pub fn balance_deg(&self) -> f64 {
        self.alpha_f_deg.abs() - self.alpha_r_deg.abs()
    }

    /// Normalised balance [deg, + = understeer] ([`normalised_balance_deg`]).
    pub fn balance_norm_deg(&self) -> f64 {
        normalised_balance_deg(
            self.alpha_f_deg,
            self.alpha_r_deg,
            self.alpha_f_peak_deg,
            self.alpha_r_peak_deg,
        )
    }

    /// The handling label: on a straight (|ay| below
    /// [`STRAIGHT_LATERAL_MPS2`]) with an axle limiting the acceleration,
    /// traction-limited on that axle; otherwise understeer / oversteer /
    /// neutral by the normalised balance, except that a station whose
    /// front (rear) axle limits is never called oversteer (understeer).
    pub fn handling(&self) -> Handling {
        let straight = self.ay_mps2.abs() < STRAIGHT_LATERAL_MPS2;
        if straight && self.ax_mps2 > 0.0 {
            match self.limit {
                Limit::Front => return Handling::TractionLimitedFront,
                Limit::Rear => return Handling::TractionLimitedRear,
                _ => {}
            }
        }
        let b = self.balance_norm_deg();
        let by_balance = if b > NEUTRAL_DEG {
            Handling::Understeer
        } else if b < -NEUTRAL_DEG {
            Handling::Oversteer
        } else {
            Handling::Neutral
        };
        match (self.limit, by_balance) {
            (Limit::Front | Limit::BrakingFront, Handling::Oversteer) => Handling::Neutral,
            (Limit::Rear | Limit::BrakingRear, Handling::Understeer) => Handling::Neutral,
            (_, h) => h,
        }
    }
}

/// Balance per corner phase [deg], positive = understeer.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PhaseBalance {
    pub entry: f64,
    pub mid: f64,
    pub exit: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    Left,
    Right,
}

/// A corner found from curvature: indices into `Lap::samples`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Corner {
    /// 1-based corner number in lap order.
    pub number: usize,
    pub direction: Direction,
    pub start_idx: usize,
    pub apex_idx: usize,
    pub end_idx: usize,
    /// Mid-corner phase: `[mid_start_idx, mid_end_idx]`; entry before it, exit after.
    pub mid_start_idx: usize,
    pub mid_end_idx: usize,
    pub start_m: f64,
    pub apex_m: f64,
    pub end_m: f64,
    pub min_radius_m: f64,
    pub min_speed_mps: f64,
    /// The limit active at the apex.
    pub limit: Limit,
    /// `|alpha_f| - |alpha_r|` per phase [deg].
    pub balance_deg: PhaseBalance,
    /// Normalised balance per phase [deg] ([`Sample::balance_norm_deg`]).
    pub balance_norm_deg: PhaseBalance,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Lap {
    pub source: LapSource,
    pub car_name: String,
    pub track_name: String,
    pub closed: bool,
    pub distance_m: f64,
    pub lap_time_s: f64,
    pub samples: Vec<Sample>,
    pub corners: Vec<Corner>,
    /// Sector boundaries (start of sectors 2..) [m].
    pub sector_bounds_m: Vec<f64>,
    /// Time in each sector [s].
    pub sectors_s: Vec<f64>,
    /// Wall time of the solver alone [ms].
    pub solve_time_ms: f64,
}

pub use crate::track::CORNER_CURVATURE_PER_M;

impl Lap {
    /// The channels this lap carries: all of them for a simulated lap, the
    /// recorded set for a recorded one.
    pub fn channels(&self) -> ChannelSet {
        match &self.source {
            LapSource::Simulated => ChannelSet::all(),
            LapSource::Recorded { channels, .. } => *channels,
        }
    }

    /// Whether this lap carries channel `c` (see [`Lap::channels`]).
    pub fn has(&self, c: Channel) -> bool {
        self.channels().has(c)
    }

    pub fn top_speed_mps(&self) -> f64 {
        self.samples.iter().map(|s| s.v_mps).fold(0.0, f64::max)
    }

    pub fn min_speed_mps(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.v_mps)
            .fold(f64::INFINITY, f64::min)
    }

    pub fn max_lateral_g(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.ay_mps2.abs())
            .fold(0.0, f64::max)
            / crate::G_MPS2
    }

    pub fn max_braking_g(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| (-s.ax_mps2).max(0.0))
            .fold(0.0, f64::max)
            / crate::G_MPS2
    }

    /// Balance `|alpha_f| - |alpha_r|` per phase averaged over all corners
    /// (weighted by the stations in each phase).
    pub fn balance_deg(&self) -> PhaseBalance {
        self.phase_mean(Sample::balance_deg)
    }

    /// Normalised balance per phase averaged over all corners
    /// ([`Sample::balance_norm_deg`]): what the troubleshooter aims with.
    pub fn balance_norm_deg(&self) -> PhaseBalance {
        self.phase_mean(Sample::balance_norm_deg)
    }

    fn phase_mean(&self, f: fn(&Sample) -> f64) -> PhaseBalance {
        let all: Vec<usize> = (0..self.corners.len()).collect();
        PhaseBalance {
            entry: self.mean_over(&all, &[0], f),
            mid: self.mean_over(&all, &[1], f),
            exit: self.mean_over(&all, &[2], f),
        }
    }

    /// Station mean of `f` over the given phases (0 entry, 1 mid, 2 exit)
    /// of the given corners (indices into `corners`); 0 when they hold no
    /// station.
    fn mean_over(&self, corners: &[usize], phases: &[usize], f: fn(&Sample) -> f64) -> f64 {
        let mut sum = 0.0;
        let mut n = 0usize;
        for &ci in corners {
            let ranges = self.phase_ranges(&self.corners[ci]);
            for &p in phases {
                for i in ranges[p].clone() {
                    sum += f(&self.samples[i]);
                    n += 1;
                }
            }
        }
        if n == 0 { 0.0 } else { sum / n as f64 }
    }

    /// Index ranges of the entry, mid and exit phases of a corner.
    pub fn phase_ranges(&self, c: &Corner) -> [std::ops::Range<usize>; 3] {
        [
            c.start_idx..c.mid_start_idx,
            c.mid_start_idx..c.mid_end_idx + 1,
            c.mid_end_idx + 1..c.end_idx + 1,
        ]
    }

    /// Index of the station at or just before distance `s` (wrapping on a
    /// closed lap).
    pub fn index_at_distance(&self, s_m: f64) -> usize {
        let s = if self.closed && self.distance_m > 0.0 {
            s_m.rem_euclid(self.distance_m)
        } else {
            s_m
        };
        match self
            .samples
            .binary_search_by(|p| p.s_m.partial_cmp(&s).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(i) => i,
            Err(0) => 0,
            Err(i) => (i - 1).min(self.samples.len().saturating_sub(1)),
        }
    }

    /// Index of the station at or just before lap time `t`.
    pub fn index_at_time(&self, t_s: f64) -> usize {
        match self
            .samples
            .binary_search_by(|p| p.t_s.partial_cmp(&t_s).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(i) => i,
            Err(0) => 0,
            Err(i) => (i - 1).min(self.samples.len().saturating_sub(1)),
        }
    }

    /// Find the corners from curvature and fill in their phases, apex speed,
    /// limit and balance. Called by the solver (and by importers of recorded
    /// laps) once the samples are complete.
    ///
    /// A corner is a run of stations with `|kappa| > 1/250 m` of one sign
    /// ([`crate::track::find_corner_runs`]: runs closer than 20 m merge,
    /// kinks under 10 m or 10 degrees are dropped). The apex is the slowest station; the
    /// mid phase is the part around the apex within 1 % of the minimum speed
    /// or within 10 % of the corner length each side, whichever is longer,
    /// but never the first or last 20 % of the corner; entry before, exit
    /// after.
    pub fn detect_corners(&mut self) {
        let n = self.samples.len();
        self.corners.clear();
        if n < 3 {
            return;
        }
        let s: Vec<f64> = self.samples.iter().map(|p| p.s_m).collect();
        let k: Vec<f64> = self.samples.iter().map(|p| p.curvature_per_m).collect();
        let merged: Vec<(usize, usize, i32)> = crate::track::find_corner_runs(&s, &k)
            .into_iter()
            .map(|r| (r.start_idx, r.end_idx, r.sign))
            .collect();
        for (number, (a, b, sg)) in merged.into_iter().enumerate() {
            let apex = (a..=b)
                .min_by(|&x, &y| {
                    self.samples[x]
                        .v_mps
                        .partial_cmp(&self.samples[y].v_mps)
                        .unwrap_or(std::cmp::Ordering::Equal)
                })
                .unwrap_or(a);
            let vmin = self.samples[apex].v_mps;
            let len = b - a + 1;
            let half = (len as f64 * 0.1).round() as usize;
            // The mid phase never takes the outer 20 % of the corner at either
            // end, so entry and exit always have stations of their own.
            let edge = (len as f64 * 0.2).floor() as usize;
            let (lo_bound, hi_bound) = if len >= 5 {
                (a + edge, b - edge)
            } else {
                (a, b)
            };
            let apex_c = apex.clamp(lo_bound, hi_bound);
            let mut ms = apex_c.saturating_sub(half).max(lo_bound);
            let mut me = (apex_c + half).min(hi_bound);
            while ms > lo_bound && self.samples[ms - 1].v_mps <= vmin * 1.01 {
                ms -= 1;
            }
            while me < hi_bound && self.samples[me + 1].v_mps <= vmin * 1.01 {
                me += 1;
            }
            let min_radius = (a..=b)
                .map(|k| 1.0 / self.samples[k].curvature_per_m.abs().max(1e-9))
                .fold(f64::INFINITY, f64::min);
            let mut corner = Corner {
                number: number + 1,
                direction: if sg > 0 {
                    Direction::Left
                } else {
                    Direction::Right
                },
                start_idx: a,
                apex_idx: apex,
                end_idx: b,
                mid_start_idx: ms,
                mid_end_idx: me,
                start_m: self.samples[a].s_m,
                apex_m: self.samples[apex].s_m,
                end_m: self.samples[b].s_m,
                min_radius_m: min_radius,
                min_speed_mps: vmin,
                limit: self.samples[apex].limit,
                balance_deg: PhaseBalance::default(),
                balance_norm_deg: PhaseBalance::default(),
            };
            corner.balance_deg = self.corner_balance(&corner);
            corner.balance_norm_deg = self.corner_balance_norm(&corner);
            self.corners.push(corner);
        }
    }

    /// Balance `|alpha_f| - |alpha_r|` of one corner per phase: the mean
    /// over the phase's stations; an empty phase takes the mid value (and an
    /// empty mid the apex's).
    pub fn corner_balance(&self, c: &Corner) -> PhaseBalance {
        self.corner_mean(c, Sample::balance_deg)
    }

    /// As [`Lap::corner_balance`] for the normalised balance.
    pub fn corner_balance_norm(&self, c: &Corner) -> PhaseBalance {
        self.corner_mean(c, Sample::balance_norm_deg)
    }

    fn corner_mean(&self, c: &Corner, f: fn(&Sample) -> f64) -> PhaseBalance {
        let ranges = self.phase_ranges(c);
        let avg = |r: std::ops::Range<usize>, fallback: f64| {
            if r.is_empty() {
                fallback
            } else {
                let len = r.len() as f64;
                r.map(|k| f(&self.samples[k])).sum::<f64>() / len
            }
        };
        let mid = avg(ranges[1].clone(), f(&self.samples[c.apex_idx]));
        PhaseBalance {
            entry: avg(ranges[0].clone(), mid),
            mid,
            exit: avg(ranges[2].clone(), mid),
        }
    }

    /// Sector times from the sample times and `sector_bounds_m`.
    pub fn compute_sectors(&mut self) {
        let mut bounds = vec![0.0];
        bounds.extend(
            self.sector_bounds_m
                .iter()
                .copied()
                .filter(|&b| b > 0.0 && b < self.distance_m),
        );
        let times: Vec<f64> = bounds
            .iter()
            .map(|&b| {
                let i = self.index_at_distance(b);
                let s0 = &self.samples[i];
                match self.samples.get(i + 1) {
                    Some(s1) if s1.s_m > s0.s_m => {
                        s0.t_s + (b - s0.s_m) / (s1.s_m - s0.s_m) * (s1.t_s - s0.t_s)
                    }
                    _ => s0.t_s,
                }
            })
            .collect();
        let mut out = Vec::with_capacity(times.len());
        for k in 0..times.len() {
            let end = if k + 1 < times.len() {
                times[k + 1]
            } else {
                self.lap_time_s
            };
            out.push(end - times[k]);
        }
        self.sectors_s = out;
    }
}
