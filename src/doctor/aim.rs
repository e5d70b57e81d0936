//! Aiming a remedy: the size of a change that brings the complaint's phase
//! balance closest to the driver's target, found along the parameter with
//! the same-speed balance ([`super::same_speed_lap`]: the baseline lap's
//! speeds and accelerations driven by the changed car, one model evaluation
//! per station and no lap solve), so a search costs a few tenths of a lap
//! per probe and the remedy needs one lap simulation at the size found.
//!
//! The parameter moves in the chart's direction from its current value in
//! units `u` of its knowledge-base step (`u = 1` is the step, `u = L` the
//! large step), clamped to the key's valid range, up to
//! [`SEARCH_SPAN_LARGE_STEPS`] large steps. The balance is probed on a grid
//! of [`SEARCH_GRID`] sizes plus the two classic steps; where the distance
//! to the target changes sign between neighbours (the balance crosses the
//! target) [`SEARCH_REFINE`] regula-falsi steps land on the crossing. The
//! size with the smallest distance wins.

use super::kb::{Cause, Complaint, KnowledgeBase, RemedyDir};
use super::{ParamChange, ParamValue, car_value, complaint_balance, remedy_changes, round_to};
use crate::car::{Car, CarSpec, param_spec};
use crate::sim::Lap;
use crate::track::Track;
use crate::vehicle::VehicleModel;

/// Sizes probed evenly up to the span.
pub const SEARCH_GRID: usize = 6;
/// Regula-falsi steps inside a bracket where the balance crosses the target.
pub const SEARCH_REFINE: usize = 4;
/// How far the search may go: this many large steps of the knowledge base.
pub const SEARCH_SPAN_LARGE_STEPS: f64 = 3.0;

/// The size found for one remedy.
#[derive(Debug, Clone)]
pub struct Sized {
    pub changes: Vec<ParamChange>,
    /// The complaint's phase balance at the baseline's speeds with the change [deg].
    pub balance_deg: f64,
    /// Same-speed evaluations the search used.
    pub evaluations: usize,
    /// The car with the changes (the search built it), for the lap.
    pub car: Car,
}

/// One key moving along the search axis.
struct Move {
    key: String,
    x0: f64,
    /// Signed change per unit of `u`.
    per_unit: f64,
    res: f64,
    min: f64,
    max: f64,
}

/// The moves of a stepped cause, and the large step in units of the step.
fn moves(kb: &KnowledgeBase, car: &Car, cause: &Cause) -> Result<(Vec<Move>, f64), String> {
    // The classic step validates the cause (range, missing value) first.
    remedy_changes(kb, car, cause, false)?;
    let sign = match cause.remedy {
        RemedyDir::Increase => 1.0,
        _ => -1.0,
    };
    let mut out = Vec::new();
    let mut large = 1.0;
    for key in &cause.parameters {
        let spec = param_spec(key).ok_or_else(|| format!("{key} is not a tunable key"))?;
        let step = kb
            .step(key)
            .ok_or_else(|| format!("no step size for {key} in the knowledge base"))?;
        let Some(ParamValue::Number(x0)) = car_value(car, key) else {
            return Err(format!("{key} is not set on this car"));
        };
        let delta = if step.is_relative() {
            if x0.abs() > 1e-9 {
                x0.abs() * step.step / 100.0
            } else {
                spec.step
            }
        } else {
            step.step
        };
        let res = if step.is_relative() {
            spec.step / 10.0
        } else {
            step.step / 100.0
        };
        large = step.large / step.step;
        out.push(Move {
            key: key.clone(),
            x0,
            per_unit: sign * delta,
            res,
            min: spec.min,
            max: spec.max,
        });
    }
    Ok((out, large))
}

fn changes_at(moves: &[Move], u: f64) -> Vec<ParamChange> {
    moves
        .iter()
        .map(|m| ParamChange {
            key: m.key.clone(),
            old: Some(ParamValue::Number(m.x0)),
            new: ParamValue::Number(round_to(m.x0 + u * m.per_unit, m.res).clamp(m.min, m.max)),
        })
        .collect()
}

/// What the probes of one search hand on to the next: a copy of the car
/// spec with the last probe's changes set, and the last probe's model.
/// A probe costs a spec copy, a car build and a model (its gear table)
/// besides its few dozen evaluations, so these are reused where that
/// gives the same car and model.
#[derive(Default)]
struct Probes {
    /// The keys the last probe set on `spec`, in order.
    keys: Vec<String>,
    /// Whether `spec` may be set again for a probe of the same keys.
    reusable: bool,
    spec: Option<CarSpec>,
    model: Option<VehicleModel>,
}

