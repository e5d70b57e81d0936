//! The setup troubleshooter: from a handling complaint to ranked setup
//! changes, each checked by the simulator.
//!
//! The chart knowledge (complaints, causes, cause-to-symptom rules, step
//! sizes) lives in `knowledge.toml` ([`kb`]). [`diagnose`] simulates the
//! baseline lap, then every modelled cause's remedy at its step and at its
//! larger step, and ranks them:
//!
//! * the complaint's *measure* is read from each lap ([`complaint_measure`]):
//!   the phase balance `Lap::balance_deg()` (deg, + = understeer) for
//!   understeer/oversteer complaints (slow/fast-corner complaints read only
//!   those corners, straight-line stability reads the fast corners,
//!   mid-corner complaints only the steady-cornering stations,
//!   [`complaint_stations`]), the braking tendency
//!   ([`BrakingStats::rear_tendency`]) together with the entry balance for
//!   braking complaints, the lap time for grip complaints; a changed car's
//!   balance and braking measures are read at the baseline's speeds
//!   ([`change_measure`]);
//! * `improvement` = how much the measure got better (deg, tendency units or
//!   seconds, positive = better);
//! * `score = improvement - K*dt` with `K = 10` points per second of lap
//!   time (a tenth of a second costs as much as a degree of balance; the
//!   braking measure counts 0.1 of braking tendency as one degree), and
//!   `score = -K*dt` for grip complaints;
//! * remedies that help (improvement above [`HELP_EPS`]) come first by score,
//!   then simulated ones that do not help, then modelled causes that could not
//!   be tried on this car, then advice the simulator cannot check.

pub mod aim;
pub mod kb;

pub use kb::{Cause, Complaint, Corners, KnowledgeBase, Measure, RemedyDir, Step, knowledge_base};

use crate::car::{Car, CarSpec, param_spec};
pub use crate::car::{ParamValue, car_value};
use crate::sim::{Lap, Limit, PhaseBalance, SimOptions};
use crate::track::Track;
use crate::{Error, InputError};
use serde::{Deserialize, Serialize};

/// Corner phase (or straight) a complaint belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    Straight,
    Braking,
    Entry,
    #[default]
    Mid,
    Exit,
}

impl Phase {
    pub fn as_str(&self) -> &'static str {
        match self {
            Phase::Straight => "straight",
            Phase::Braking => "braking",
            Phase::Entry => "entry",
            Phase::Mid => "mid",
            Phase::Exit => "exit",
        }
    }
}

/// One complaint of the knowledge base (only the fields the TUI needs here).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComplaintInfo {
    pub id: String,
    pub title: String,
    pub phase: Phase,
}

impl ParamValue {
    pub fn display(&self) -> String {
        match self {
            ParamValue::Number(x) => fmt_num(*x),
            ParamValue::Word(w) => w.clone(),
        }
    }
}

/// One key a remedy changes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamChange {
    pub key: String,
    pub old: Option<ParamValue>,
    pub new: ParamValue,
}

/// One candidate remedy, simulated or given as advice.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Remedy {
    /// Dotted car key, e.g. `setup.arb_front_nm_per_deg` (several joined
    /// with ` + `; empty when the cause has no key in the car format).
    pub parameter: String,
    /// The value before the change (None for non-numeric or absent keys).
    pub old_value: Option<f64>,
    /// The value tried.
    pub new_value: Option<f64>,
    /// The signed step tried.
    pub step: Option<f64>,
    pub unit: String,
    pub modelled: bool,
    pub lap_time_delta_s: Option<f64>,
    /// Balance change per phase [deg, + = more understeer] at the baseline
    /// lap's own speeds and accelerations ([`same_speed_lap`]): how the
    /// changed car feels driven the way the driver drove when complaining.
    pub balance_delta_deg: Option<PhaseBalance>,
    pub advice: String,
    /// The chart's wording of the cause.
    pub cause: String,
    /// Every key the remedy sets (apply with [`apply_remedy`]).
    pub changes: Vec<ParamChange>,
    /// The step as a percentage of the old value, for relative steps.
    pub step_percent: Option<f64>,
    /// This is the second, larger step of its cause.
    pub large_step: bool,
    /// Change of the complaint's measure, positive = the complaint got better
    /// (deg of balance, deg-equivalent for braking, or seconds for grip).
    pub improvement: Option<f64>,
    /// Ranking score (see the module documentation).
    pub score: Option<f64>,
    /// The simulator says it helps the complaint.
    pub helps: bool,
    /// Why it was not simulated (unmodelled, not applicable, at a limit).
    pub not_simulated_reason: Option<String>,
    /// Balance change of the new lap, driven at the new car's own limit
    /// (the solver spends any grip the change gains on more speed, braking
    /// or throttle, and the balance follows that). `balance_delta_deg` is
    /// the change at the baseline lap's speeds and accelerations.
    pub lap_balance_delta_deg: Option<PhaseBalance>,
    /// Normalised balance per phase with the change, at the baseline lap's
    /// speeds [deg] (balance complaints).
    pub balance_after_deg: Option<PhaseBalance>,
    /// Distance of the complaint's phase balance from the target with the
    /// change [deg] (balance complaints).
    pub distance_to_target_after_deg: Option<f64>,
    /// The size was searched along the parameter ([`aim::size_remedy`]).
    pub sized: bool,
    /// Same-speed evaluations the size search used (each a model
    /// evaluation per station of the baseline lap, no lap solve).
    pub search_evaluations: usize,
}

#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Diagnosis {
    pub complaint: String,
    pub phase: Phase,
    /// Ranked: the most helpful modelled remedies first, advice after.
    pub remedies: Vec<Remedy>,
    pub title: String,
    pub measure: Measure,
    /// What the measure is, in words, with its unit.
    pub measure_description: String,
    pub baseline_lap_time_s: f64,
    pub baseline_balance_deg: PhaseBalance,
    /// The complaint's measure on the baseline lap (None for `measure = none`).
    pub baseline_measure: Option<f64>,
    pub baseline_braking: BrakingStats,
    pub car_name: String,
    pub track_name: String,
    /// Normalised balance per phase of the baseline lap [deg].
    pub baseline_balance_norm_deg: PhaseBalance,
    /// The driver's target normalised balance per phase [deg].
    pub target_balance_deg: PhaseBalance,
    /// The complaint's phase balance minus its target on the baseline [deg]
    /// (balance complaints), and its distance `|.|`.
    pub baseline_off_target_deg: Option<f64>,
    /// False when the baseline lap does not show the complaint (its phase
    /// balance within [`TARGET_BAND_DEG`] of the target, or beyond it the
    /// other way); `note` then says so with the figure.
    pub shows_complaint: bool,
    pub note: Option<String>,
}

/// Band around the target inside which a phase does not show a balance
/// complaint [deg] (the slip panel's neutral band).
pub const TARGET_BAND_DEG: f64 = crate::sim::lap::NEUTRAL_DEG;
/// Distances to the target closer than this are the same to a driver
/// [deg]: remedies are ranked by their distance after the change in these
/// steps, then by score, so one landing farther never ranks above one
/// landing nearer (by more than this).
pub const DISTANCE_RESOLUTION_DEG: f64 = 0.1;

