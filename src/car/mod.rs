//! Car parameters: the typed, validated description of a car and its setup,
//! and [`CarSpec`], the raw TOML document that setup files and `--set`
//! overrides edit before it is validated into a [`Car`].
//!
//! Every key carries its unit in its name; `README.md` lists them all.

pub mod powertrain;
pub mod reader;
pub mod tyre;

pub use powertrain::{Differential, DriveState, Gear, Layout, Powertrain};
pub use tyre::{Tyre, TyreParams};

use crate::InputError;
use reader::{Key, Range, Reader};

/// The embedded cars: `(file name, TOML text)`. The first is the default.
pub const EMBEDDED_CARS: &[(&str, &str)] = &[
    ("gt3.toml", include_str!("../../cars/gt3.toml")),
    ("roadster.toml", include_str!("../../cars/roadster.toml")),
    (
        "formula-student.toml",
        include_str!("../../cars/formula-student.toml"),
    ),
    (
        "single-seater.toml",
        include_str!("../../cars/single-seater.toml"),
    ),
];

#[derive(Debug, Clone, PartialEq)]
pub struct Mass {
    pub total_kg: f64,
    pub front_weight_fraction: f64,
    pub cg_height_m: f64,
    pub yaw_inertia_kg_m2: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    pub wheelbase_m: f64,
    pub track_front_m: f64,
    pub track_rear_m: f64,
    pub steering_ratio: f64,
    /// Overall width, used to keep the racing line inside the track limits.
    pub width_m: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Aero {
    pub drag_area_m2: f64,
    pub downforce_area_m2: f64,
    pub front_downforce_fraction: f64,
    pub air_density_kg_m3: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Suspension {
    pub roll_centre_front_m: f64,
    pub roll_centre_rear_m: f64,
    /// Spring travel per wheel travel; wheel rate = spring rate * ratio^2.
    pub motion_ratio_front: f64,
    pub motion_ratio_rear: f64,
    /// Camber recovered per degree of body roll (0 = the wheel rolls with the body).
    pub camber_gain_front_deg_per_deg: f64,
    pub camber_gain_rear_deg_per_deg: f64,
}

/// What a setup file changes. Keys the quasi-steady model does not use
/// (toe, castor, dampers) are kept so the troubleshooter can name them and
/// a setup round-trips through the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Setup {
    pub spring_front_n_per_mm: f64,
    pub spring_rear_n_per_mm: f64,
    pub arb_front_nm_per_deg: f64,
    pub arb_rear_nm_per_deg: f64,
    /// Front share of brake force; `None` = ideal distribution.
    pub brake_bias_front: Option<f64>,
    pub camber_front_deg: f64,
    pub camber_rear_deg: f64,
    pub tyre_pressure_front_bar: f64,
    pub tyre_pressure_rear_bar: f64,
    pub toe_front_deg: f64,
    pub toe_rear_deg: f64,
    pub castor_deg: f64,
    pub damper_bump_front_n_s_per_m: f64,
    pub damper_bump_rear_n_s_per_m: f64,
    pub damper_rebound_front_n_s_per_m: f64,
    pub damper_rebound_rear_n_s_per_m: f64,
}

/// What the driver wants from the car.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Driver {
    /// Target normalised balance per corner phase (entry, mid, exit) [deg,
    /// + = understeer] the troubleshooter aims for; default neutral.
    pub target_balance_deg: [f64; 3],
}

#[derive(Debug, Clone, PartialEq)]
pub struct Car {
    pub name: String,
    /// Where the car came from (file path or embedded name), for messages.
    pub source: String,
    pub mass: Mass,
    pub geometry: Geometry,
    pub aero: Aero,
    pub tyre_front: TyreParams,
    pub tyre_rear: TyreParams,
    pub powertrain: Powertrain,
    pub suspension: Suspension,
    pub setup: Setup,
    pub driver: Driver,
}

/// One tunable parameter: its dotted key, unit, allowed range, the step the
/// TUI uses, and whether the quasi-steady model reacts to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    pub key: &'static str,
    pub unit: &'static str,
    pub min: f64,
    pub max: f64,
    pub step: f64,
    pub modelled: bool,
    pub description: &'static str,
}

