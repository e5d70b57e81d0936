//! The troubleshooter's knowledge base: `knowledge.toml`, embedded at build
//! time, parsed and merged (rules become causes of the complaints they name).

use super::Phase;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::sync::OnceLock;

/// The knowledge-base text, as shipped.
pub const KNOWLEDGE_TOML: &str = include_str!("knowledge.toml");

/// What the simulator reads to judge a complaint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Measure {
    /// Balance of the phase (deg, + = understeer) should go down.
    Understeer,
    /// Balance of the phase should go up (less oversteer).
    Oversteer,
    /// The rear should saturate first less often under braking.
    BrakingRear,
    /// The front should saturate first less often under braking.
    BrakingFront,
    /// Lap time should go down.
    Grip,
    /// Not measurable in the quasi-steady model.
    #[default]
    None,
}

/// Which corners a balance measure reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Corners {
    #[default]
    All,
    Slow,
    Fast,
}

/// Direction of a remedy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RemedyDir {
    Increase,
    Decrease,
    /// Set a word-valued key (`value`, `value_large`).
    Set,
    /// Inspect or even up; nothing to step.
    Check,
}

/// One cause, as written in the file (in a complaint or a rule).
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Cause {
    pub text: String,
    #[serde(default)]
    pub parameters: Vec<String>,
    pub too: String,
    pub remedy: RemedyDir,
    #[serde(default)]
    pub value: Option<String>,
    #[serde(default)]
    pub value_large: Option<String>,
    pub modelled: bool,
    #[serde(default)]
    pub why: Option<String>,
    #[serde(default)]
    pub when: Option<String>,
    pub advice: String,
    /// Rules only: what the driver reports.
    #[serde(default)]
    pub symptoms: Option<String>,
    /// Rules only: the complaints the rule produces.
    #[serde(default)]
    pub complaints: Vec<String>,
    /// Filled in on merge: the rule this cause came from (its text).
    #[serde(skip_deserializing)]
    pub from_rule: bool,
}

#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Complaint {
    pub id: String,
    pub title: String,
    pub phase: Phase,
    pub measure: Measure,
    #[serde(default)]
    pub corners: Corners,
    #[serde(default)]
    pub why: Option<String>,
    pub words: Vec<String>,
    #[serde(default, rename = "cause")]
    pub causes: Vec<Cause>,
}

/// Step sizes of one parameter.
#[derive(Debug, Clone, PartialEq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Step {
    pub parameter: String,
    pub step: f64,
    pub large: f64,
    /// `%` = relative to the current value; otherwise the parameter's unit.
    pub unit: String,
}

impl Step {
    pub fn is_relative(&self) -> bool {
        self.unit == "%"
    }
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawKb {
    reasons: BTreeMap<String, String>,
    #[serde(rename = "step")]
    steps: Vec<Step>,
    #[serde(rename = "complaint")]
    complaints: Vec<Complaint>,
    #[serde(default, rename = "rule")]
    rules: Vec<Cause>,
}

/// The merged knowledge base.
#[derive(Debug, Clone, PartialEq)]
pub struct KnowledgeBase {
    pub reasons: BTreeMap<String, String>,
    pub steps: Vec<Step>,
    /// Complaints with their own causes followed by the rules that name them.
    pub complaints: Vec<Complaint>,
    /// The cause-to-symptom rules as written.
    pub rules: Vec<Cause>,
}

fn same_cause(a: &Cause, b: &Cause) -> bool {
    if a.parameters.is_empty() || b.parameters.is_empty() {
        return false;
    }
    let mut pa = a.parameters.clone();
    let mut pb = b.parameters.clone();
    pa.sort();
    pb.sort();
    pa == pb && a.remedy == b.remedy && a.too == b.too
}

impl KnowledgeBase {
    /// Parse and merge a knowledge-base text. Errors name what is wrong;
    /// the shipped file is checked by the tests.
    pub fn parse(text: &str) -> Result<KnowledgeBase, String> {
        let raw: RawKb = toml::from_str(text).map_err(|e| e.to_string())?;
        let mut complaints = raw.complaints;
        for rule in &raw.rules {
            for id in &rule.complaints {
                let c = complaints.iter_mut().find(|c| &c.id == id).ok_or_else(|| {
                    format!("rule `{}` names unknown complaint `{id}`", rule.text)
                })?;
                if c.causes.iter().any(|x| same_cause(x, rule)) {
                    continue;
                }
                let mut cause = rule.clone();
                cause.complaints.clear();
                cause.from_rule = true;
                if c.measure == Measure::None && cause.modelled {
                    cause.modelled = false;
                    cause.why = c.why.clone();
                }
                c.causes.push(cause);
            }
        }
        Ok(KnowledgeBase {
            reasons: raw.reasons,
            steps: raw.steps,
            complaints,
            rules: raw.rules,
        })
    }

    pub fn complaint(&self, id: &str) -> Option<&Complaint> {
        self.complaints.iter().find(|c| c.id == id)
    }

    pub fn step(&self, parameter: &str) -> Option<&Step> {
        self.steps.iter().find(|s| s.parameter == parameter)
    }

    /// The reason text behind a `why` key (or the key itself if unknown).
    pub fn reason(&self, why: Option<&str>) -> String {
        match why {
            Some(k) => self
                .reasons
                .get(k)
                .cloned()
                .unwrap_or_else(|| k.to_string()),
            None => "not simulated".to_string(),
        }
    }
}

/// The shipped knowledge base, parsed once.
pub fn knowledge_base() -> &'static KnowledgeBase {
    static KB: OnceLock<KnowledgeBase> = OnceLock::new();
    KB.get_or_init(|| {
        KnowledgeBase::parse(KNOWLEDGE_TOML)
            .unwrap_or_else(|e| panic!("embedded knowledge.toml is invalid: {e}"))
    })
}
