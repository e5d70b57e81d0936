//! The setup troubleshooter: from a handling complaint to ranked setup
//! changes, each checked by the simulator.
//!
//! INTERFACE STUB: the types and signatures below are the contract the TUI
//! codes against; the bodies are placeholders until the doctor lands.

use crate::Error;
use crate::car::CarSpec;
use crate::sim::{Lap, PhaseBalance, SimOptions};
use crate::track::Track;
use serde::Serialize;

/// Corner phase (or straight) a complaint belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    Straight,
    Braking,
    Entry,
    Mid,
    Exit,
}

/// One complaint of the knowledge base (only the fields the TUI needs here).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ComplaintInfo {
    pub id: String,
    pub title: String,
    pub phase: Phase,
}

/// One candidate remedy, simulated or given as advice.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Remedy {
    /// Dotted car key, e.g. `setup.arb_front_nm_per_deg`.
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
    pub balance_delta_deg: Option<PhaseBalance>,
    pub advice: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnosis {
    pub complaint: String,
    pub phase: Phase,
    /// Ranked: the most helpful modelled remedies first, advice after.
    pub remedies: Vec<Remedy>,
}

/// Every complaint in the knowledge base.
pub fn complaints() -> Vec<ComplaintInfo> {
    Vec::new()
}

/// Match free text (an id or a driver's words) to a complaint id.
pub fn match_complaint(_text: &str) -> Result<String, Vec<String>> {
    Err(Vec::new())
}

/// Try every modelled remedy of `complaint_id` on `spec` around `track`.
pub fn diagnose(
    _spec: &CarSpec,
    _track: &Track,
    complaint_id: &str,
    _opts: &SimOptions,
) -> Result<Diagnosis, Error> {
    Err(Error::Sim(format!(
        "troubleshooter not implemented yet ({complaint_id})"
    )))
}

/// Complaints a simulated lap shows, most pronounced first.
pub fn detect(_lap: &Lap) -> Vec<String> {
    Vec::new()
}
