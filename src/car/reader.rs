//! A small typed reader over a TOML table that records which keys were used,
//! so that every value is range-checked with a message naming the file, the
//! full dotted key and the allowed range, and unknown keys are reported
//! instead of silently ignored.

use crate::InputError;
use std::cell::{Cell, RefCell};
use std::collections::BTreeSet;

/// An allowed interval for a number. `min_open`/`max_open` exclude the bound.
#[derive(Debug, Clone, Copy)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    pub min_open: bool,
    pub max_open: bool,
}

impl Range {
    /// Strictly positive, finite.
    pub const POSITIVE: Range = Range::open_closed(0.0, f64::INFINITY);
    /// Zero or more, finite.
    pub const NON_NEGATIVE: Range = Range::closed(0.0, f64::INFINITY);
    /// Strictly between 0 and 1.
    pub const FRACTION_OPEN: Range = Range::open(0.0, 1.0);
    /// 0 to 1 inclusive.
    pub const FRACTION: Range = Range::closed(0.0, 1.0);
    /// Any finite number.
    pub const FINITE: Range = Range::closed(f64::NEG_INFINITY, f64::INFINITY);

    pub const fn closed(min: f64, max: f64) -> Range {
        Range {
            min,
            max,
            min_open: false,
            max_open: false,
        }
    }
    pub const fn open(min: f64, max: f64) -> Range {
        Range {
            min,
            max,
            min_open: true,
            max_open: true,
        }
    }
    pub const fn open_closed(min: f64, max: f64) -> Range {
        Range {
            min,
            max,
            min_open: true,
            max_open: false,
        }
    }

    pub fn contains(&self, x: f64) -> bool {
        if !x.is_finite() {
            return false;
        }
        let lo = if self.min_open {
            x > self.min
        } else {
            x >= self.min
        };
        let hi = if self.max_open {
            x < self.max
        } else {
            x <= self.max
        };
        lo && hi
    }

    /// Human description, for example `(0, 1)` or `> 0`.
    pub fn describe(&self) -> String {
        let fmt = |v: f64| {
            if v == v.trunc() && v.abs() < 1e9 {
                format!("{v:.1}")
            } else {
                format!("{v}")
            }
        };
        match (self.min.is_finite(), self.max.is_finite()) {
            (false, false) => "a finite number".to_string(),
            (true, false) => format!(
                "a finite number {} {}",
                if self.min_open { ">" } else { ">=" },
                fmt(self.min)
            ),
            (false, true) => format!(
                "a finite number {} {}",
                if self.max_open { "<" } else { "<=" },
                fmt(self.max)
            ),
            (true, true) => format!(
                "{}{}, {}{}",
                if self.min_open { "(" } else { "[" },
                fmt(self.min),
                fmt(self.max),
                if self.max_open { ")" } else { "]" }
            ),
        }
    }
}

/// A key as messages name it, put into words only when a message or the
/// unknown-key suggestion needs it: a car is built for every probe of the
/// troubleshooter's remedy search, and formatting every key it reads
/// (twice for each tyre key) was most of the cost of a build.
#[derive(Debug, Clone, Copy)]
pub enum Key<'k> {
    /// A dotted path as written: `mass.total_kg`.
    Path(&'k str),
    /// A tyre key: `tyre.AXLE.NAME` for one axle, `tyre.NAME` (`axle`
    /// None) for both.
    Tyre {
        axle: Option<&'k str>,
        name: &'k str,
    },
}

impl<'k> From<&'k str> for Key<'k> {
    fn from(path: &'k str) -> Self {
        Key::Path(path)
    }
}

impl<'k> From<&'k String> for Key<'k> {
    fn from(path: &'k String) -> Self {
        Key::Path(path)
    }
}

impl std::fmt::Display for Key<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Key::Path(p) => f.write_str(p),
            Key::Tyre {
                axle: Some(a),
                name,
            } => write!(f, "tyre.{a}.{name}"),
            Key::Tyre { axle: None, name } => write!(f, "tyre.{name}"),
        }
    }
}

/// Entry `i` of the list at a key, `KEY[i]`, for messages.
struct Indexed<'k>(Key<'k>, usize);

impl std::fmt::Display for Indexed<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}[{}]", self.0, self.1)
    }
}