/// Lap-time weight of the score [points per second].
pub const LAP_TIME_WEIGHT_PER_S: f64 = 10.0;
/// Degrees of balance one unit of braking tendency counts as.
pub const BRAKING_WEIGHT: f64 = 10.0;
/// Smallest improvement that counts as helping: 1e-3 deg (or deg-equivalent
/// for braking) or 1 ms for grip (well above the solver's round-off, below any change a
/// driver could feel).
pub const HELP_EPS: f64 = 1e-3;

/// Every complaint in the knowledge base.
pub fn complaints() -> Vec<ComplaintInfo> {
    knowledge_base()
        .complaints
        .iter()
        .map(|c| ComplaintInfo {
            id: c.id.clone(),
            title: c.title.clone(),
            phase: c.phase,
        })
        .collect()
}

// ------------------------------------------------------------ text matching

fn canonical(word: &str) -> String {
    let w = word;
    let mapped = match w {
        "understeer" | "understeers" | "understeering" | "push" | "pushes" | "pushing"
        | "plough" | "ploughs" | "plow" | "plows" | "washes" | "wash" => "understeer",
        "oversteer" | "oversteers" | "oversteering" | "loose" | "snap" | "snaps" | "snappy"
        | "spin" | "spins" | "spinning" | "tail" => "oversteer",
        "brake" | "brakes" | "braking" => "brake",
        "entry" | "turnin" | "entering" => "entry",
        "exit" | "exits" | "exiting" | "throttle" | "power" => "exit",
        "mid" | "middle" | "apex" | "midcorner" => "mid",
        "straight" | "straights" => "straight",
        "bump" | "bumps" | "bumpy" => "bump",
        "tyre" | "tyres" | "tire" | "tires" => "tyre",
        _ => "",
    };
    if !mapped.is_empty() {
        return mapped.to_string();
    }
    let mut s = w.to_string();
    for suf in ["ing", "es", "ed", "s"] {
        if s.len() > 4 && s.ends_with(suf) {
            s.truncate(s.len() - suf.len());
            break;
        }
    }
    s
}

const STOPWORDS: &[&str] = &[
    "the", "a", "an", "it", "its", "is", "car", "my", "i", "me", "very", "really", "bit", "quite",
    "feels", "feel", "seems", "when", "with", "of", "to", "and", "so", "just", "too", "much",
    "lot", "on", "at", "in", "into", "out", "corner", "corners", "of", "there", "this", "has",
];

fn tokens(text: &str) -> Vec<String> {
    let cleaned: String = text
        .to_lowercase()
        .replace(['\'', '’'], "")
        .replace("turn-in", "turnin")
        .replace("turn in", "turnin")
        .replace("mid-corner", "midcorner")
        .chars()
        .map(|c| if c.is_alphanumeric() { c } else { ' ' })
        .collect();
    let mut out: Vec<String> = cleaned
        .split_whitespace()
        .filter(|w| !STOPWORDS.contains(w))
        .map(canonical)
        .collect();
    out.sort();
    out.dedup();
    out
}

/// Dice similarity of two token sets.
fn dice(a: &[String], b: &[String]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return 0.0;
    }
    let common = a.iter().filter(|x| b.contains(x)).count();
    2.0 * common as f64 / (a.len() + b.len()) as f64
}

/// How well `text` matches each complaint (0..1), best first.
pub fn match_scores(text: &str) -> Vec<(String, f64)> {
    let q = tokens(text);
    let trimmed = text.trim().to_lowercase();
    let mut scores: Vec<(String, f64)> = knowledge_base()
        .complaints
        .iter()
        .map(|c| {
            if trimmed == c.id {
                return (c.id.clone(), 2.0);
            }
            let mut best = dice(&q, &tokens(&c.id.replace('-', " ")));
            for p in std::iter::once(&c.title).chain(c.words.iter()) {
                if p.to_lowercase() == trimmed {
                    best = best.max(1.5);
                }
                best = best.max(dice(&q, &tokens(p)));
            }
            (c.id.clone(), best)
        })
        .collect();
    scores.sort_by(|a, b| b.1.total_cmp(&a.1));
    scores
}

/// Text similarity below which a complaint is not "close" to what the
/// driver typed (0..1, see [`closest_complaints`]).
pub const SIMILAR_MIN: f64 = 0.5;

/// The complaints closest to `text` by text similarity, best first, at most
/// three, each at least [`SIMILAR_MIN`]: the larger of the concept-word Dice
/// overlap ([`match_scores`]) and the normalised Levenshtein similarity
/// (`strsim`) of the lower-cased text against the complaint's id, title and
/// driver phrases, whole and word by word (so a typo such as "understeer"
/// still finds understeer). Empty when nothing is close.
pub fn closest_complaints(text: &str) -> Vec<(String, f64)> {
    let q = text.trim().to_lowercase();
    let q_words: Vec<&str> = q.split_whitespace().filter(|w| w.len() > 3).collect();
    let dice: std::collections::HashMap<String, f64> = match_scores(text).into_iter().collect();
    let mut out: Vec<(String, f64)> = knowledge_base()
        .complaints
        .iter()
        .map(|c| {
            let phrases = std::iter::once(c.id.replace('-', " "))
                .chain(std::iter::once(c.title.to_lowercase()))
                .chain(c.words.iter().map(|w| w.to_lowercase()));
            let mut best = dice.get(&c.id).copied().unwrap_or(0.0).min(1.0);
            for p in phrases {
                best = best.max(strsim::normalized_levenshtein(&q, &p));
                // A long word of the text against the phrase's words: counts
                // half, so one shared word is a hint, not a match.
                for w in &q_words {
                    for pw in p.split_whitespace().filter(|w| w.len() > 3) {
                        best = best.max(0.6 * strsim::normalized_levenshtein(w, pw));
                    }
                }
            }
            (c.id.clone(), best)
        })
        .filter(|(_, s)| *s >= SIMILAR_MIN)
        .collect();
    out.sort_by(|a, b| b.1.total_cmp(&a.1));
    out.truncate(3);
    out
}

/// Match free text (an id or a driver's words) to a complaint id.
///
/// Words are lower-cased, stripped of punctuation and stop words, reduced
/// to a crude stem and mapped onto concepts (push/plough -> understeer,
/// loose/snap -> oversteer, throttle/power -> exit, ...); the complaint whose
/// id, title or driver phrase has the highest Dice overlap wins if it
/// reaches 0.5 and beats the runner-up. Otherwise the error holds the
/// closest complaints by text similarity ([`closest_complaints`]), possibly
/// none.
pub fn match_complaint(text: &str) -> Result<String, Vec<String>> {
    let scores = match_scores(text);
    let closest = || closest_complaints(text).into_iter().map(|s| s.0).collect();
    match (scores.first(), scores.get(1)) {
        (Some(best), second) if best.1 >= 0.5 => {
            if second.is_none_or(|s| best.1 > s.1 + 1e-9) {
                Ok(best.0.clone())
            } else {
                Err(closest())
            }
        }
        _ => Err(closest()),
    }
}