/// The `[setup]` keys, in the order the setup panel lists them.
pub const SETUP_PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "setup.spring_front_n_per_mm",
        unit: "N/mm",
        min: 1.0,
        max: 2000.0,
        step: 10.0,
        modelled: true,
        description: "front spring rate (at the spring)",
    },
    ParamSpec {
        key: "setup.spring_rear_n_per_mm",
        unit: "N/mm",
        min: 1.0,
        max: 2000.0,
        step: 10.0,
        modelled: true,
        description: "rear spring rate (at the spring)",
    },
    ParamSpec {
        key: "setup.arb_front_nm_per_deg",
        unit: "N·m/deg",
        min: 0.0,
        max: 20000.0,
        step: 100.0,
        modelled: true,
        description: "front anti-roll bar, roll stiffness at the axle",
    },
    ParamSpec {
        key: "setup.arb_rear_nm_per_deg",
        unit: "N·m/deg",
        min: 0.0,
        max: 20000.0,
        step: 100.0,
        modelled: true,
        description: "rear anti-roll bar, roll stiffness at the axle",
    },
    ParamSpec {
        key: "setup.brake_bias_front",
        unit: "fraction",
        min: 0.3,
        max: 0.85,
        step: 0.01,
        modelled: true,
        description: "front share of brake force",
    },
    ParamSpec {
        key: "setup.camber_front_deg",
        unit: "deg",
        min: -8.0,
        max: 3.0,
        step: 0.25,
        modelled: true,
        description: "front static camber (negative = top in)",
    },
    ParamSpec {
        key: "setup.camber_rear_deg",
        unit: "deg",
        min: -8.0,
        max: 3.0,
        step: 0.25,
        modelled: true,
        description: "rear static camber (negative = top in)",
    },
    ParamSpec {
        key: "setup.tyre_pressure_front_bar",
        unit: "bar",
        min: 0.5,
        max: 4.0,
        step: 0.05,
        modelled: true,
        description: "front hot tyre pressure",
    },
    ParamSpec {
        key: "setup.tyre_pressure_rear_bar",
        unit: "bar",
        min: 0.5,
        max: 4.0,
        step: 0.05,
        modelled: true,
        description: "rear hot tyre pressure",
    },
    ParamSpec {
        key: "setup.toe_front_deg",
        unit: "deg",
        min: -3.0,
        max: 3.0,
        step: 0.05,
        modelled: false,
        description: "front toe per wheel (positive = toe-in); not simulated",
    },
    ParamSpec {
        key: "setup.toe_rear_deg",
        unit: "deg",
        min: -3.0,
        max: 3.0,
        step: 0.05,
        modelled: false,
        description: "rear toe per wheel (positive = toe-in); not simulated",
    },
    ParamSpec {
        key: "setup.castor_deg",
        unit: "deg",
        min: 0.0,
        max: 15.0,
        step: 0.5,
        modelled: false,
        description: "castor angle; not simulated",
    },
    ParamSpec {
        key: "setup.damper_bump_front_n_s_per_m",
        unit: "N·s/m",
        min: 0.0,
        max: 50000.0,
        step: 250.0,
        modelled: false,
        description: "front bump damping; transient, not simulated",
    },
    ParamSpec {
        key: "setup.damper_bump_rear_n_s_per_m",
        unit: "N·s/m",
        min: 0.0,
        max: 50000.0,
        step: 250.0,
        modelled: false,
        description: "rear bump damping; transient, not simulated",
    },
    ParamSpec {
        key: "setup.damper_rebound_front_n_s_per_m",
        unit: "N·s/m",
        min: 0.0,
        max: 50000.0,
        step: 250.0,
        modelled: false,
        description: "front rebound damping; transient, not simulated",
    },
    ParamSpec {
        key: "setup.damper_rebound_rear_n_s_per_m",
        unit: "N·s/m",
        min: 0.0,
        max: 50000.0,
        step: 250.0,
        modelled: false,
        description: "rear rebound damping; transient, not simulated",
    },
];

/// Tunable keys outside `[setup]` that a setup change or the troubleshooter
/// may touch.
pub const OTHER_PARAMS: &[ParamSpec] = &[
    ParamSpec {
        key: "mass.front_weight_fraction",
        unit: "fraction",
        min: 0.3,
        max: 0.7,
        step: 0.01,
        modelled: true,
        description: "static front weight share (ballast position)",
    },
    ParamSpec {
        key: "aero.downforce_area_m2",
        unit: "m^2",
        min: 0.0,
        max: 10.0,
        step: 0.1,
        modelled: true,
        description: "downforce area Cl*A (wing level)",
    },
    ParamSpec {
        key: "aero.front_downforce_fraction",
        unit: "fraction",
        min: 0.2,
        max: 0.8,
        step: 0.01,
        modelled: true,
        description: "aero balance: front share of downforce",
    },
    ParamSpec {
        key: "aero.drag_area_m2",
        unit: "m^2",
        min: 0.1,
        max: 3.0,
        step: 0.05,
        modelled: true,
        description: "drag area Cd*A",
    },
    ParamSpec {
        key: "suspension.roll_centre_front_m",
        unit: "m",
        min: -0.2,
        max: 0.4,
        step: 0.01,
        modelled: true,
        description: "front roll-centre height",
    },
    ParamSpec {
        key: "suspension.roll_centre_rear_m",
        unit: "m",
        min: -0.2,
        max: 0.4,
        step: 0.01,
        modelled: true,
        description: "rear roll-centre height",
    },
    ParamSpec {
        key: "suspension.camber_gain_front_deg_per_deg",
        unit: "deg/deg",
        min: 0.0,
        max: 1.0,
        step: 0.05,
        modelled: true,
        description: "front camber recovered per degree of roll",
    },
    ParamSpec {
        key: "suspension.camber_gain_rear_deg_per_deg",
        unit: "deg/deg",
        min: 0.0,
        max: 1.0,
        step: 0.05,
        modelled: true,
        description: "rear camber recovered per degree of roll",
    },
    ParamSpec {
        key: "powertrain.torque_split_front",
        unit: "fraction",
        min: 0.0,
        max: 1.0,
        step: 0.05,
        modelled: true,
        description: "awd: front share of drive torque",
    },
    ParamSpec {
        key: "powertrain.lsd_locking",
        unit: "fraction",
        min: 0.0,
        max: 1.0,
        step: 0.05,
        modelled: true,
        description: "limited-slip locking, 0 = open, 1 = locked",
    },
];

/// Find the spec of a tunable key.
pub fn param_spec(key: &str) -> Option<&'static ParamSpec> {
    SETUP_PARAMS
        .iter()
        .chain(OTHER_PARAMS.iter())
        .find(|p| p.key == key)
}

/// A value of a car key: a number or a word (`powertrain.differential`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
#[serde(untagged)]
pub enum ParamValue {
    Number(f64),
    Word(String),
}

impl ParamValue {
    pub fn to_toml(&self) -> toml::Value {
        match self {
            ParamValue::Number(x) => toml::Value::Float(*x),
            ParamValue::Word(w) => toml::Value::String(w.clone()),
        }
    }

    /// The number, for numeric keys.
    pub fn number(&self) -> Option<f64> {
        match self {
            ParamValue::Number(x) => Some(*x),
            ParamValue::Word(_) => None,
        }
    }
}