impl Probes {
    /// The car of `spec` with `changes` set, or None if it is invalid.
    /// Every probe of a search sets the same keys to other values; when
    /// no key lies inside another (`a` and `a.b`), setting them again on
    /// the last probe's copy gives the document a fresh copy would.
    fn car(&mut self, spec: &CarSpec, changes: &[ParamChange]) -> Option<Car> {
        let same_keys = self.keys.len() == changes.len()
            && self.keys.iter().zip(changes).all(|(k, ch)| *k == ch.key);
        if !same_keys {
            self.keys = changes.iter().map(|ch| ch.key.clone()).collect();
            self.reusable = self.keys.iter().all(|a| {
                self.keys.iter().all(|b| {
                    !(b.len() > a.len()
                        && b.starts_with(a.as_str())
                        && b.as_bytes()[a.len()] == b'.')
                })
            });
            self.spec = None;
        }
        if !self.reusable {
            self.spec = None;
        }
        let s = self.spec.get_or_insert_with(|| spec.clone());
        for ch in changes {
            if s.set(&ch.key, ch.new.to_toml()).is_err() {
                self.spec = None;
                return None;
            }
        }
        s.build().ok()
    }

    /// The model of `car`, its gear table copied from the last probe's
    /// model when the gearing is the same ([`VehicleModel::new_like`]).
    fn model(&mut self, car: &Car) -> &VehicleModel {
        let m = match &self.model {
            Some(like) => VehicleModel::new_like(car, like),
            None => VehicleModel::new(car),
        };
        self.model.insert(m)
    }
}

/// The complaint's phase balance a change gives at the baseline's speeds
/// (the same number as [`complaint_balance`] of [`super::same_speed_lap`],
/// evaluated only at `stations`, the complaint's stations of the baseline,
/// [`super::complaint_stations`]) with the changed car, or None when that
/// car is invalid. `tr` is the track resampled as the baseline lap.
fn probe(
    probes: &mut Probes,
    spec: &CarSpec,
    changes: &[ParamChange],
    stations: &[usize],
    tr: &Track,
    base: &Lap,
) -> Option<(f64, Car)> {
    use crate::vehicle::Conditions;
    let car = probes.car(spec, changes)?;
    if tr.stations.len() != base.samples.len() {
        return None;
    }
    let m = probes.model(&car);
    let (mut sum, mut n) = (0.0, 0usize);
    for &i in stations {
        let b = &base.samples[i];
        let cond = Conditions::at(&tr.stations[i]);
        let st = m.evaluate(b.v_mps, b.ax_mps2, b.ay_mps2, &cond);
        let bal = m.balance(&st, &cond, b.ay_mps2);
        sum += crate::sim::normalised_balance_deg(
            bal.alpha_f_rad.to_degrees(),
            bal.alpha_r_rad.to_degrees(),
            bal.alpha_f_peak_rad.to_degrees(),
            bal.alpha_r_peak_rad.to_degrees(),
        );
        n += 1;
    }
    Some((if n == 0 { 0.0 } else { sum / n as f64 }, car))
}