// ------------------------------------------------------------ lap measures

/// Utilisation difference `util_rear - util_front` [-] at which a
/// braking-limited station counts wholly as one axle's in the rear-first
/// share ([`BrakingStats::rear_share_smooth`]); nearer the tie it counts in
/// proportion. Two hundredths of the limit: the utilisation one station of
/// a braking zone moves by when a setup change moves the braking point by a
/// fraction of a step, so that a station passing through the tie moves the
/// share by no more than the utilisations themselves move.
pub const BRAKING_TIE_UTIL: f64 = 0.02;

/// Which axle saturates first under braking, over the lap's stations.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct BrakingStats {
    /// Stations limited by braking with the front saturating first.
    pub front_first: usize,
    /// Stations limited by braking with the rear saturating first.
    pub rear_first: usize,
    /// Mean `util_rear - util_front` over those stations.
    pub mean_util_rear_minus_front: f64,
    /// Mean over those stations of `clamp((util_rear - util_front) /
    /// BRAKING_TIE_UTIL, -1, 1)`: the rear-first minus front-first share with
    /// the stations near the tie weighted by how far the axles are apart.
    pub rear_share_smooth: f64,
}

impl BrakingStats {
    pub fn from_lap(lap: &Lap) -> BrakingStats {
        let mut st = BrakingStats::default();
        let (mut sum, mut share) = (0.0, 0.0);
        for s in &lap.samples {
            match s.limit {
                Limit::BrakingFront => st.front_first += 1,
                Limit::BrakingRear => st.rear_first += 1,
                _ => continue,
            }
            let d = s.util_rear - s.util_front;
            sum += d;
            share += (d / BRAKING_TIE_UTIL).clamp(-1.0, 1.0);
        }
        let n = st.front_first + st.rear_first;
        if n > 0 {
            st.mean_util_rear_minus_front = sum / n as f64;
            st.rear_share_smooth = share / n as f64;
        }
        st
    }

    pub fn stations(&self) -> usize {
        self.front_first + self.rear_first
    }

    /// Share of braking-limited stations where the rear saturates first.
    pub fn rear_share(&self) -> f64 {
        let n = self.stations();
        if n == 0 {
            0.0
        } else {
            self.rear_first as f64 / n as f64
        }
    }