/// The effective value of a tunable key on a validated car (defaults
/// included): every `[setup]` key and every key of [`OTHER_PARAMS`] as a
/// number, `powertrain.differential` and `powertrain.layout` as words.
pub fn car_value(car: &Car, key: &str) -> Option<ParamValue> {
    use ParamValue::{Number as N, Word as W};
    let s = &car.setup;
    Some(match key {
        "setup.spring_front_n_per_mm" => N(s.spring_front_n_per_mm),
        "setup.spring_rear_n_per_mm" => N(s.spring_rear_n_per_mm),
        "setup.arb_front_nm_per_deg" => N(s.arb_front_nm_per_deg),
        "setup.arb_rear_nm_per_deg" => N(s.arb_rear_nm_per_deg),
        "setup.brake_bias_front" => N(s.brake_bias_front?),
        "setup.camber_front_deg" => N(s.camber_front_deg),
        "setup.camber_rear_deg" => N(s.camber_rear_deg),
        "setup.tyre_pressure_front_bar" => N(s.tyre_pressure_front_bar),
        "setup.tyre_pressure_rear_bar" => N(s.tyre_pressure_rear_bar),
        "setup.toe_front_deg" => N(s.toe_front_deg),
        "setup.toe_rear_deg" => N(s.toe_rear_deg),
        "setup.castor_deg" => N(s.castor_deg),
        "setup.damper_bump_front_n_s_per_m" => N(s.damper_bump_front_n_s_per_m),
        "setup.damper_bump_rear_n_s_per_m" => N(s.damper_bump_rear_n_s_per_m),
        "setup.damper_rebound_front_n_s_per_m" => N(s.damper_rebound_front_n_s_per_m),
        "setup.damper_rebound_rear_n_s_per_m" => N(s.damper_rebound_rear_n_s_per_m),
        "mass.front_weight_fraction" => N(car.mass.front_weight_fraction),
        "aero.downforce_area_m2" => N(car.aero.downforce_area_m2),
        "aero.front_downforce_fraction" => N(car.aero.front_downforce_fraction),
        "aero.drag_area_m2" => N(car.aero.drag_area_m2),
        "suspension.roll_centre_front_m" => N(car.suspension.roll_centre_front_m),
        "suspension.roll_centre_rear_m" => N(car.suspension.roll_centre_rear_m),
        "suspension.camber_gain_front_deg_per_deg" => {
            N(car.suspension.camber_gain_front_deg_per_deg)
        }
        "suspension.camber_gain_rear_deg_per_deg" => N(car.suspension.camber_gain_rear_deg_per_deg),
        "powertrain.torque_split_front" => N(car.powertrain.torque_split_front),
        "powertrain.lsd_locking" => N(car.powertrain.lsd_locking),
        "powertrain.differential" => W(match car.powertrain.differential {
            Differential::Open => "open",
            Differential::Locked => "locked",
            Differential::Lsd => "lsd",
        }
        .to_string()),
        "powertrain.layout" => W(match car.powertrain.layout {
            Layout::Rwd => "rwd",
            Layout::Fwd => "fwd",
            Layout::Awd => "awd",
        }
        .to_string()),
        _ => return None,
    })
}

/// The raw TOML document of a car with its overrides applied, not yet
/// validated. Setup files and `--set` edit this; [`CarSpec::build`] turns it
/// into a [`Car`] (or an error naming the file and key).
#[derive(Debug, Clone, PartialEq)]
pub struct CarSpec {
    /// The car file (path or `embedded:NAME`), named in error messages.
    pub file: String,
    pub doc: toml::Table,
    /// Where each overridden key came from (a setup file or `--set`), so an
    /// error in it names that source rather than the car file.
    pub origins: std::collections::BTreeMap<String, String>,
}

fn parse_toml(file: &str, text: &str) -> Result<toml::Table, InputError> {
    text.parse::<toml::Table>().map_err(|e| {
        let place = match e.span() {
            Some(span) => {
                let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                format!("line {line}")
            }
            None => "TOML".to_string(),
        };
        InputError::new(file, place, e.message().to_string())
    })
}

/// Parse the right-hand side of `--set key=value` as a TOML value; a bare
/// word that is not a number, boolean or array is taken as a string, so
/// `--set powertrain.differential=locked` works without quotes.
pub fn parse_value(text: &str) -> toml::Value {
    let t = text.trim();
    match format!("v = {t}").parse::<toml::Table>() {
        Ok(mut table) => table
            .remove("v")
            .unwrap_or(toml::Value::String(t.to_string())),
        Err(_) => toml::Value::String(t.to_string()),
    }
}

impl CarSpec {
    pub fn from_str(file: &str, text: &str) -> Result<CarSpec, InputError> {
        Ok(CarSpec {
            file: file.to_string(),
            doc: parse_toml(file, text)?,
            origins: Default::default(),
        })
    }

    /// The embedded car of that file name (`gt3.toml`, ...).
    pub fn embedded(name: &str) -> Option<CarSpec> {
        EMBEDDED_CARS
            .iter()
            .find(|(n, _)| *n == name || n.trim_end_matches(".toml") == name)
            .map(|(n, text)| {
                CarSpec::from_str(&format!("embedded:{n}"), text).expect("embedded car parses")
            })
    }

    /// The default car (embedded).
    pub fn default_car() -> CarSpec {
        CarSpec::embedded(EMBEDDED_CARS[0].0).expect("default car exists")
    }

    /// Apply a setup file: every table in it overrides the car's keys (the
    /// `[setup]` table is the usual content). Keys are checked when the car
    /// is built.
    pub fn apply_setup_text(&mut self, file: &str, text: &str) -> Result<(), InputError> {
        let overrides = parse_toml(file, text)?;
        if overrides.is_empty() {
            return Err(InputError::new(
                file,
                "TOML",
                "a setup file needs a [setup] table",
            ));
        }
        merge(&mut self.doc, &overrides, file, "")?;
        record_origins(&overrides, file, &mut self.origins);
        Ok(())
    }