/// The size of the cause's remedy whose phase balance lands closest to
/// `target_deg` (see the module documentation), or why it cannot be tried.
/// `tr` is the track resampled at the lap's step (the course's stations).
#[allow(clippy::too_many_arguments)]
pub fn size_remedy(
    kb: &KnowledgeBase,
    c: &Complaint,
    cause: &Cause,
    spec: &CarSpec,
    car: &Car,
    tr: &Track,
    base: &Lap,
    target_deg: f64,
) -> Result<Sized, String> {
    let mut evaluations = 0usize;
    let mut probes = Probes::default();
    // The same stations for every probe: found once.
    let stations = super::complaint_stations(base, c);
    let mut eval = |ch: &[ParamChange]| {
        evaluations += 1;
        probe(&mut probes, spec, ch, &stations, tr, base)
    };
    // Word-valued causes: the one or two settings the chart names.
    if cause.remedy == RemedyDir::Set {
        let mut best: Option<(Vec<ParamChange>, f64, Car)> = None;
        for large in [false, true] {
            if let Some(ch) = remedy_changes(kb, car, cause, large)?
                && let Some((b, new_car)) = eval(&ch)
                && best
                    .as_ref()
                    .is_none_or(|(_, bb, _)| (b - target_deg).abs() < (bb - target_deg).abs())
            {
                best = Some((ch, b, new_car));
            }
        }
        let (changes, balance_deg, car) = best.ok_or("the change gives an invalid car")?;
        return Ok(Sized {
            changes,
            balance_deg,
            evaluations,
            car,
        });
    }
    let (mv, large) = moves(kb, car, cause)?;
    let span = SEARCH_SPAN_LARGE_STEPS * large;
    let mut us: Vec<f64> = (1..=SEARCH_GRID)
        .map(|k| span * k as f64 / SEARCH_GRID as f64)
        .chain([1.0, large])
        .collect();
    us.sort_by(f64::total_cmp);
    us.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    // (u, balance - target) of every valid probe, in order of u; u = 0 is
    // the baseline.
    let b0 = complaint_balance(base, c);
    let mut pts: Vec<(f64, f64, Vec<ParamChange>, Car)> = Vec::new();
    let mut last: Option<Vec<ParamChange>> = None;
    for &u in &us {
        let ch = changes_at(&mv, u);
        if last.as_ref() == Some(&ch) {
            continue; // clamped: no further change
        }
        if ch
            .iter()
            .all(|x| x.old.as_ref().and_then(|o| o.number()) == x.new.number())
        {
            continue; // rounds to no change
        }
        match eval(&ch) {
            Some((b, new_car)) => pts.push((u, b - target_deg, ch.clone(), new_car)),
            None => break, // beyond here the car is invalid
        }
        last = Some(ch);
    }
    if pts.is_empty() {
        return Err("every size tried gives an invalid car or no change".into());
    }
    // Refine where the balance crosses the target.
    let mut prev = (0.0, b0 - target_deg);
    let mut extra = Vec::new();
    for (u, f, _, _) in &pts {
        let (ua, fa) = prev;
        if fa * f < 0.0 {
            let (mut lo, mut flo, mut hi, mut fhi) = (ua, fa, *u, *f);
            for _ in 0..SEARCH_REFINE {
                let x = (lo * fhi - hi * flo) / (fhi - flo);
                let x = if x.is_finite() && x > lo && x < hi {
                    x
                } else {
                    0.5 * (lo + hi)
                };
                let ch = changes_at(&mv, x);
                let Some((b, new_car)) = eval(&ch) else {
                    break;
                };
                let fx = b - target_deg;
                extra.push((x, fx, ch, new_car));
                if fx * flo < 0.0 {
                    hi = x;
                    fhi = fx;
                } else {
                    lo = x;
                    flo = fx;
                }
            }
        }
        prev = (*u, *f);
    }
    pts.extend(extra);
    let (_, f, changes, car) = pts
        .into_iter()
        .min_by(|a, b| a.1.abs().total_cmp(&b.1.abs()).then(a.0.total_cmp(&b.0)))
        .expect("at least one probe");
    Ok(Sized {
        changes,
        balance_deg: f + target_deg,
        evaluations,
        car,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::car::ParamValue;

    fn change(key: &str, new: ParamValue) -> ParamChange {
        ParamChange {
            key: key.to_string(),
            old: None,
            new,
        }
    }

    /// The probes' reused spec gives the car a fresh copy with the same
    /// changes gives, probe after probe: the same keys at other values,
    /// a change that cannot be set (the next probe starts again), an
    /// invalid value, keys inside one another (never reused), and
    /// different sets of keys.
    #[test]
    fn reused_probe_spec_builds_the_fresh_car() {
        use ParamValue::{Number as N, Word as W};
        let spec = CarSpec::default_car();
        let two = |a: f64, b: f64| {
            vec![
                change("setup.camber_front_deg", N(a)),
                change("aero.downforce_area_m2", N(b)),
            ]
        };
        let sequence: Vec<Vec<ParamChange>> = vec![
            two(-3.0, 2.0),
            two(-2.5, 2.6),
            two(-20.0, 2.6), // out of range: no car
            two(-2.0, 1.0),
            vec![change("driver.target_balance_deg", N(1.0))], // a number, not a list
            vec![change("setup.brake_bias_front", N(0.6))],
            vec![change("setup.brake_bias_front", N(0.62))],
            vec![change("setup.camber_front_deg.x", N(1.0))], // not a table: cannot be set
            vec![change("setup.brake_bias_front", N(0.64))],
            vec![
                change("powertrain.differential", W("locked".into())),
                change("powertrain.lsd_locking", N(0.5)),
            ],
            // The GT3 file has no torque split: `...split_front.x` makes
            // it a table, `...split_front` a number again; set again on
            // the same copy, `...split_front.x` would fail.
            vec![
                change("powertrain.torque_split_front.x", N(1.0)),
                change("powertrain.torque_split_front", N(0.3)),
            ],
            vec![
                change("powertrain.torque_split_front.x", N(2.0)),
                change("powertrain.torque_split_front", N(0.35)),
            ],
            two(-1.0, 3.0),
            two(-1.5, 3.5),
        ];
        let mut probes = Probes::default();
        let mut built = 0;
        for changes in &sequence {
            let fresh = {
                let mut s = spec.clone();
                changes
                    .iter()
                    .try_for_each(|ch| s.set(&ch.key, ch.new.to_toml()))
                    .ok()
                    .and_then(|()| s.build().ok())
            };
            assert_eq!(probes.car(&spec, changes), fresh, "{changes:?}");
            built += fresh.is_some() as usize;
        }
        assert!(built >= 9, "only {built} probes gave a car");
    }
}