    /// Rear-first tendency: `rear_share_smooth + mean(util_r - util_f)`, in
    /// [-2, 2]; positive = the rear is the axle nearer its limit under
    /// braking (unstable), negative = the front (stable, the front may lock).
    /// Both terms move continuously with the setup: a station whose axles
    /// are within [`BRAKING_TIE_UTIL`] of each other counts in proportion
    /// (the plain count `(rear_first - front_first)/n` jumps by `2/n` when
    /// one such station changes sides, which a tiny change of the speed
    /// trace can do), and the utilisation term moves with brake bias even
    /// when every station stays limited by the same axle.
    pub fn rear_tendency(&self) -> f64 {
        if self.stations() == 0 {
            return 0.0;
        }
        self.rear_share_smooth + self.mean_util_rear_minus_front
    }
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

/// Indices of the lap's corners in the slow/fast half (apex speed at or
/// below / above the median apex speed). Falls back to all corners when the
/// half is empty.
pub fn corner_subset(lap: &Lap, corners: Corners) -> Vec<usize> {
    let all: Vec<usize> = (0..lap.corners.len()).collect();
    let mut speeds: Vec<f64> = lap.corners.iter().map(|c| c.min_speed_mps).collect();
    let Some(med) = median(&mut speeds) else {
        return all;
    };
    let sel: Vec<usize> = match corners {
        Corners::All => return all,
        Corners::Slow => all
            .iter()
            .copied()
            .filter(|&i| lap.corners[i].min_speed_mps <= med)
            .collect(),
        Corners::Fast => all
            .iter()
            .copied()
            .filter(|&i| lap.corners[i].min_speed_mps > med)
            .collect(),
    };
    if sel.is_empty() { all } else { sel }
}

fn phase_index(p: Phase) -> Option<usize> {
    match p {
        Phase::Entry => Some(0),
        Phase::Mid => Some(1),
        Phase::Exit => Some(2),
        _ => None,
    }
}

/// The balance a complaint reads [deg, + = understeer]: `Lap::balance_deg()`
/// of its phase for all corners; the same phase over the slow or fast
/// corners only; for a straight-line complaint the mean over all phases of
/// the fast corners (where aero loads dominate).
///
/// Mid-corner complaints read the corners' *steady-cornering* stations (see
/// [`complaint_stations`]).
pub fn complaint_balance(lap: &Lap, c: &Complaint) -> f64 {
    let idx = complaint_stations(lap, c);
    if idx.is_empty() {
        return 0.0;
    }
    idx.iter()
        .map(|&i| lap.samples[i].balance_norm_deg())
        .sum::<f64>()
        / idx.len() as f64
}

/// Largest `|ax| / |ay|` of a steady-cornering station: the longitudinal
/// demand under a tenth of the lateral, so the friction ellipse leaves the
/// lateral capacity within 0.5 % of pure cornering (`1 - sqrt(1 - 0.1^2)`).
/// The first station of a corner exit, at the apex speed but already under
/// power (`|ax|/|ay|` 0.3-0.45 on the shipped cars at 5-10 m steps), is
/// not one: its balance is the rear's traction, which the chart's
/// mid-corner rules (weight distribution, bars, springs in steady state)
/// are not about.
pub const STEADY_AX_RATIO: f64 = 0.1;

/// The stations (indices) a complaint's balance averages: the phase's
/// stations of the selected corners ([`complaint_selection`]); for a
/// mid-corner complaint only the mid phase's steady-cornering stations
/// (`|ax| <= STEADY_AX_RATIO |ay|`), or the whole mid phase of a corner
/// that has none.
pub fn complaint_stations(lap: &Lap, c: &Complaint) -> Vec<usize> {
    let (corners, phases) = complaint_selection(lap, c);
    let steady = |i: &usize| {
        let s = &lap.samples[*i];
        s.ax_mps2.abs() <= STEADY_AX_RATIO * s.ay_mps2.abs()
    };
    let mut out = Vec::new();
    for &ci in &corners {
        let ranges = lap.phase_ranges(&lap.corners[ci]);
        for &p in &phases {
            let all = ranges[p].clone();
            if c.phase == Phase::Mid && all.clone().any(|i| steady(&i)) {
                out.extend(all.filter(steady));
            } else {
                out.extend(all);
            }
        }
    }
    out
}

/// The corners (indices) and phases (0 entry, 1 mid, 2 exit) whose stations
/// a complaint's balance averages (see [`complaint_balance`]).
pub fn complaint_selection(lap: &Lap, c: &Complaint) -> (Vec<usize>, Vec<usize>) {
    match (phase_index(c.phase), c.corners) {
        (Some(p), sub) => (corner_subset(lap, sub), vec![p]),
        (None, sub) => {
            let sub = if sub == Corners::All {
                Corners::Fast
            } else {
                sub
            };
            (corner_subset(lap, sub), vec![0, 1, 2])
        }
    }
}

/// The target a complaint's balance aims for [deg]: its phase's target; a
/// straight-line complaint (all phases of the fast corners) the mean of the
/// three.
pub fn complaint_target(c: &Complaint, t: &PhaseBalance) -> f64 {
    match c.phase {
        Phase::Entry => t.entry,
        Phase::Mid => t.mid,
        Phase::Exit => t.exit,
        Phase::Straight | Phase::Braking => (t.entry + t.mid + t.exit) / 3.0,
    }
}

/// A complaint judged by its distance to a balance target.
pub fn is_balance_complaint(c: &Complaint) -> bool {
    matches!(c.measure, Measure::Understeer | Measure::Oversteer)
}

fn entry_balance(lap: &Lap) -> f64 {
    lap.balance_norm_deg().entry
}

/// The complaint's measure on a lap, oriented so that *larger is worse*:
/// understeer: balance; oversteer: -balance; braking-rear:
/// `BRAKING_WEIGHT * rear_tendency - entry balance` (the rear saturating
/// first in a straight line, and oversteer while braking into the corner);
/// braking-front: the negative of that; grip: lap time. None for
/// `measure = none`.
pub fn complaint_measure(lap: &Lap, c: &Complaint) -> Option<f64> {
    match c.measure {
        Measure::Understeer => Some(complaint_balance(lap, c)),
        Measure::Oversteer => Some(-complaint_balance(lap, c)),
        Measure::BrakingRear => {
            Some(BRAKING_WEIGHT * BrakingStats::from_lap(lap).rear_tendency() - entry_balance(lap))
        }
        Measure::BrakingFront => {
            Some(-BRAKING_WEIGHT * BrakingStats::from_lap(lap).rear_tendency() + entry_balance(lap))
        }
        Measure::Grip => Some(lap.lap_time_s),
        Measure::None => None,
    }
}

/// A complaint's phase as its measure reads it.
fn phase_words(p: Phase) -> String {
    match p {
        Phase::Mid => format!("mid (steady-cornering stations, |ax| <= {STEADY_AX_RATIO} |ay|)"),
        other => other.as_str().to_string(),
    }
}

/// The measure described in words.
pub fn measure_description(c: &Complaint) -> String {
    let corners = match c.corners {
        Corners::All => "all corners",
        Corners::Slow => "slow corners (apex speed at or below the median)",
        Corners::Fast => "fast corners (apex speed above the median)",
    };
    match c.measure {
        Measure::Understeer => format!(
            "{} balance over {corners} [deg, + = understeer]: should go down",
            phase_words(c.phase)
        ),
        Measure::Oversteer if c.phase == Phase::Straight => {
            "balance over all phases of the fast corners [deg, + = understeer]: should go up (more stable at speed)".to_string()
        }
        Measure::Oversteer => format!(
            "{} balance over {corners} [deg, + = understeer]: should go up (less oversteer)",
            phase_words(c.phase)
        ),
        Measure::BrakingRear => format!("{BRAKING_WEIGHT} x rear-first braking tendency at the baseline's braking-limited stations (share rear-first minus front-first, stations within {BRAKING_TIE_UTIL} utilisation of a tie counted in proportion, plus mean util_rear - util_front) minus the entry balance [deg]: should go down"),
        Measure::BrakingFront => format!("{BRAKING_WEIGHT} x front-first braking tendency at the baseline's braking-limited stations (share front-first minus rear-first, near-ties in proportion, plus mean util_front - util_rear) plus the entry balance [deg]: should go down"),
        Measure::Grip => "lap time [s]: should go down".to_string(),
        Measure::None => "not measurable in the quasi-steady model".to_string(),
    }
}

/// Improvement of a measure (positive = better) to ranking score.
pub fn score(measure: Measure, improvement: f64, lap_time_delta_s: f64) -> f64 {
    let k = LAP_TIME_WEIGHT_PER_S;
    match measure {
        Measure::Grip => -k * lap_time_delta_s,
        _ => improvement - k * lap_time_delta_s,
    }
}

// ------------------------------------------------------------ car values

/// Evaluate a `when` condition (`key=word`, `key>number`, `key<number`).
pub fn condition_holds(car: &Car, cond: &str) -> bool {
    if let Some((k, v)) = cond.split_once('=') {
        return matches!(car_value(car, k.trim()), Some(ParamValue::Word(w)) if w == v.trim());
    }
    for (op, gt) in [('>', true), ('<', false)] {
        if let Some((k, v)) = cond.split_once(op) {
            let (Some(ParamValue::Number(x)), Ok(lim)) =
                (car_value(car, k.trim()), v.trim().parse::<f64>())
            else {
                return false;
            };
            return if gt { x > lim } else { x < lim };
        }
    }
    false
}

/// Apply a remedy's changes to a car spec (then `spec.build()`).
pub fn apply_remedy(spec: &mut CarSpec, remedy: &Remedy) -> Result<(), InputError> {
    for ch in &remedy.changes {
        spec.set(&ch.key, ch.new.to_toml())?;
    }
    Ok(())
}

fn fmt_num(x: f64) -> String {
    let a = x.abs();
    let s = if a >= 100.0 {
        format!("{x:.0}")
    } else if a >= 10.0 {
        format!("{x:.1}")
    } else if a >= 1.0 {
        format!("{x:.2}")
    } else {
        format!("{x:.3}")
    };
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Round a stepped value to a sensible resolution so setups stay readable.
pub(crate) fn round_to(x: f64, res: f64) -> f64 {
    if res > 0.0 {
        (x / res).round() * res
    } else {
        x
    }
}

// ------------------------------------------------------------ planning

/// A remedy before simulation: a fixed change (`spec`), or a cause whose
/// size is searched first (`sized`, balance complaints).
struct Plan {
    remedy: Remedy,
    spec: Option<CarSpec>,
    sized: Option<&'static Cause>,
}

fn advice_remedy(cause: &Cause, reason: String, modelled: bool) -> Remedy {
    Remedy {
        parameter: cause.parameters.join(" + "),
        old_value: None,
        new_value: None,
        step: None,
        unit: String::new(),
        modelled,
        lap_time_delta_s: None,
        balance_delta_deg: None,
        advice: cause.advice.clone(),
        cause: cause.text.clone(),
        changes: Vec::new(),
        step_percent: None,
        large_step: false,
        improvement: None,
        score: None,
        helps: false,
        not_simulated_reason: Some(reason),
        lap_balance_delta_deg: None,
        balance_after_deg: None,
        distance_to_target_after_deg: None,
        sized: false,
        search_evaluations: 0,
    }
}

/// Fill a remedy's change fields (old and new value, step, percentage,
/// unit) from its first change.
fn fill_change(kb: &KnowledgeBase, r: &mut Remedy, changes: Vec<ParamChange>) {
    if let Some(first) = changes.first() {
        if let (Some(ParamValue::Number(a)), ParamValue::Number(b)) = (&first.old, &first.new) {
            r.old_value = Some(*a);
            r.new_value = Some(*b);
            r.step = Some(b - a);
            r.step_percent = None;
            if let Some(st) = kb.step(&first.key)
                && st.is_relative()
                && a.abs() > 1e-9
            {
                r.step_percent = Some((b - a) / a.abs() * 100.0);
            }
        }
        r.unit = param_spec(&first.key)
            .map(|p| p.unit.to_string())
            .unwrap_or_default();
    }
    r.changes = changes;
}

/// The changes of a cause's remedy at the normal (`large = false`) or the
/// larger step, or why it cannot be tried on this car.
pub fn remedy_changes(
    kb: &KnowledgeBase,
    car: &Car,
    cause: &Cause,
    large: bool,
) -> Result<Option<Vec<ParamChange>>, String> {
    let mut out = Vec::new();
    for key in &cause.parameters {
        let old = car_value(car, key);
        if cause.remedy == RemedyDir::Set {
            let current = match &old {
                Some(ParamValue::Word(w)) => w.clone(),
                _ => return Err(format!("{key} has no word value on this car")),
            };
            if current != cause.too {
                return Err(format!(
                    "does not apply: {key} is `{current}`, not `{}`",
                    cause.too
                ));
            }
            let target = if large {
                match &cause.value_large {
                    Some(v) => v.clone(),
                    None => return Ok(None),
                }
            } else {
                cause.value.clone().ok_or("no value to set")?
            };
            out.push(ParamChange {
                key: key.clone(),
                old,
                new: ParamValue::Word(target),
            });
            continue;
        }
        let sign = match cause.remedy {
            RemedyDir::Increase => 1.0,
            RemedyDir::Decrease => -1.0,
            _ => return Err("nothing to step".to_string()),
        };
        let spec = param_spec(key).ok_or_else(|| format!("{key} is not a tunable key"))?;
        let step = kb
            .step(key)
            .ok_or_else(|| format!("no step size for {key} in the knowledge base"))?;
        let x0 = match old {
            Some(ParamValue::Number(x)) => x,
            _ => {
                return Err(format!(
                    "{key} is not set on this car (for brake bias: the ideal distribution); set it to try this"
                ));
            }
        };
        let amount = if large { step.large } else { step.step };
        let delta = if step.is_relative() {
            if x0.abs() > 1e-9 {
                x0.abs() * amount / 100.0
            } else {
                spec.step * amount / step.step
            }
        } else {
            amount
        };
        let res = if step.is_relative() {
            spec.step / 10.0
        } else {
            step.step / 100.0
        };
        let x1 = round_to(x0 + sign * delta, res).clamp(spec.min, spec.max);
        if (x1 - x0).abs() < 1e-12 {
            return Err(format!(
                "{key} = {} is already at the {} of its range [{}, {}] {}",
                fmt_num(x0),
                if sign > 0.0 { "top" } else { "bottom" },
                fmt_num(spec.min),
                fmt_num(spec.max),
                spec.unit
            ));
        }
        out.push(ParamChange {
            key: key.clone(),
            old: Some(ParamValue::Number(x0)),
            new: ParamValue::Number(x1),
        });
    }
    Ok(Some(out))
}

fn plan_causes(
    kb: &'static KnowledgeBase,
    c: &'static Complaint,
    spec: &CarSpec,
    car: &Car,
) -> Vec<Plan> {
    let mut plans = Vec::new();
    for cause in &c.causes {
        if !cause.modelled || c.measure == Measure::None || cause.parameters.is_empty() {
            let why = if cause.modelled {
                c.why.as_deref()
            } else {
                cause.why.as_deref()
            };
            plans.push(Plan {
                remedy: advice_remedy(cause, kb.reason(why), false),
                spec: None,
                sized: None,
            });
            continue;
        }
        if let Some(w) = &cause.when
            && !condition_holds(car, w)
        {
            plans.push(Plan {
                remedy: advice_remedy(
                    cause,
                    format!("does not apply to this car (needs {w})"),
                    true,
                ),
                spec: None,
                sized: None,
            });
            continue;
        }
        // Balance complaints: one remedy per cause, sized by the search.
        if is_balance_complaint(c) {
            let mut r = advice_remedy(cause, String::new(), true);
            match remedy_changes(kb, car, cause, false) {
                Err(why) => {
                    r.not_simulated_reason = Some(why);
                    plans.push(Plan {
                        remedy: r,
                        spec: None,
                        sized: None,
                    });
                }
                Ok(None) => {}
                Ok(Some(changes)) => {
                    r.not_simulated_reason = None;
                    r.sized = true;
                    fill_change(kb, &mut r, changes);
                    plans.push(Plan {
                        remedy: r,
                        spec: None,
                        sized: Some(cause),
                    });
                }
            }
            continue;
        }
        for large in [false, true] {
            match remedy_changes(kb, car, cause, large) {
                Err(why) => {
                    if !large {
                        plans.push(Plan {
                            remedy: advice_remedy(cause, why, true),
                            spec: None,
                            sized: None,
                        });
                    }
                    break;
                }
                Ok(None) => {}
                Ok(Some(changes)) => {
                    let mut s = spec.clone();
                    let mut r = advice_remedy(cause, String::new(), true);
                    r.not_simulated_reason = None;
                    r.large_step = large;
                    let mut ok = true;
                    for ch in &changes {
                        if s.set(&ch.key, ch.new.to_toml()).is_err() {
                            ok = false;
                        }
                    }
                    fill_change(kb, &mut r, changes);
                    plans.push(Plan {
                        remedy: r,
                        spec: if ok { Some(s) } else { None },
                        sized: None,
                    });
                }
            }
        }
    }
    plans
}

/// The baseline lap driven by another car: the same speed, longitudinal
/// and lateral acceleration at every station, with that car's wheel loads,
/// slip angles, steer and axle utilisation. This is what a setup change does
/// to the handling before the driver uses any grip it gains, and so what a
/// driver's complaint about balance compares. Corners, phases, limits and
/// times stay the baseline's. For the car that drove the lap it reproduces
/// the lap. None if the lap does not match the track resampled at `step_m`.
pub fn same_speed_lap(car: &Car, track: &Track, step_m: f64, lap: &Lap) -> Option<Lap> {
    same_speed_lap_on(car, &track.resampled(step_m), lap)
}

/// [`same_speed_lap`] on the track already resampled at the lap's step
/// (a [`Course`](crate::sim::Course)'s stations: no resampling per remedy).
pub fn same_speed_lap_on(car: &Car, tr: &Track, lap: &Lap) -> Option<Lap> {
    use crate::vehicle::{Conditions, VehicleModel};
    if tr.stations.len() != lap.samples.len() {
        return None;
    }
    let m = VehicleModel::new(car);
    let mut out = lap.clone();
    for (s, st) in out.samples.iter_mut().zip(&tr.stations) {
        let cond = Conditions::at(st);
        let state = m.evaluate(s.v_mps, s.ax_mps2, s.ay_mps2, &cond);
        let b = m.balance(&state, &cond, s.ay_mps2);
        s.alpha_f_deg = b.alpha_f_rad.to_degrees();
        s.alpha_r_deg = b.alpha_r_rad.to_degrees();
        s.alpha_f_peak_deg = b.alpha_f_peak_rad.to_degrees();
        s.alpha_r_peak_deg = b.alpha_r_peak_rad.to_degrees();
        s.steer_road_deg = b.steer_rad.to_degrees();
        s.steer_wheel_deg = s.steer_road_deg * m.steering_ratio;
        s.load_n = VehicleModel::wheel_loads(&state, s.ay_mps2);
        s.util_front = state.front.utilisation();
        s.util_rear = state.rear.utilisation();
    }
    let balances: Vec<(PhaseBalance, PhaseBalance)> = out
        .corners
        .iter()
        .map(|c| (out.corner_balance(c), out.corner_balance_norm(c)))
        .collect();
    for (c, (b, n)) in out.corners.iter_mut().zip(balances) {
        c.balance_deg = b;
        c.balance_norm_deg = n;
    }
    Some(out)
}

/// Per-phase balance of [`same_speed_lap`].
pub fn same_speed_balance(
    car: &Car,
    track: &Track,
    step_m: f64,
    lap: &Lap,
) -> Option<PhaseBalance> {
    same_speed_lap(car, track, step_m, lap).map(|l| l.balance_deg())
}

/// The complaint's measure for a changed car: balance and braking
/// complaints read it at the baseline's speeds (`same`, from
/// [`same_speed_lap`]): the balance there, and which axle is nearer its
/// limit at the baseline's braking-limited stations with the changed car's
/// utilisations (continuous in the setup: the stations stay the
/// baseline's, so no station joins or leaves the braking zones because the
/// changed car's own speed trace moved by a fraction of a step); grip
/// complaints read the new lap time (`lap`).
pub fn change_measure(lap: &Lap, same: &Lap, c: &Complaint) -> Option<f64> {
    match c.measure {
        Measure::Understeer | Measure::Oversteer | Measure::BrakingRear | Measure::BrakingFront => {
            complaint_measure(same, c)
        }
        Measure::Grip | Measure::None => complaint_measure(lap, c),
    }
}

/// What one simulated lap gives the doctor.
#[derive(Debug, Clone)]
struct Outcome {
    lap_time_s: f64,
    /// Normalised balance of the new limit lap.
    balance: PhaseBalance,
    measure: Option<f64>,
    /// Normalised balance at the baseline's speeds.
    same_speed: Option<PhaseBalance>,
    /// The complaint's phase balance at the baseline's speeds.
    phase_balance: Option<f64>,
    /// The changes a size search chose.
    changes: Option<Vec<ParamChange>>,
    evaluations: usize,
}

fn outcome(lap: &Lap, c: &Complaint) -> Outcome {
    Outcome {
        lap_time_s: lap.lap_time_s,
        balance: lap.balance_norm_deg(),
        measure: complaint_measure(lap, c),
        same_speed: None,
        phase_balance: is_balance_complaint(c).then(|| complaint_balance(lap, c)),
        changes: None,
        evaluations: 0,
    }
}

fn delta(a: &PhaseBalance, b: &PhaseBalance) -> PhaseBalance {
    PhaseBalance {
        entry: a.entry - b.entry,
        mid: a.mid - b.mid,
        exit: a.exit - b.exit,
    }
}

/// `f` over `items` in parallel (scoped threads, one per core, at most 4),
/// in order. Each thread takes the next item as it finishes one: a
/// diagnosis's items cost 0 (advice only) to about 3 ms (a sized remedy),
/// so fixed chunks left one thread with six sized remedies and the other
/// with three. Not rayon (which `study` uses): `par_iter().with_max_len(1)`
/// here measured 1.5-2.5 ms slower a `mid-understeer` diagnosis (criterion,
/// alternating runs, 21.4-23.1 against 19.6-20.5 ms), perhaps its idle
/// workers spinning beside the next diagnosis's sequential baseline lap.
fn par_map<T: Sync, R: Send>(items: &[T], f: impl Fn(&T) -> R + Sync) -> Vec<R> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let threads = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .clamp(1, 4)
        .min(items.len().max(1));
    if threads <= 1 {
        return items.iter().map(&f).collect();
    }
    let next = AtomicUsize::new(0);
    let (f, next) = (&f, &next);
    let mut done: Vec<(usize, R)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(move || {
                    let mut out = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        let Some(item) = items.get(i) else {
                            return out;
                        };
                        out.push((i, f(item)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().expect("doctor worker thread panicked"))
            .collect()
    });
    done.sort_unstable_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, r)| r).collect()
}