    /// Set one dotted key (`setup.arb_front_nm_per_deg`) to a value.
    pub fn set(&mut self, key: &str, value: toml::Value) -> Result<(), InputError> {
        let parts: Vec<&str> = key.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            return Err(InputError::new(
                "--set",
                format!("key `{key}`"),
                "expected section.key=value",
            ));
        }
        let mut cur = &mut self.doc;
        for p in &parts[..parts.len() - 1] {
            let entry = cur
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            cur = match entry {
                toml::Value::Table(t) => t,
                _ => {
                    return Err(InputError::new(
                        "--set",
                        format!("key `{key}`"),
                        format!("`{p}` is not a table"),
                    ));
                }
            };
        }
        cur.insert(parts[parts.len() - 1].to_string(), value);
        self.origins.insert(key.to_string(), "--set".to_string());
        Ok(())
    }

    /// Apply `section.key=value`.
    pub fn set_assignment(&mut self, assignment: &str) -> Result<(), InputError> {
        let (k, v) = assignment.split_once('=').ok_or_else(|| {
            InputError::new(
                "--set",
                format!("`{assignment}`"),
                "expected section.key=value",
            )
        })?;
        self.set(k.trim(), parse_value(v))
    }

    /// The current value of a dotted key, if present.
    pub fn get(&self, key: &str) -> Option<&toml::Value> {
        reader::lookup(&self.doc, key)
    }

    /// The current number at a dotted key, if it is one.
    pub fn get_f64(&self, key: &str) -> Option<f64> {
        self.get(key).and_then(reader::as_number)
    }

    /// The `[setup]` table as TOML text, for saving a setup file.
    pub fn setup_toml(&self) -> String {
        let mut out = toml::Table::new();
        if let Some(s) = self.doc.get("setup") {
            out.insert("setup".to_string(), s.clone());
        }
        toml::to_string(&out).unwrap_or_default()
    }

    /// Validate into a [`Car`]. An error in a key that a setup file or
    /// `--set` supplied names that source.
    pub fn build(&self) -> Result<Car, InputError> {
        Car::from_table(&self.file, &self.doc).map_err(|mut e| {
            let place_key = e
                .place
                .strip_prefix("key `")
                .and_then(|k| k.strip_suffix('`'))
                .map(str::to_string);
            if let Some(origin) = place_key.as_deref().and_then(|k| self.origin_of(k)) {
                e.file = origin.to_string();
            } else if let Some((key, origin)) = self.origin_in_message(&e.message) {
                // A check on a quantity derived from several keys (the
                // gearing's top speed) names them all; blame the first one
                // an override supplied.
                e.file = origin.to_string();
                e.place = format!("key `{key}`");
            }
            e
        })
    }

    /// The setup file or `--set` that supplied `key` (or a table or array
    /// containing it, or a key inside it when `key` is a table), if any.
    fn origin_of(&self, key: &str) -> Option<&str> {
        let base = key.split('[').next().unwrap_or(key);
        let prefix = format!("{base}.");
        if let Some((_, o)) = self
            .origins
            .range(prefix.clone()..)
            .next()
            .filter(|(k, _)| k.starts_with(&prefix))
        {
            return Some(o);
        }
        let mut k = base;
        loop {
            if let Some(o) = self.origins.get(k) {
                return Some(o);
            }
            k = &k[..k.rfind('.')?];
        }
    }

    /// The first key quoted in `message` (between backticks) that an
    /// override supplied, with its origin.
    fn origin_in_message(&self, message: &str) -> Option<(String, &str)> {
        message
            .split('`')
            .skip(1)
            .step_by(2)
            .filter(|k| k.contains('.') && !k.contains(' '))
            .find_map(|k| self.origin_of(k).map(|o| (k.to_string(), o)))
    }
}

/// Record `file` as the source of every leaf key of `t`.
fn record_origins(
    t: &toml::Table,
    file: &str,
    out: &mut std::collections::BTreeMap<String, String>,
) {
    reader::walk(t, "", &mut |key, is_table| {
        if !is_table {
            out.insert(key.to_string(), file.to_string());
        }
        true
    });
}

fn merge(
    dst: &mut toml::Table,
    src: &toml::Table,
    file: &str,
    prefix: &str,
) -> Result<(), InputError> {
    for (k, v) in src {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match (dst.get_mut(k), v) {
            (Some(toml::Value::Table(d)), toml::Value::Table(s)) => merge(d, s, file, &key)?,
            (Some(toml::Value::Table(_)), _) => {
                return Err(InputError::new(
                    file,
                    format!("key `{key}`"),
                    "expected a table",
                ));
            }
            _ => {
                dst.insert(k.clone(), v.clone());
            }
        }
    }
    Ok(())
}

