//! The two keys the tables are grouped by: which controller, and at which traffic density.
//!
//! Both serialise as before (a lowercase name, a number of veh/s), so the result files keep
//! their layout; in the code they are compared as values, not as strings or with an epsilon.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::error::{EvalError, invalid};

/// The controllers this crate compares. The order is the tables' order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ControllerKind {
    /// PASAC from a checkpoint.
    Pasac,
    /// TLACC (Algorithm 2), the paper's MPC.
    Tlacc,
    /// The MPC on the current lane only, never changing.
    Acc,
    /// The rule-based lane changer with the same longitudinal MPC.
    Rule,
}

impl ControllerKind {
    /// Every kind, in the tables' order.
    pub const ALL: [ControllerKind; 4] = [Self::Pasac, Self::Tlacc, Self::Acc, Self::Rule];

    /// The name used on the command line and in the result files (`pasac`, `tlacc`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Self::Pasac => "pasac",
            Self::Tlacc => "tlacc",
            Self::Acc => "acc",
            Self::Rule => "rule",
        }
    }

    /// The name in tables and figures: `MPC` for TLACC, as the paper calls it.
    pub fn label(self) -> &'static str {
        match self {
            Self::Pasac => "PASAC",
            Self::Tlacc => "MPC",
            Self::Acc => "ACC",
            Self::Rule => "Rule-based",
        }
    }
}

impl fmt::Display for ControllerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ControllerKind {
    type Err = EvalError;

    /// A [`ControllerKind::name`], or `mpc` for TLACC.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s == "mpc" {
            return Ok(Self::Tlacc);
        }
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let known: Vec<&str> = Self::ALL.iter().map(|k| k.name()).collect();
                invalid(
                    "controller",
                    format!("unknown controller `{s}` (known: {})", known.join(", ")),
                )
            })
    }
}

/// A row of the tables: which controller runs, under the row's name. TLACC, ACC and the
/// rule-based baseline have one row each, named as their kind (`tlacc`, `acc`, `rule`); PASAC
/// has one row per set of checkpoints, named `pasac` (Table 2's, `checkpoints/seed*/`) or
/// `pasac-<suffix>` (`pasac-tuned`: `checkpoints/tuned-r25/seed*/`). It serialises as its name, so
/// the result files keep their layout. Rows order by kind (the tables' order), then by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ControllerId {
    kind: ControllerKind,
    name: &'static str,
}

impl ControllerId {
    /// The paper's MPC row.
    pub const TLACC: Self = Self::of(ControllerKind::Tlacc);
    /// Table 2's PASAC row.
    pub const PASAC: Self = Self::of(ControllerKind::Pasac);

    /// The row of `kind` under its own name.
    pub const fn of(kind: ControllerKind) -> Self {
        let name = match kind {
            ControllerKind::Pasac => "pasac",
            ControllerKind::Tlacc => "tlacc",
            ControllerKind::Acc => "acc",
            ControllerKind::Rule => "rule",
        };
        Self { kind, name }
    }

    /// A PASAC row named `name`: `pasac` or `pasac-` followed by lowercase letters, digits,
    /// `-` or `_`.
    pub fn pasac(name: &str) -> Result<Self, EvalError> {
        let suffix_ok = |s: &str| {
            !s.is_empty()
                && s.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-' || c == '_')
        };
        match name.strip_prefix("pasac") {
            Some("") => Ok(Self::PASAC),
            Some(rest) if rest.strip_prefix('-').is_some_and(suffix_ok) => Ok(Self {
                kind: ControllerKind::Pasac,
                name: intern(name),
            }),
            _ => Err(invalid(
                "controller",
                format!(
                    "a PASAC row is named `pasac` or `pasac-<suffix>` (lowercase letters, digits,                      `-`, `_`), got `{name}`"
                ),
            )),
        }
    }

    /// Which controller runs this row.
    pub fn kind(self) -> ControllerKind {
        self.kind
    }

    /// The row's name in result files and on the command line.
    pub fn name(self) -> &'static str {
        self.name
    }

    /// The name in tables and figures: the kind's label, with a named PASAC row's suffix
    /// (`PASAC-tuned`).
    pub fn label(self) -> String {
        match self.name.strip_prefix("pasac") {
            Some(rest) if self.kind == ControllerKind::Pasac => format!("PASAC{rest}"),
            _ => self.kind.label().to_string(),
        }
    }
}

/// Row names live for the whole run: a few short strings, interned so that the key stays `Copy`.
fn intern(name: &str) -> &'static str {
    use std::collections::HashSet;
    use std::sync::{Mutex, OnceLock};
    static NAMES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut set = NAMES
        .get_or_init(Mutex::default)
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some(&s) = set.get(name) {
        return s;
    }
    let s: &'static str = Box::leak(name.to_owned().into_boxed_str());
    set.insert(s);
    s
}

impl From<ControllerKind> for ControllerId {
    fn from(kind: ControllerKind) -> Self {
        Self::of(kind)
    }
}

impl PartialOrd for ControllerId {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for ControllerId {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        (self.kind, self.name).cmp(&(other.kind, other.name))
    }
}

impl fmt::Display for ControllerId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name)
    }
}

impl FromStr for ControllerId {
    type Err = EvalError;