/// What a remedy job needs besides its plan.
struct Ctx<'a> {
    kb: &'static KnowledgeBase,
    c: &'static Complaint,
    spec: &'a CarSpec,
    car: &'a Car,
    /// The track at the step, built once for every remedy.
    course: &'a crate::sim::Course,
    opts: &'a SimOptions,
    base_lap: &'a Lap,
    target_deg: f64,
}

/// Run one plan: size it (balance complaints), simulate the lap of the
/// change and read its measures.
fn run_plan(x: &Ctx, plan: &Plan) -> Option<Result<Outcome, String>> {
    let (car, changes, evaluations) = match (plan.sized, &plan.spec) {
        (Some(cause), _) => {
            let sized = match aim::size_remedy(
                x.kb,
                x.c,
                cause,
                x.spec,
                x.car,
                x.course.stations_track(),
                x.base_lap,
                x.target_deg,
            ) {
                Ok(s) => s,
                Err(e) => return Some(Err(e)),
            };
            // The search built the car of the size it chose (the spec
            // with its changes set).
            (Ok(sized.car), Some(sized.changes), sized.evaluations)
        }
        (None, Some(s)) => (s.build().map_err(|e| e.to_string()), None, 0),
        (None, None) => return None,
    };
    let run = || -> Result<Outcome, String> {
        let car = car?;
        let lap =
            crate::sim::simulate_course(&car, x.course, x.opts.mode).map_err(|e| e.to_string())?;
        let mut o = outcome(&lap, x.c);
        if let Some(same) = same_speed_lap_on(&car, x.course.stations_track(), x.base_lap) {
            o.same_speed = Some(same.balance_norm_deg());
            o.measure = change_measure(&lap, &same, x.c);
            o.phase_balance = is_balance_complaint(x.c).then(|| complaint_balance(&same, x.c));
        }
        o.changes = changes;
        o.evaluations = evaluations;
        Ok(o)
    };
    Some(run())
}