fn tyre_params(r: &Reader, axle: &'static str) -> Result<TyreParams, InputError> {
    let get = |name, default, range| r.tyre_f64(axle, name, default, range);
    let pair = |name, default: Option<[f64; 2]>| -> Result<[f64; 2], InputError> {
        if let Some((key, v)) = r.tyre_list(axle, name, Range::FINITE, 2)? {
            if v.len() != 2 {
                return Err(r.err(key, format!("expected [c0, c1], found {} entries", v.len())));
            }
            if v[0] <= 0.0 {
                return Err(r.err(key, format!("c0 = {} must be > 0", v[0])));
            }
            return Ok([v[0], v[1]]);
        }
        default.ok_or_else(|| {
            r.err(
                Key::Tyre {
                    axle: Some(axle),
                    name,
                },
                "missing; expected [c0, c1] with c0 > 0",
            )
        })
    };
    let t = TyreParams {
        radius_m: get("radius_m", None, Range::open_closed(0.1, 1.0))?,
        nominal_load_n: get("nominal_load_n", None, Range::open_closed(0.0, 50000.0))?,
        // Below 0.1 (wet ice) a tyre holds the car on no road.
        mu_x: get("mu_x", None, Range::closed(MIN_MU, 5.0))?,
        mu_y: get("mu_y", None, Range::closed(MIN_MU, 5.0))?,
        load_sensitivity_per_n: get(
            "load_sensitivity_per_n",
            Some(0.0),
            Range::closed(-1e-3, 1e-3),
        )?,
        cornering_stiffness_per_rad: pair("cornering_stiffness_per_rad", None)?,
        slip_stiffness: pair("slip_stiffness", Some([25.0, 0.0]))?,
        shape_factor: get("shape_factor", Some(1.5), Range::open(1.0, 2.0))?,
        shape_factor_x: get("shape_factor_x", Some(1.65), Range::open(1.0, 2.0))?,
        curvature_factor: get("curvature_factor", Some(0.0), Range::closed(-10.0, 0.99))?,
        ellipse_exponent: get("ellipse_exponent", Some(2.0), Range::closed(1.0, 10.0))?,
        rolling_resistance: get("rolling_resistance", Some(0.012), Range::closed(0.0, 0.1))?,
        optimum_camber_deg: get("optimum_camber_deg", Some(-1.5), Range::closed(-10.0, 10.0))?,
        camber_sensitivity_per_deg2: get(
            "camber_sensitivity_per_deg2",
            Some(0.004),
            Range::closed(0.0, 0.2),
        )?,
        camber_sensitivity_x_per_deg2: get(
            "camber_sensitivity_x_per_deg2",
            Some(0.002),
            Range::closed(0.0, 0.2),
        )?,
        optimum_pressure_bar: get(
            "optimum_pressure_bar",
            Some(1.8),
            Range::open_closed(0.0, 10.0),
        )?,
        pressure_sensitivity_per_bar2: get(
            "pressure_sensitivity_per_bar2",
            Some(0.15),
            Range::closed(0.0, 2.0),
        )?,
        pressure_stiffness_per_bar: get(
            "pressure_stiffness_per_bar",
            Some(0.15),
            Range::closed(-2.0, 2.0),
        )?,
    };
    // Friction mu_y(Fz) = mu_y + s (Fz - Fz0) must stay positive over the
    // loads a tyre sees (0 to three times its nominal load): a negative
    // friction coefficient at high load gave laps beyond the tyre limit.
    let (mu_lo, mu_hi) = (
        t.mu_y - t.load_sensitivity_per_n * t.nominal_load_n,
        t.mu_y + 2.0 * t.load_sensitivity_per_n * t.nominal_load_n,
    );
    if mu_lo <= 0.0 || mu_hi <= 0.0 {
        return Err(r.err(
            tyre_key(r, axle, "load_sensitivity_per_n"),
            format!(
                "{} gives mu_y(Fz) = mu_y + s (Fz - Fz0) = {:.3} at no load and {:.3} at 3 x nominal_load_n \
                 ({:.0} N); friction must stay > 0: allowed ({:.3e}, {:.3e}) for this tyre",
                t.load_sensitivity_per_n,
                mu_lo,
                mu_hi,
                3.0 * t.nominal_load_n,
                -t.mu_y / (2.0 * t.nominal_load_n),
                t.mu_y / t.nominal_load_n
            ),
        ));
    }
    // A stiffness C(Fz) = c0 Fz + c1 Fz^2 must stay positive over the loads
    // a tyre sees (up to three times its nominal load), or the force curve
    // turns over.
    let fz_top = 3.0 * t.nominal_load_n;
    for (name, c) in [
        ("cornering_stiffness_per_rad", t.cornering_stiffness_per_rad),
        ("slip_stiffness", t.slip_stiffness),
    ] {
        let slope = c[0] + c[1] * fz_top;
        if slope <= 0.0 {
            return Err(r.err(
                tyre_key(r, axle, name),
                format!(
                    "[{}, {}] gives C(Fz) = c0 Fz + c1 Fz^2 <= 0 below 3 x nominal_load_n = {fz_top:.0} N; c1 must be > {:.3e}",
                    c[0],
                    c[1],
                    -c[0] / fz_top
                ),
            ));
        }
    }
    Ok(t)
}

/// Lowest peak friction coefficient accepted (wet ice is about 0.1).
pub const MIN_MU: f64 = 0.1;
/// Lightest car accepted [kg]: below a kilogram the tyre and aero forces
/// (kilonewtons) give accelerations of thousands of g, which is no car.
pub const MIN_MASS_KG: f64 = 1.0;
/// Highest speed the gearing may reach at the shift rpm in top gear [m/s]
/// (540 km/h; the fastest road cars reach about 490 km/h). Beyond it the
/// car's speed range, and with it the solver's gear table and envelope,
/// would grow without bound (a final drive of 1e-7 asked for a
/// gigabyte-sized gear table and minutes of work).
pub const MAX_GEARING_SPEED_MPS: f64 = 150.0;