pub struct Reader<'a> {
    pub file: &'a str,
    root: &'a toml::Table,
    /// `[tyre]`, `[tyre.front]` and `[tyre.rear]`, those that are
    /// tables: every tyre key is read under one of them.
    tyre: Option<&'a toml::Table>,
    tyre_axles: [Option<&'a toml::Table>; 2],
    /// The section (first part of a dotted key) read last and its table:
    /// keys are read section by section, so most reads skip the search
    /// of the top-level table.
    section: Cell<Option<(&'a str, Option<&'a toml::Table>)>>,
    /// The values read, by address in `root` (which this reader borrows,
    /// so they cannot move), in the order read, repeats included; sorted
    /// only by [`Reader::finish`]. (A hash set of the keys' text, then of
    /// the addresses, cost more than the rest of a build.)
    used: RefCell<Vec<*const toml::Value>>,
    /// Every key looked up, present or not: the known keys an unknown one
    /// is compared with for a suggestion (put into words only then).
    asked: RefCell<Vec<Key<'a>>>,
}

fn type_name(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "a string",
        toml::Value::Integer(_) => "an integer",
        toml::Value::Float(_) => "a number",
        toml::Value::Boolean(_) => "a boolean",
        toml::Value::Datetime(_) => "a date",
        toml::Value::Array(_) => "an array",
        toml::Value::Table(_) => "a table",
    }
}

/// Look up a dotted key in a table.
pub fn lookup<'t>(root: &'t toml::Table, key: &str) -> Option<&'t toml::Value> {
    // Split at the dots by hand: `str::split` costs more than the lookups
    // for keys this short.
    let mut rest = key;
    let mut cur: Option<&'t toml::Table> = Some(root);
    loop {
        let (part, tail) = match rest.as_bytes().iter().position(|&b| b == b'.') {
            Some(i) => (&rest[..i], Some(&rest[i + 1..])),
            None => (rest, None),
        };
        let v = cur?.get(part)?;
        match tail {
            None => return Some(v),
            Some(t) => {
                cur = v.as_table();
                rest = t;
            }
        }
    }
}