/// Try every modelled remedy of `complaint_id` on `spec` around `track`,
/// aiming for the car's own target balance (`[driver] target_balance_deg`,
/// neutral by default).
pub fn diagnose(
    spec: &CarSpec,
    track: &Track,
    complaint_id: &str,
    opts: &SimOptions,
) -> Result<Diagnosis, Error> {
    diagnose_to(spec, track, complaint_id, opts, None)
}

/// [`diagnose`] with an explicit target balance per phase [deg] (None: the
/// car's own).
pub fn diagnose_to(
    spec: &CarSpec,
    track: &Track,
    complaint_id: &str,
    opts: &SimOptions,
    target: Option<PhaseBalance>,
) -> Result<Diagnosis, Error> {
    let kb = knowledge_base();
    let c = kb.complaint(complaint_id).ok_or_else(|| {
        InputError::new(
            "complaint",
            format!("`{complaint_id}`"),
            "unknown complaint; `apex doctor --list` shows them",
        )
    })?;
    let car = spec.build()?;
    let course = crate::sim::Course::new(track, opts.step_m)?;
    let base_lap = crate::sim::simulate_course(&car, &course, opts.mode)?;
    diagnose_on(spec, &car, &base_lap, &course, c, opts, target)
}

/// [`diagnose`] with the baseline lap already simulated (the TUI and
/// `--detect` have it).
pub fn diagnose_with_baseline(
    spec: &CarSpec,
    car: &Car,
    base_lap: &Lap,
    track: &Track,
    c: &Complaint,
    opts: &SimOptions,
) -> Result<Diagnosis, Error> {
    diagnose_with_baseline_to(spec, car, base_lap, track, c, opts, None)
}