/// The gearing must reach a finite speed no higher than
/// [`MAX_GEARING_SPEED_MPS`]: `v = shift_rpm 2 pi / 60 r / (i_top i_f)`.
fn check_gearing(r: &Reader, p: &Powertrain, radius_m: f64) -> Result<(), InputError> {
    let v = p.max_speed_mps(radius_m);
    if v.is_finite() && v <= MAX_GEARING_SPEED_MPS {
        return Ok(());
    }
    let top = p.gear_ratios.len() - 1;
    let radius_key = if r.has("tyre.rear.radius_m") {
        "tyre.rear.radius_m"
    } else {
        "tyre.radius_m"
    };
    Err(r.err(
        "powertrain.final_drive",
        format!(
            "{} with top gear `powertrain.gear_ratios`[{top}] = {}, `powertrain.shift_rpm` = {} and \
             `{radius_key}` = {} gears the car for {:.0} km/h at the shift rpm \
             (shift_rpm x 2 pi / 60 x radius / (top gear x final drive)); allowed: up to {:.0} km/h",
            p.final_drive,
            p.gear_ratios[top],
            p.shift_rpm,
            radius_m,
            v * 3.6,
            MAX_GEARING_SPEED_MPS * 3.6
        ),
    ))
}

/// The key an axle's tyre value was read from: `tyre.AXLE.name` when the
/// file has it, otherwise `tyre.name`.
fn tyre_key<'k>(r: &Reader, axle: &'k str, name: &'k str) -> Key<'k> {
    let own = Key::Tyre {
        axle: Some(axle),
        name,
    };
    if r.has(own) {
        own
    } else {
        Key::Tyre { axle: None, name }
    }
}

/// Refuse tyre data that is not usable from zero up to
/// [`tyre::LOAD_RANGE_FACTOR`] times the axle's static wheel load
/// ([`TyreParams::check_load_range`]); the message names the key and the
/// load where it fails.
fn check_tyre_range(
    r: &Reader,
    axle: &str,
    t: &TyreParams,
    static_load_n: f64,
) -> Result<(), InputError> {
    use tyre::{LOAD_RANGE_FACTOR, LoadRangeFault, PEAK_SLIP_RANGE_DEG};
    let top = LOAD_RANGE_FACTOR * static_load_n;
    // Looked up only for a message.
    let key = || tyre_key(r, axle, "cornering_stiffness_per_rad");
    match t.check_load_range(top) {
        Ok(()) => Ok(()),
        Err(LoadRangeFault::StiffnessStopsIncreasing { load_n }) => Err(r.err(
            key(),
            format!(
                "[{}, {}] gives C(Fz) = c0 Fz + c1 Fz^2 that stops increasing at {load_n:.0} N, below {LOAD_RANGE_FACTOR} x the {axle} static wheel load ({top:.0} N); c1 must be >= {:.3e}",
                t.cornering_stiffness_per_rad[0],
                t.cornering_stiffness_per_rad[1],
                -t.cornering_stiffness_per_rad[0] / (2.0 * top)
            ),
        )),
        Err(LoadRangeFault::PeakSlip { load_n, peak_deg }) => Err(r.err(
            key(),
            format!(
                "the {axle} tyre's peak-grip slip angle is {peak_deg:.1} deg at {load_n:.0} N, outside ({}, {}) deg over 0-{top:.0} N ({LOAD_RANGE_FACTOR} x its static wheel load); it is x*/B with B = C(Fz)/(shape_factor x mu_y(Fz) Fz), so check this stiffness against `{}`, `{}` and `{}`",
                PEAK_SLIP_RANGE_DEG.0,
                PEAK_SLIP_RANGE_DEG.1,
                tyre_key(r, axle, "mu_y"),
                tyre_key(r, axle, "load_sensitivity_per_n"),
                tyre_key(r, axle, "curvature_factor"),
            ),
        )),
    }
}

/// A section given as a plain value is a type error, not a missing key.
fn check_sections(file: &str, doc: &toml::Table) -> Result<(), InputError> {
    for section in [
        "mass",
        "geometry",
        "aero",
        "tyre",
        "powertrain",
        "suspension",
        "setup",
        "driver",
    ] {
        if let Some(v) = doc.get(section).filter(|v| !v.is_table()) {
            return Err(InputError::new(
                file,
                format!("key `{section}`"),
                format!("expected a table [{section}], found {v}"),
            ));
        }
    }
    for axle in ["front", "rear"] {
        let tyre = doc.get("tyre").and_then(toml::Value::as_table);
        if let Some(v) = tyre.and_then(|t| t.get(axle)).filter(|v| !v.is_table()) {
            return Err(InputError::new(
                file,
                format!("key `tyre.{axle}`"),
                format!("expected a table [tyre.{axle}], found {v}"),
            ));
        }
    }
    Ok(())
}

/// The `[mass]` section, every key range-checked.
fn read_mass(r: &Reader) -> Result<Mass, InputError> {
    let mass = Mass {
        total_kg: r.f64("mass.total_kg", Range::closed(MIN_MASS_KG, 100000.0))?,
        front_weight_fraction: r.f64("mass.front_weight_fraction", Range::FRACTION_OPEN)?,
        cg_height_m: r.f64("mass.cg_height_m", Range::open_closed(0.0, 3.0))?,
        yaw_inertia_kg_m2: r.f64("mass.yaw_inertia_kg_m2", Range::open_closed(0.0, 1e7))?,
    };
    Ok(mass)
}

/// The `[geometry]` section, every key range-checked.
fn read_geometry(r: &Reader) -> Result<Geometry, InputError> {
    let geometry = Geometry {
        wheelbase_m: r.f64("geometry.wheelbase_m", Range::open_closed(0.3, 10.0))?,
        track_front_m: r.f64("geometry.track_front_m", Range::open_closed(0.2, 5.0))?,
        track_rear_m: r.f64("geometry.track_rear_m", Range::open_closed(0.2, 5.0))?,
        steering_ratio: r.f64("geometry.steering_ratio", Range::open_closed(0.0, 100.0))?,
        width_m: r.f64_or("geometry.width_m", 2.0, Range::open_closed(0.2, 6.0))?,
    };
    Ok(geometry)
}