/// A TOML value as a number (integers are accepted for floats).
pub fn as_number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl<'a> Reader<'a> {
    pub fn new(file: &'a str, root: &'a toml::Table) -> Self {
        let tyre = root.get("tyre").and_then(toml::Value::as_table);
        let axle = |a: &str| tyre.and_then(|t| t.get(a)).and_then(toml::Value::as_table);
        Reader {
            file,
            root,
            tyre,
            tyre_axles: [axle("front"), axle("rear")],
            section: Cell::new(None),
            used: RefCell::new(Vec::with_capacity(128)),
            asked: RefCell::new(Vec::with_capacity(128)),
        }
    }

    pub fn err(&self, key: impl std::fmt::Display, message: impl Into<String>) -> InputError {
        InputError::new(self.file, format!("key `{key}`"), message)
    }

    /// The value at a key, without recording anything.
    fn find(&self, key: Key<'_>) -> Option<&'a toml::Value> {
        match key {
            Key::Path(p) => lookup(self.root, p),
            Key::Tyre { axle: None, name } => self.tyre?.get(name),
            Key::Tyre {
                axle: Some(a),
                name,
            } => match a {
                "front" => self.tyre_axles[0],
                "rear" => self.tyre_axles[1],
                _ => self.tyre?.get(a)?.as_table(),
            }?
            .get(name),
        }
    }

    /// [`Reader::find`], a dotted key's section table taken from the
    /// last read when it is the same section.
    fn find_read(&self, key: Key<'a>) -> Option<&'a toml::Value> {
        let Key::Path(p) = key else {
            return self.find(key);
        };
        let Some(dot) = p.as_bytes().iter().position(|&b| b == b'.') else {
            return self.root.get(p);
        };
        let name = &p[..dot];
        let table = match self.section.get() {
            Some((n, t)) if n == name => t,
            _ => {
                let t = self.root.get(name).and_then(toml::Value::as_table);
                self.section.set(Some((name, t)));
                t
            }
        };
        lookup(table?, &p[dot + 1..])
    }

    fn get(&self, key: Key<'a>) -> Option<&'a toml::Value> {
        self.asked.borrow_mut().push(key);
        let v = self.find_read(key);
        if let Some(v) = v {
            self.used.borrow_mut().push(v as *const toml::Value);
        }
        v
    }

    pub fn has<'k>(&self, key: impl Into<Key<'k>>) -> bool {
        self.find(key.into()).is_some()
    }

    fn number(
        &self,
        key: &dyn std::fmt::Display,
        v: &toml::Value,
        range: Range,
    ) -> Result<f64, InputError> {
        let show = |x: f64| {
            if x != 0.0 && x.is_finite() && (x.abs() >= 1e7 || x.abs() < 1e-4) {
                format!("{x:e}")
            } else {
                format!("{x}")
            }
        };
        let x = as_number(v).ok_or_else(|| {
            self.err(
                key,
                format!(
                    "expected a number in {}, found {}",
                    range.describe(),
                    type_name(v)
                ),
            )
        })?;
        if !range.contains(x) {
            return Err(self.err(
                key,
                format!("{} is out of range; allowed: {}", show(x), range.describe()),
            ));
        }
        Ok(x)
    }

    /// A required number in `range`.
    pub fn f64(&self, key: impl Into<Key<'a>>, range: Range) -> Result<f64, InputError> {
        let key = key.into();
        match self.get(key) {
            Some(v) => self.number(&key, v, range),
            None => Err(self.err(
                key,
                format!("missing; expected a number in {}", range.describe()),
            )),
        }
    }

    /// An optional number in `range`.
    pub fn opt_f64(
        &self,
        key: impl Into<Key<'a>>,
        range: Range,
    ) -> Result<Option<f64>, InputError> {
        let key = key.into();
        match self.get(key) {
            Some(v) => self.number(&key, v, range).map(Some),
            None => Ok(None),
        }
    }

    /// A number with a default.
    pub fn f64_or(
        &self,
        key: impl Into<Key<'a>>,
        default: f64,
        range: Range,
    ) -> Result<f64, InputError> {
        Ok(self.opt_f64(key, range)?.unwrap_or(default))
    }

    /// An axle's tyre value and the key it came from: `tyre.AXLE.NAME`,
    /// else `tyre.NAME`. `tyre.NAME` counts as read either way, as a key
    /// another took the place of (both axles may override it).
    fn tyre_value(&self, axle: &'a str, name: &'a str) -> Option<(Key<'a>, &'a toml::Value)> {
        let both = Key::Tyre { axle: None, name };
        let own = Key::Tyre {
            axle: Some(axle),
            name,
        };
        let common = self.get(both);
        match self.get(own) {
            Some(v) => Some((own, v)),
            None => common.map(|v| (both, v)),
        }
    }

    /// An axle's tyre number ([`Reader::tyre_value`]) in `range`, or the
    /// default; missing without a default names `tyre.AXLE.NAME`.
    pub fn tyre_f64(
        &self,
        axle: &'a str,
        name: &'a str,
        default: Option<f64>,
        range: Range,
    ) -> Result<f64, InputError> {
        match (self.tyre_value(axle, name), default) {
            (Some((key, v)), _) => self.number(&key, v, range),
            (None, Some(d)) => Ok(d),
            (None, None) => Err(self.err(
                Key::Tyre {
                    axle: Some(axle),
                    name,
                },
                format!("missing; expected a number in {}", range.describe()),
            )),
        }
    }

    /// An axle's tyre list of numbers ([`Reader::tyre_value`], then as
    /// [`Reader::list`]) with the key it came from.
    pub fn tyre_list(
        &self,
        axle: &'a str,
        name: &'a str,
        range: Range,
        min_len: usize,
    ) -> Result<Option<(Key<'a>, Vec<f64>)>, InputError> {
        match self.tyre_value(axle, name) {
            Some((key, v)) => Ok(Some((key, self.list_of(key, v, range, min_len)?))),
            None => Ok(None),
        }
    }

    pub fn string(&self, key: impl Into<Key<'a>>) -> Result<Option<String>, InputError> {
        let key = key.into();
        match self.get(key) {
            Some(toml::Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(self.err(key, format!("expected a string, found {}", type_name(v)))),
            None => Ok(None),
        }
    }

    /// One of a fixed set of words.
    pub fn choice(
        &self,
        key: impl Into<Key<'a>>,
        allowed: &[&str],
        default: Option<&str>,
    ) -> Result<String, InputError> {
        let key = key.into();
        match self.string(key)? {
            Some(s) => {
                if allowed.contains(&s.as_str()) {
                    Ok(s)
                } else {
                    Err(self.err(
                        key,
                        format!(
                            "\"{}\" is not allowed; expected one of {}{}",
                            crate::error::quote(&s),
                            allowed.join(" | "),
                            crate::error::did_you_mean(&s, allowed.iter().copied())
                        ),
                    ))
                }
            }
            None => default.map(|d| d.to_string()).ok_or_else(|| {
                self.err(
                    key,
                    format!("missing; expected one of {}", allowed.join(" | ")),
                )
            }),
        }
    }

    /// A list of numbers, each in `range`, with at least `min_len` entries.
    pub fn list(
        &self,
        key: impl Into<Key<'a>>,
        range: Range,
        min_len: usize,
    ) -> Result<Option<Vec<f64>>, InputError> {
        let key = key.into();
        match self.get(key) {
            Some(v) => self.list_of(key, v, range, min_len).map(Some),
            None => Ok(None),
        }
    }

    /// The value `v` at `key` as a list for [`Reader::list`].
    fn list_of(
        &self,
        key: Key<'a>,
        v: &toml::Value,
        range: Range,
        min_len: usize,
    ) -> Result<Vec<f64>, InputError> {
        let arr = v.as_array().ok_or_else(|| {
            self.err(
                key,
                format!("expected an array of numbers, found {}", type_name(v)),
            )
        })?;
        if arr.len() < min_len {
            return Err(self.err(
                key,
                format!("expected at least {min_len} entries, found {}", arr.len()),
            ));
        }
        arr.iter()
            .enumerate()
            .map(|(i, e)| self.number(&Indexed(key, i), e, range))
            .collect()
    }

    /// A list of `[x, y]` pairs.
    pub fn pairs(
        &self,
        key: impl Into<Key<'a>>,
        rx: Range,
        ry: Range,
        min_len: usize,
    ) -> Result<Option<Vec<[f64; 2]>>, InputError> {
        let key = key.into();
        let v = match self.get(key) {
            Some(v) => v,
            None => return Ok(None),
        };
        let arr = v.as_array().ok_or_else(|| {
            self.err(
                key,
                format!("expected an array of [x, y] pairs, found {}", type_name(v)),
            )
        })?;
        if arr.len() < min_len {
            return Err(self.err(
                key,
                format!("expected at least {min_len} pairs, found {}", arr.len()),
            ));
        }
        let mut out = Vec::with_capacity(arr.len());
        for (i, e) in arr.iter().enumerate() {
            let k = Indexed(key, i);
            let pair = e
                .as_array()
                .filter(|p| p.len() == 2)
                .ok_or_else(|| self.err(&k, "expected a pair [x, y]"))?;
            out.push([
                self.number(&k, &pair[0], rx)?,
                self.number(&k, &pair[1], ry)?,
            ]);
        }
        Ok(Some(out))
    }

    /// Every leaf key that was present but never read is an error.
    /// A table not named in `allowed_tables` must hold a value that was
    /// read somewhere below it, or it is reported as one unknown key.
    pub fn finish(&self, allowed_tables: &[&str]) -> Result<(), InputError> {
        let mut used = self.used.borrow_mut();
        used.sort_unstable();
        used.dedup();
        let unknown = first_unread(self.root, "", allowed_tables, &used);
        if let Some(k) = unknown {
            // Sorted and deduplicated, the order the suggestion's ties
            // were always broken in.
            let asked: Vec<String> = self.asked.borrow().iter().map(Key::to_string).collect();
            let known: BTreeSet<&str> = asked.iter().map(String::as_str).collect();
            return Err(InputError::new(
                self.file,
                format!("key `{k}`"),
                format!(
                    "unknown key{} (see README, \"Car file keys\", for every key and its unit)",
                    crate::error::did_you_mean(&k, known)
                ),
            ));
        }
        Ok(())
    }
}

/// Whether `v` is one of the values read (`used` sorted).
fn was_read(used: &[*const toml::Value], v: &toml::Value) -> bool {
    used.binary_search(&(v as *const toml::Value)).is_ok()
}

/// The first key of `t` (depth-first, as a dotted path after `prefix`)
/// that was present but never read: a leaf not in `used`, or a table not in
/// `allowed` with no read value anywhere below it.
fn first_unread(
    t: &toml::Table,
    prefix: &str,
    allowed: &[&str],
    used: &[*const toml::Value],
) -> Option<String> {
    for (k, v) in t {
        let key = || {
            if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            }
        };
        match v {
            toml::Value::Table(sub) => {
                let key = key();
                if !allowed.contains(&key.as_str()) && !any_read(sub, used) {
                    return Some(key);
                }
                if let Some(u) = first_unread(sub, &key, allowed, used) {
                    return Some(u);
                }
            }
            _ if !was_read(used, v) => return Some(key()),
            _ => {}
        }
    }
    None
}

/// Whether any value below `t` was read.
fn any_read(t: &toml::Table, used: &[*const toml::Value]) -> bool {
    t.values().any(|v| match v {
        toml::Value::Table(sub) => any_read(sub, used),
        _ => was_read(used, v),
    })
}

/// Visit every key of `t` depth-first as a dotted path; `f(key, is_table)`
/// returns whether to descend into a table.
pub fn walk(t: &toml::Table, prefix: &str, f: &mut dyn FnMut(&str, bool) -> bool) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => {
                if f(&key, true) {
                    walk(sub, &key, f);
                }
            }
            _ => {
                f(&key, false);
            }
        }
    }
}