/// The car's own target balance (`[driver] target_balance_deg`).
pub fn car_target(car: &Car) -> PhaseBalance {
    let [entry, mid, exit] = car.driver.target_balance_deg;
    PhaseBalance { entry, mid, exit }
}

/// The note for a lap that does not show a balance complaint: its figure
/// against the target, and which way it is off if it is.
fn no_complaint_note(c: &Complaint, b0: f64, t: f64, sign: f64) -> Option<String> {
    let off = sign * (b0 - t);
    if off > TARGET_BAND_DEG {
        return None;
    }
    let what = if sign > 0.0 {
        "understeer"
    } else {
        "oversteer"
    };
    let other = if sign > 0.0 {
        "oversteer"
    } else {
        "understeer"
    };
    let how = if off < -TARGET_BAND_DEG {
        format!(
            "it shows the opposite, {other}, {:.2} deg beyond the target",
            -off
        )
    } else {
        format!("within the +/-{TARGET_BAND_DEG} deg band of the target")
    };
    Some(format!(
        "The simulated lap does not show this complaint: its {} balance is {b0:+.2} deg against a target of {t:+.2} deg ({how}). The {what} the driver feels is not in the steady-state lap; the remedies below would still move it{}.",
        c.phase.as_str(),
        if off < -TARGET_BAND_DEG {
            ", farther from the target"
        } else {
            ""
        }
    ))
}

/// [`diagnose_with_baseline`] with an explicit target (None: the car's own).
pub fn diagnose_with_baseline_to(
    spec: &CarSpec,
    car: &Car,
    base_lap: &Lap,
    track: &Track,
    c: &Complaint,
    opts: &SimOptions,
    target: Option<PhaseBalance>,
) -> Result<Diagnosis, Error> {
    let course = crate::sim::Course::new(track, opts.step_m)?;
    diagnose_on(spec, car, base_lap, &course, c, opts, target)
}

/// [`diagnose_with_baseline_to`] on a prepared course (built once for
/// every remedy's lap and same-speed balance).
#[allow(clippy::too_many_arguments)]
fn diagnose_on(
    spec: &CarSpec,
    car: &Car,
    base_lap: &Lap,
    course: &crate::sim::Course,
    c: &Complaint,
    opts: &SimOptions,
    target: Option<PhaseBalance>,
) -> Result<Diagnosis, Error> {
    let kb = knowledge_base();
    // The complaint as the knowledge base holds it (a 'static borrow for the
    // worker threads).
    let c: &'static Complaint = kb
        .complaint(&c.id)
        .ok_or_else(|| InputError::new("complaint", format!("`{}`", c.id), "unknown complaint"))?;
    let target = target.unwrap_or_else(|| car_target(car));
    let t = complaint_target(c, &target);
    let balance = is_balance_complaint(c);
    let sign = if c.measure == Measure::Oversteer {
        -1.0
    } else {
        1.0
    };
    let base = outcome(base_lap, c);
    let d0 = base.phase_balance.map(|b| (b - t).abs());
    let mut plans = plan_causes(kb, c, spec, car);
    let ctx = Ctx {
        kb,
        c,
        spec,
        car,
        course,
        opts,
        base_lap,
        target_deg: t,
    };
    let results = par_map(&plans, |p| run_plan(&ctx, p));
    for (p, res) in plans.iter_mut().zip(results) {
        let r = &mut p.remedy;
        match res {
            None => {
                if r.not_simulated_reason.is_none() {
                    r.not_simulated_reason = Some("the change gives an invalid car".into());
                }
            }
            Some(Err(e)) => {
                r.not_simulated_reason = Some(if p.sized.is_some() {
                    e
                } else {
                    format!("simulation failed: {e}")
                });
            }
            Some(Ok(o)) => {
                if let Some(ch) = o.changes.clone() {
                    fill_change(kb, r, ch);
                }
                r.search_evaluations = o.evaluations;
                let dt = o.lap_time_s - base.lap_time_s;
                r.lap_time_delta_s = Some(dt);
                r.lap_balance_delta_deg = Some(delta(&o.balance, &base.balance));
                if let Some(a) = o.same_speed {
                    r.balance_delta_deg = Some(delta(&a, &base.balance));
                    r.balance_after_deg = Some(a);
                }
                let imp = match (balance, d0, o.phase_balance) {
                    (true, Some(d0), Some(b1)) => {
                        let d1 = (b1 - t).abs();
                        r.distance_to_target_after_deg = Some(d1);
                        Some(d0 - d1)
                    }
                    _ => base.measure.zip(o.measure).map(|(m0, m1)| m0 - m1),
                };
                if let Some(imp) = imp {
                    r.improvement = Some(imp);
                    r.score = Some(score(c.measure, imp, dt));
                    r.helps = imp > HELP_EPS;
                }
            }
        }
    }
    let mut remedies: Vec<Remedy> = plans.into_iter().map(|p| p.remedy).collect();
    rank(&mut remedies);
    let note = match (balance, base.phase_balance) {
        (true, Some(b0)) => no_complaint_note(c, b0, t, sign),
        _ => None,
    };
    Ok(Diagnosis {
        complaint: c.id.clone(),
        phase: c.phase,
        remedies,
        title: c.title.clone(),
        measure: c.measure,
        measure_description: measure_description(c),
        baseline_lap_time_s: base.lap_time_s,
        baseline_balance_deg: base_lap.balance_deg(),
        baseline_measure: base.measure,
        baseline_braking: BrakingStats::from_lap(base_lap),
        car_name: base_lap.car_name.clone(),
        track_name: base_lap.track_name.clone(),
        baseline_balance_norm_deg: base.balance,
        target_balance_deg: target,
        baseline_off_target_deg: base.phase_balance.map(|b| b - t),
        shows_complaint: note.is_none(),
        note,
    })
}