/// The `[aero]` section, every key range-checked.
fn read_aero(r: &Reader) -> Result<Aero, InputError> {
    let aero = Aero {
        drag_area_m2: r.f64("aero.drag_area_m2", Range::closed(0.0, 20.0))?,
        downforce_area_m2: r.f64_or("aero.downforce_area_m2", 0.0, Range::closed(-5.0, 20.0))?,
        front_downforce_fraction: r.f64_or(
            "aero.front_downforce_fraction",
            0.5,
            Range::FRACTION,
        )?,
        air_density_kg_m3: r.f64_or("aero.air_density_kg_m3", 1.2, Range::open_closed(0.0, 2.0))?,
    };
    Ok(aero)
}

/// The `[powertrain]` section, every key range-checked.
fn read_powertrain(r: &Reader) -> Result<Powertrain, InputError> {
    let layout = match r
        .choice("powertrain.layout", &["rwd", "fwd", "awd"], Some("rwd"))?
        .as_str()
    {
        "fwd" => Layout::Fwd,
        "awd" => Layout::Awd,
        _ => Layout::Rwd,
    };
    let differential = match r
        .choice(
            "powertrain.differential",
            &["open", "locked", "lsd"],
            Some("lsd"),
        )?
        .as_str()
    {
        "open" => Differential::Open,
        "locked" => Differential::Locked,
        _ => Differential::Lsd,
    };
    let curve = r
        .pairs(
            "powertrain.torque_curve_rpm_nm",
            Range::open_closed(0.0, 50000.0),
            Range::closed(0.0, 1e5),
            1,
        )?
        .ok_or_else(|| {
            r.err(
                "powertrain.torque_curve_rpm_nm",
                "missing; expected [[rpm, Nm], ...] with at least one point",
            )
        })?;
    if curve.windows(2).any(|w| w[1][0] <= w[0][0]) {
        return Err(r.err(
            "powertrain.torque_curve_rpm_nm",
            "rpm values must increase strictly",
        ));
    }
    if curve.iter().all(|p| p[1] <= 0.0) {
        return Err(r.err(
            "powertrain.torque_curve_rpm_nm",
            "all torques are zero; the car cannot move",
        ));
    }
    let gear_ratios = r
        .list("powertrain.gear_ratios", Range::open_closed(0.0, 50.0), 1)?
        .ok_or_else(|| {
            r.err(
                "powertrain.gear_ratios",
                "missing; expected an array of ratios > 0",
            )
        })?;
    if gear_ratios.windows(2).any(|w| w[1] >= w[0]) {
        return Err(r.err(
            "powertrain.gear_ratios",
            "ratios must decrease from first gear to top gear",
        ));
    }
    let shift_rpm = r.f64("powertrain.shift_rpm", Range::open_closed(0.0, 50000.0))?;
    if shift_rpm <= curve[0][0] {
        return Err(r.err(
            "powertrain.shift_rpm",
            format!(
                "{shift_rpm} must be above the first torque-curve rpm {}",
                curve[0][0]
            ),
        ));
    }
    let rotating_mass_factor = r
        .list(
            "powertrain.rotating_mass_factor",
            Range::closed(0.0, 2.0),
            1,
        )?
        .unwrap_or_default();
    if !rotating_mass_factor.is_empty() && rotating_mass_factor.len() != gear_ratios.len() {
        return Err(r.err(
            "powertrain.rotating_mass_factor",
            format!(
                "expected one factor per gear of `powertrain.gear_ratios` ({}), found {}",
                gear_ratios.len(),
                rotating_mass_factor.len()
            ),
        ));
    }
    let powertrain = Powertrain {
        layout,
        torque_split_front: r.f64_or("powertrain.torque_split_front", 0.4, Range::FRACTION)?,
        torque_curve_rpm_nm: curve,
        gear_ratios,
        final_drive: r.f64("powertrain.final_drive", Range::open_closed(0.0, 50.0))?,
        shift_rpm,
        efficiency: r.f64_or("powertrain.efficiency", 0.9, Range::open_closed(0.0, 1.0))?,
        differential,
        lsd_locking: r.f64_or("powertrain.lsd_locking", 0.35, Range::FRACTION)?,
        rotating_mass_factor,
    };
    Ok(powertrain)
}

/// The `[suspension]` section, every key range-checked.
fn read_suspension(r: &Reader) -> Result<Suspension, InputError> {
    let suspension = Suspension {
        roll_centre_front_m: r.f64_or(
            "suspension.roll_centre_front_m",
            0.05,
            Range::closed(-1.0, 2.0),
        )?,
        roll_centre_rear_m: r.f64_or(
            "suspension.roll_centre_rear_m",
            0.08,
            Range::closed(-1.0, 2.0),
        )?,
        motion_ratio_front: r.f64_or(
            "suspension.motion_ratio_front",
            1.0,
            Range::open_closed(0.0, 5.0),
        )?,
        motion_ratio_rear: r.f64_or(
            "suspension.motion_ratio_rear",
            1.0,
            Range::open_closed(0.0, 5.0),
        )?,
        camber_gain_front_deg_per_deg: r.f64_or(
            "suspension.camber_gain_front_deg_per_deg",
            0.5,
            Range::FRACTION,
        )?,
        camber_gain_rear_deg_per_deg: r.f64_or(
            "suspension.camber_gain_rear_deg_per_deg",
            0.5,
            Range::FRACTION,
        )?,
    };
    Ok(suspension)
}