    /// A kind's name (or `mpc`), or a PASAC row's name.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.starts_with("pasac") {
            return Self::pasac(s);
        }
        s.parse::<ControllerKind>().map(Self::of)
    }
}

impl Serialize for ControllerId {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name)
    }
}

impl<'de> Deserialize<'de> for ControllerId {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// A traffic flow, veh/s, as a key: finite and non-negative, equal to another when both round
/// to the same nano-veh/s (so that 0.1 + 0.2 and 0.3 are one density), ordered by value.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(try_from = "f64", into = "f64")]
pub struct Density(f64);

impl Density {
    /// The density `veh_per_s`; an error for a NaN, infinite or negative value.
    pub fn new(veh_per_s: f64) -> Result<Self, EvalError> {
        if veh_per_s.is_finite() && veh_per_s >= 0.0 {
            Ok(Self(veh_per_s))
        } else {
            Err(invalid(
                "density",
                format!("must be finite and >= 0 veh/s, got {veh_per_s}"),
            ))
        }
    }

    /// A density known at compile time to be valid (the paper's tables).
    pub(crate) const fn known(veh_per_s: f64) -> Self {
        Self(veh_per_s)
    }

    /// The value, veh/s.
    pub fn get(self) -> f64 {
        self.0
    }

    fn key(self) -> i64 {
        // Finite and below 9.2e9 veh/s by construction where it matters; `as` saturates.
        (self.0 * 1e9).round() as i64
    }
}

impl PartialEq for Density {
    fn eq(&self, other: &Self) -> bool {
        self.key() == other.key()
    }
}

impl Eq for Density {}

impl std::hash::Hash for Density {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.key().hash(state);
    }
}

impl PartialOrd for Density {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Density {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.key().cmp(&other.key())
    }
}

impl TryFrom<f64> for Density {
    type Error = EvalError;
    fn try_from(v: f64) -> Result<Self, Self::Error> {
        Self::new(v)
    }
}

impl From<Density> for f64 {
    fn from(d: Density) -> f64 {
        d.0
    }
}

impl fmt::Display for Density {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.0, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kinds_parse_from_their_names_and_mpc() {
        for k in ControllerKind::ALL {
            assert_eq!(k.name().parse::<ControllerKind>().unwrap(), k);
            assert_eq!(k.to_string(), k.name());
        }
        assert_eq!(
            "mpc".parse::<ControllerKind>().unwrap(),
            ControllerKind::Tlacc
        );
        let err = "sac".parse::<ControllerKind>().unwrap_err().to_string();
        assert!(
            err.contains("unknown controller `sac`") && err.contains("pasac"),
            "{err}"
        );
        // The tables' order.
        let mut v = vec![
            ControllerKind::Rule,
            ControllerKind::Pasac,
            ControllerKind::Tlacc,
        ];
        v.sort();
        assert_eq!(
            v,
            [
                ControllerKind::Pasac,
                ControllerKind::Tlacc,
                ControllerKind::Rule
            ]
        );
        assert_eq!(
            serde_json::to_string(&ControllerKind::Tlacc).unwrap(),
            "\"tlacc\""
        );
    }

    #[test]
    fn pasac_rows_are_named_and_order_after_the_kind() {
        let tuned: ControllerId = "pasac-tuned".parse().unwrap();
        assert_eq!(tuned.kind(), ControllerKind::Pasac);
        assert_eq!(tuned.label(), "PASAC-tuned");
        assert_eq!(ControllerId::PASAC.label(), "PASAC");
        assert_eq!(ControllerId::TLACC.label(), "MPC");
        assert_eq!("mpc".parse::<ControllerId>().unwrap(), ControllerId::TLACC);
        // Interned: parsing twice gives the same key.
        assert_eq!("pasac-tuned".parse::<ControllerId>().unwrap(), tuned);
        let mut v = vec![ControllerId::TLACC, tuned, ControllerId::PASAC];
        v.sort();
        assert_eq!(v, [ControllerId::PASAC, tuned, ControllerId::TLACC]);
        assert_eq!(serde_json::to_string(&tuned).unwrap(), "\"pasac-tuned\"");
        assert_eq!(
            serde_json::from_str::<ControllerId>("\"tlacc\"").unwrap(),
            ControllerId::TLACC
        );
        for bad in ["pasacx", "pasac-", "pasac-Tuned", "pasac-a b", "sac"] {
            let e = bad.parse::<ControllerId>().unwrap_err().to_string();
            assert!(e.contains(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn densities_compare_as_values_and_serialise_as_numbers() {
        let a = Density::new(0.1 + 0.2).unwrap();
        let c = Density::new(0.3).unwrap();
        assert_ne!(0.1 + 0.2, 0.3);
        assert_eq!(a, c);
        let b = Density::new(0.11).unwrap();
        assert!(Density::new(0.05).unwrap() < b);
        assert_ne!(Density::new(0.2).unwrap(), b);
        assert_eq!(serde_json::to_string(&b).unwrap(), "0.11");
        assert_eq!(serde_json::from_str::<Density>("0.2").unwrap().get(), 0.2);
        for bad in [f64::NAN, f64::INFINITY, -0.1] {
            assert!(Density::new(bad).is_err(), "{bad}");
        }
        assert!(serde_json::from_str::<Density>("-1.0").is_err());
    }
}