/// Rank remedies: simulated ones that help first, then simulated ones that
/// do not, then modelled causes that could not be tried, then advice. Among
/// simulated ones with a distance to the target (balance complaints), the
/// nearer landing first in steps of [`DISTANCE_RESOLUTION_DEG`], then the
/// score; otherwise by score.
pub fn rank(remedies: &mut [Remedy]) {
    let class = |r: &Remedy| -> u8 {
        match (r.lap_time_delta_s.is_some(), r.helps, r.modelled) {
            (true, true, _) => 0,
            (true, false, _) => 1,
            (false, _, true) => 2,
            (false, _, false) => 3,
        }
    };
    let bin = |r: &Remedy| -> i64 {
        r.distance_to_target_after_deg
            .map(|d| (d / DISTANCE_RESOLUTION_DEG).floor() as i64)
            .unwrap_or(0)
    };
    remedies.sort_by(|a, b| {
        class(a)
            .cmp(&class(b))
            .then_with(|| bin(a).cmp(&bin(b)))
            .then_with(|| {
                b.score
                    .unwrap_or(f64::NEG_INFINITY)
                    .total_cmp(&a.score.unwrap_or(f64::NEG_INFINITY))
            })
    });
}

// ------------------------------------------------------------ detection

/// A complaint a simulated lap shows, with the evidence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Detection {
    pub id: String,
    /// Share of the relevant corners or stations showing it (0.5..1).
    pub severity: f64,
    pub evidence: String,
}

/// Share above which a lap "shows" a complaint: most of the relevant
/// corners or stations.
pub const DETECT_SHARE: f64 = 0.5;
/// Fewest corners a corner-count detection needs.
pub const DETECT_MIN_CORNERS: usize = 2;
/// Fewest stations a station-count detection needs (one station of 5 m is
/// no evidence).
pub const DETECT_MIN_STATIONS: usize = 5;

/// Complaints a simulated lap shows, most pronounced first, with evidence:
///
/// * front-limited at the apex of most corners, with understeer in the
///   corner's normalised mid balance: `mid-understeer`; rear-limited with
///   oversteer: `mid-oversteer`;
/// * the rear saturating first at most braking-limited stations: `braking-instability`;
/// * rear-limited at most exit stations under power: `exit-oversteer`;
///   front-limited at most slow-corner exit stations under power: `exit-understeer-slow`;
/// * front-limited (cornering or braking) with understeer in the normalised
///   balance at most entry stations: `entry-understeer`; rear-limited with
///   oversteer: `entry-oversteer`.
pub fn detect_details(lap: &Lap) -> Vec<Detection> {
    let mut out = Vec::new();
    let mut push = |id: &str, hits: usize, total: usize, min: usize, evidence: String| {
        let share = if total > 0 {
            hits as f64 / total as f64
        } else {
            0.0
        };
        if total >= min && share > DETECT_SHARE {
            out.push(Detection {
                id: id.to_string(),
                severity: share,
                evidence,
            });
        }
    };
    let n = lap.corners.len();
    if n > 0 {
        // The apex limit, confirmed by the normalised mid-corner balance.
        let front = lap
            .corners
            .iter()
            .filter(|c| c.limit == Limit::Front && c.balance_norm_deg.mid > 0.0)
            .count();
        let rear = lap
            .corners
            .iter()
            .filter(|c| c.limit == Limit::Rear && c.balance_norm_deg.mid < 0.0)
            .count();
        push(
            "mid-understeer",
            front,
            n,
            DETECT_MIN_CORNERS,
            format!("front axle limits the apex of {front} of {n} corners"),
        );
        push(
            "mid-oversteer",
            rear,
            n,
            DETECT_MIN_CORNERS,
            format!("rear axle limits the apex of {rear} of {n} corners"),
        );
    }
    let b = BrakingStats::from_lap(lap);
    if b.stations() > 0 {
        push(
            "braking-instability",
            b.rear_first,
            b.stations(),
            DETECT_MIN_STATIONS,
            format!(
                "the rear saturates first at {} of {} braking-limited stations",
                b.rear_first,
                b.stations()
            ),
        );
    }
    let count = |corners: &[usize], phase: usize, pred: &dyn Fn(&crate::sim::Sample) -> bool| {
        let mut total = 0usize;
        let mut hits = 0usize;
        for &ci in corners {
            for i in lap.phase_ranges(&lap.corners[ci])[phase].clone() {
                let s = &lap.samples[i];
                if phase == 2 && s.throttle <= 0.0 {
                    continue;
                }
                total += 1;
                if pred(s) {
                    hits += 1;
                }
            }
        }
        (hits, total)
    };
    let all: Vec<usize> = (0..n).collect();
    let (h, t) = count(&all, 2, &|s| s.limit == Limit::Rear);
    if t > 0 {
        push(
            "exit-oversteer",
            h,
            t,
            DETECT_MIN_STATIONS,
            format!("rear axle limits {h} of {t} exit stations under power"),
        );
    }
    let slow = corner_subset(lap, Corners::Slow);
    let (h, t) = count(&slow, 2, &|s| s.limit == Limit::Front);
    if t > 0 {
        push(
            "exit-understeer-slow",
            h,
            t,
            DETECT_MIN_STATIONS,
            format!("front axle limits {h} of {t} slow-corner exit stations under power"),
        );
    }
    let (h, t) = count(&all, 0, &|s| {
        matches!(s.limit, Limit::Front | Limit::BrakingFront) && s.balance_norm_deg() > 0.0
    });
    if t > 0 {
        push(
            "entry-understeer",
            h,
            t,
            DETECT_MIN_STATIONS,
            format!("front axle limits {h} of {t} entry stations"),
        );
    }
    let (h, t) = count(&all, 0, &|s| {
        matches!(s.limit, Limit::Rear | Limit::BrakingRear) && s.balance_norm_deg() < 0.0
    });
    if t > 0 {
        push(
            "entry-oversteer",
            h,
            t,
            DETECT_MIN_STATIONS,
            format!("rear axle limits {h} of {t} entry stations"),
        );
    }
    out.sort_by(|a, b| b.severity.total_cmp(&a.severity));
    out
}

/// Complaints a simulated lap shows, most pronounced first.
pub fn detect(lap: &Lap) -> Vec<String> {
    detect_details(lap).into_iter().map(|d| d.id).collect()
}

#[cfg(test)]
mod tests {
    use super::par_map;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// Every item is mapped exactly once and the results keep the items'
    /// order, whatever thread took each item and however long it took.
    #[test]
    fn par_map_maps_each_item_once_in_order() {
        for n in [0usize, 1, 2, 3, 12, 101] {
            let items: Vec<usize> = (0..n).collect();
            let calls: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
            let out = par_map(&items, |&i| {
                calls[i].fetch_add(1, Ordering::Relaxed);
                // Uneven work: the first third costs far more than the rest.
                let spins = if i < n / 3 { 200_000 } else { 10 };
                let mut x = i as u64;
                for _ in 0..spins {
                    x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
                }
                (i * i, x)
            });
            assert_eq!(out.len(), n);
            for (i, (sq, _)) in out.iter().enumerate() {
                assert_eq!(*sq, i * i, "n {n}: result {i} out of order");
            }
            assert!(
                calls.iter().all(|c| c.load(Ordering::Relaxed) == 1),
                "n {n}"
            );
        }
    }
}