/// The `[setup]` section, each key within its parameter spec's range
/// (the tyre pressures default to the tyres' optimum).
fn read_setup(
    r: &Reader,
    tyre_front: &TyreParams,
    tyre_rear: &TyreParams,
) -> Result<Setup, InputError> {
    let setup_key = |p: &'static str| -> Result<f64, InputError> {
        let spec = param_spec(p).expect("setup key has a spec");
        r.f64(p, Range::closed(spec.min, spec.max))
    };
    let setup_opt = |p: &'static str, d: f64| -> Result<f64, InputError> {
        let spec = param_spec(p).expect("setup key has a spec");
        r.f64_or(p, d, Range::closed(spec.min, spec.max))
    };
    let bias_spec = param_spec("setup.brake_bias_front").expect("spec");
    let setup = Setup {
        spring_front_n_per_mm: setup_key("setup.spring_front_n_per_mm")?,
        spring_rear_n_per_mm: setup_key("setup.spring_rear_n_per_mm")?,
        arb_front_nm_per_deg: setup_opt("setup.arb_front_nm_per_deg", 0.0)?,
        arb_rear_nm_per_deg: setup_opt("setup.arb_rear_nm_per_deg", 0.0)?,
        brake_bias_front: r.opt_f64(
            "setup.brake_bias_front",
            Range::closed(bias_spec.min, bias_spec.max),
        )?,
        camber_front_deg: setup_opt("setup.camber_front_deg", 0.0)?,
        camber_rear_deg: setup_opt("setup.camber_rear_deg", 0.0)?,
        tyre_pressure_front_bar: setup_opt(
            "setup.tyre_pressure_front_bar",
            tyre_front.optimum_pressure_bar,
        )?,
        tyre_pressure_rear_bar: setup_opt(
            "setup.tyre_pressure_rear_bar",
            tyre_rear.optimum_pressure_bar,
        )?,
        toe_front_deg: setup_opt("setup.toe_front_deg", 0.0)?,
        toe_rear_deg: setup_opt("setup.toe_rear_deg", 0.0)?,
        castor_deg: setup_opt("setup.castor_deg", 6.0)?,
        damper_bump_front_n_s_per_m: setup_opt("setup.damper_bump_front_n_s_per_m", 5000.0)?,
        damper_bump_rear_n_s_per_m: setup_opt("setup.damper_bump_rear_n_s_per_m", 5000.0)?,
        damper_rebound_front_n_s_per_m: setup_opt("setup.damper_rebound_front_n_s_per_m", 8000.0)?,
        damper_rebound_rear_n_s_per_m: setup_opt("setup.damper_rebound_rear_n_s_per_m", 8000.0)?,
    };
    Ok(setup)
}

/// The `[driver]` section, every key range-checked.
fn read_driver(r: &Reader) -> Result<Driver, InputError> {
    let driver = Driver {
        target_balance_deg: match r.list(
            "driver.target_balance_deg",
            Range::closed(-10.0, 10.0),
            3,
        )? {
            None => [0.0; 3],
            Some(v) if v.len() == 3 => [v[0], v[1], v[2]],
            Some(v) => {
                return Err(r.err(
                    "driver.target_balance_deg",
                    format!("expected [entry, mid, exit], found {} entries", v.len()),
                ));
            }
        },
    };
    Ok(driver)
}

impl Car {
    /// Validate a car document. Every key is range-checked; unknown keys are
    /// errors.
    pub fn from_table(file: &str, doc: &toml::Table) -> Result<Car, InputError> {
        check_sections(file, doc)?;
        let r = Reader::new(file, doc);
        let name = r.string("name")?.unwrap_or_else(|| file.to_string());
        let mass = read_mass(&r)?;
        let geometry = read_geometry(&r)?;
        let aero = read_aero(&r)?;
        let tyre_front = tyre_params(&r, "front")?;
        let tyre_rear = tyre_params(&r, "rear")?;
        let weight_n = mass.total_kg * crate::G_MPS2;
        check_tyre_range(
            &r,
            "front",
            &tyre_front,
            weight_n * mass.front_weight_fraction / 2.0,
        )?;
        check_tyre_range(
            &r,
            "rear",
            &tyre_rear,
            weight_n * (1.0 - mass.front_weight_fraction) / 2.0,
        )?;
        let powertrain = read_powertrain(&r)?;
        check_gearing(&r, &powertrain, tyre_rear.radius_m)?;
        let suspension = read_suspension(&r)?;
        let setup = read_setup(&r, &tyre_front, &tyre_rear)?;
        let driver = read_driver(&r)?;
        r.finish(&["tyre", "tyre.front", "tyre.rear"])?;
        Ok(Car {
            name,
            source: file.to_string(),
            mass,
            geometry,
            aero,
            tyre_front,
            tyre_rear,
            powertrain,
            suspension,
            setup,
            driver,
        })
    }

    /// Distance CG to front axle `a = L*(1 - front_weight_fraction)` [m].
    pub fn a_m(&self) -> f64 {
        self.geometry.wheelbase_m * (1.0 - self.mass.front_weight_fraction)
    }

    /// Distance CG to rear axle `b = L*front_weight_fraction` [m].
    pub fn b_m(&self) -> f64 {
        self.geometry.wheelbase_m * self.mass.front_weight_fraction
    }

    /// Axle roll stiffness [N m/rad] from springs and anti-roll bar:
    /// `K = k_s*MR^2 * t^2/2 + K_arb` (springs in N/m at the spring, the bar
    /// given as roll stiffness at the axle). Milliken, RCVD eq. 16.5.
    pub fn roll_stiffness_nm_per_rad(&self) -> (f64, f64) {
        let deg = 180.0 / std::f64::consts::PI;
        let s = &self.setup;
        let sus = &self.suspension;
        let kf = s.spring_front_n_per_mm
            * 1000.0
            * sus.motion_ratio_front.powi(2)
            * self.geometry.track_front_m.powi(2)
            / 2.0
            + s.arb_front_nm_per_deg * deg;
        let kr = s.spring_rear_n_per_mm
            * 1000.0
            * sus.motion_ratio_rear.powi(2)
            * self.geometry.track_rear_m.powi(2)
            / 2.0
            + s.arb_rear_nm_per_deg * deg;
        (kf, kr)
    }
}
