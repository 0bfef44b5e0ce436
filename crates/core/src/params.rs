//! Physical parameters of the planet and the satellite, and their table.
//!
//! [`PARAMETERS`] is the one place that says each parameter's name, unit, meaning, sign rule
//! and default: [`Params::default`] and [`Params::validate`] read it, and so do the Python
//! bindings (the constructor, `replace`, `as_dict`, the docstrings), the Python layer (the
//! units of ensembles and maps, the command line's options) and the tests that check the
//! stubs and the field docs below against it. A new numeric parameter is one entry here and
//! its field in [`Params`].

use crate::error::{Error, Result};

/// The sign rule of a parameter, checked by [`Params::validate`] (beside finiteness, which
/// every parameter must have).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// Greater than zero.
    Positive,
    /// Zero or greater.
    NonNegative,
}

impl Rule {
    /// The rule's name, as the docs and Python state it: `positive`, `non-negative`.
    pub const fn as_str(self) -> &'static str {
        match self {
            Self::Positive => "positive",
            Self::NonNegative => "non-negative",
        }
    }

    /// Whether `value` keeps the rule (NaN keeps none).
    pub fn holds(self, value: f64) -> bool {
        match self {
            Self::Positive => value > 0.0,
            Self::NonNegative => value >= 0.0,
        }
    }

    /// The rule a value that breaks it is told, in [`Error::InvalidParameter`].
    const fn broken(self) -> &'static str {
        match self {
            Self::Positive => "must be positive",
            Self::NonNegative => "must not be negative",
        }
    }
}

/// One physical parameter: a field of [`Params`], what it is, its unit, its rule and its
/// default. The entries of [`PARAMETERS`] are the only values of this type.
#[derive(Clone, Copy)]
pub struct Parameter {
    /// The field's name, in Rust and in Python (`gm`, `k`, `planet_radius`).
    pub name: &'static str,
    /// Its SI unit (`m^3/s^2`, `kg`, `kg/s^2`, `m`, `kg/s`), as labels and attributes print it.
    pub unit: &'static str,
    /// What it is, in a few words starting in lower case: "stiffness k of the spring".
    pub doc: &'static str,
    /// The sign rule (beyond being finite).
    pub rule: Rule,
    /// Its value in [`Params::default`], the paper's Earth example.
    pub default: f64,
    get: fn(&Params) -> f64,
    set: fn(&mut Params, f64),
}

impl Parameter {
    /// The parameter's value in `params`.
    pub fn value(&self, params: &Params) -> f64 {
        (self.get)(params)
    }

    /// Sets the parameter in `params` to `value`, unchecked: [`Params::validate`] checks the
    /// result.
    pub fn set(&self, params: &mut Params, value: f64) {
        (self.set)(params, value)
    }

    /// The field's doc sentence, as Rust and Python state it: what it is, its unit and its
    /// rule, "Stiffness k of the spring, kg/s^2 (non-negative).".
    pub fn sentence(&self) -> String {
        let mut doc = self.doc.chars();
        let first = doc.next().map(|c| c.to_uppercase().collect::<String>());
        format!(
            "{}{}, {} ({}).",
            first.unwrap_or_default(),
            doc.as_str(),
            self.unit,
            self.rule.as_str()
        )
    }
}

impl std::fmt::Debug for Parameter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Parameter")
            .field("name", &self.name)
            .field("unit", &self.unit)
            .field("doc", &self.doc)
            .field("rule", &self.rule)
            .field("default", &self.default)
            .finish()
    }
}

/// Every physical parameter, in the order of the fields of [`Params`], of Python's
/// constructor, `repr` and `as_dict`. The defaults are the paper's Earth example.
pub const PARAMETERS: &[Parameter] = &[
    Parameter {
        name: "gm",
        unit: "m^3/s^2",
        doc: "gravitational parameter GM of the planet",
        rule: Rule::Positive,
        default: 3.986005e14,
        get: |p| p.gm,
        set: |p, v| p.gm = v,
    },
    Parameter {
        name: "m1",
        unit: "kg",
        doc: "mass of the point A1",
        rule: Rule::Positive,
        default: 10.0,
        get: |p| p.m1,
        set: |p, v| p.m1 = v,
    },
    Parameter {
        name: "m2",
        unit: "kg",
        doc: "mass of the point A2",
        rule: Rule::Positive,
        default: 10.0,
        get: |p| p.m2,
        set: |p, v| p.m2 = v,
    },
    Parameter {
        name: "k",
        unit: "kg/s^2",
        doc: "stiffness k of the spring",
        rule: Rule::NonNegative,
        default: 0.001,
        get: |p| p.k,
        set: |p, v| p.k = v,
    },
    Parameter {
        name: "l",
        unit: "m",
        doc: "natural length l of the spring",
        rule: Rule::NonNegative,
        default: 2.0,
        get: |p| p.l,
        set: |p, v| p.l = v,
    },
    Parameter {
        name: "mu",
        unit: "kg/s",
        doc: "viscous friction coefficient mu along the line A1A2",
        rule: Rule::NonNegative,
        default: 0.0,
        get: |p| p.mu,
        set: |p, v| p.mu = v,
    },
    Parameter {
        name: "planet_radius",
        unit: "m",
        doc: "radius of the planet",
        rule: Rule::NonNegative,
        default: 6_371_000.0,
        get: |p| p.planet_radius,
        set: |p, v| p.planet_radius = v,
    },
];

/// The entry of [`PARAMETERS`] named `name`, if any.
pub fn parameter(name: &str) -> Option<&'static Parameter> {
    PARAMETERS.iter().find(|p| p.name == name)
}

/// The physical parameters (SI units), one field per entry of [`PARAMETERS`], which states
/// each one's unit, rule and default.
///
/// [`Params::default`] is the paper's Earth example: `GM = 3.986005e14 m^3/s^2`,
/// `m1 = m2 = 10 kg`, `k = 0.001 kg/s^2`, `l = 2 m`, `mu = 0`, planet radius 6 371 000 m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Gravitational parameter GM of the planet, m^3/s^2 (positive).
    pub gm: f64,
    /// Mass of the point A1, kg (positive).
    pub m1: f64,
    /// Mass of the point A2, kg (positive).
    pub m2: f64,
    /// Stiffness k of the spring, kg/s^2 (non-negative).
    pub k: f64,
    /// Natural length l of the spring, m (non-negative).
    pub l: f64,
    /// Viscous friction coefficient mu along the line A1A2, kg/s (non-negative).
    pub mu: f64,
    /// Radius of the planet, m (non-negative). A point that reaches it has hit the planet
    /// (the impact event).
    pub planet_radius: f64,
}

impl Default for Params {
    /// Every parameter at its [`Parameter::default`].
    fn default() -> Self {
        let mut params = Self {
            gm: f64::NAN,
            m1: f64::NAN,
            m2: f64::NAN,
            k: f64::NAN,
            l: f64::NAN,
            mu: f64::NAN,
            planet_radius: f64::NAN,
        };
        for parameter in PARAMETERS {
            parameter.set(&mut params, parameter.default);
        }
        params
    }
}

impl Params {
    /// Total mass `m1 + m2`, kg (infinite when the sum overflows, which
    /// [`Params::validate`] refuses).
    pub fn total_mass(&self) -> f64 {
        self.m1 + self.m2
    }

    /// Reduced mass `m1 m2 / (m1 + m2)`, kg. Where the product or the sum would overflow
    /// (or the product underflow) it is computed as `small / (1 + small/large)` instead,
    /// which cannot: `5e159` for two masses of `1e160`.
    pub fn reduced_mass(&self) -> f64 {
        let product = self.m1 * self.m2;
        let sum = self.m1 + self.m2;
        if product.is_finite() && product >= f64::MIN_POSITIVE && sum.is_finite() {
            return product / sum;
        }
        let (small, large) = if self.m1 <= self.m2 {
            (self.m1, self.m2)
        } else {
            (self.m2, self.m1)
        };
        small / (1.0 + small / large)
    }

    /// Checks every rule: all values finite and each of [`PARAMETERS`] keeping its
    /// [`Rule`] (`gm`, `m1`, `m2` positive; `k`, `l`, `mu`, `planet_radius` non-negative);
    /// and the derived quantities that the models divide by finite and positive: the total
    /// mass `m1 + m2`, the reduced mass and the inverses `1/m1`, `1/m2`, `1/m_red` (masses
    /// near `1e308` or near the smallest subnormal break these). The error names the first
    /// parameter, in the table's order, that breaks one.
    pub fn validate(&self) -> Result<()> {
        for parameter in PARAMETERS {
            let (name, value) = (parameter.name, parameter.value(self));
            if !value.is_finite() {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    rule: "must be a finite number",
                });
            }
            if !parameter.rule.holds(value) {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    rule: parameter.rule.broken(),
                });
            }
        }
        // The derived quantities: a mass whose sum, reduced mass or inverse leaves the range
        // of doubles would give infinities (and NaN) in every model.
        let larger = if self.m1 >= self.m2 {
            ("m1", self.m1)
        } else {
            ("m2", self.m2)
        };
        let smaller = if self.m1 >= self.m2 {
            ("m2", self.m2)
        } else {
            ("m1", self.m1)
        };
        if !self.total_mass().is_finite() {
            return Err(Error::InvalidParameter {
                name: larger.0,
                value: larger.1,
                rule: "the total mass m1 + m2 overflows the range of doubles",
            });
        }
        let reduced = self.reduced_mass();
        if !(reduced > 0.0 && (1.0 / reduced).is_finite() && (1.0 / smaller.1).is_finite()) {
            return Err(Error::InvalidParameter {
                name: smaller.0,
                value: smaller.1,
                rule: "the mass is so small that its inverse or the reduced mass's overflows the range of doubles",
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_papers_example_and_valid() {
        let p = Params::default();
        assert_eq!(p.gm, 3.986005e14);
        assert_eq!((p.m1, p.m2, p.k, p.l, p.mu), (10.0, 10.0, 0.001, 2.0, 0.0));
        assert_eq!(p.planet_radius, 6_371_000.0);
        p.validate().unwrap();
        assert_eq!(p.total_mass(), 20.0);
        assert_eq!(p.reduced_mass(), 5.0);
    }

    /// The fields of `p` in their declared order: a field added to `Params` and not here is
    /// a compile error in the struct literal of `each_field_is_one_entry`.
    fn field_values(p: &Params) -> [(&'static str, f64); 7] {
        [
            ("gm", p.gm),
            ("m1", p.m1),
            ("m2", p.m2),
            ("k", p.k),
            ("l", p.l),
            ("mu", p.mu),
            ("planet_radius", p.planet_radius),
        ]
    }

    #[test]
    fn each_field_is_one_entry() {
        // Every entry reads and writes its own field and no other: set entry i to i + 1 in
        // a NaN-filled Params, and each field holds its entry's number.
        let mut p = Params {
            gm: f64::NAN,
            m1: f64::NAN,
            m2: f64::NAN,
            k: f64::NAN,
            l: f64::NAN,
            mu: f64::NAN,
            planet_radius: f64::NAN,
        };
        for (i, parameter) in PARAMETERS.iter().enumerate() {
            parameter.set(&mut p, (i + 1) as f64);
        }
        let fields = field_values(&p);
        assert_eq!(PARAMETERS.len(), fields.len());
        for (i, ((name, value), entry)) in fields.iter().zip(PARAMETERS).enumerate() {
            assert_eq!(*name, entry.name, "entry {i} is not the field {name}");
            assert_eq!(
                *value,
                (i + 1) as f64,
                "entry {i} ({name}) sets another field"
            );
            assert_eq!(
                entry.value(&p),
                *value,
                "entry {i} ({name}) reads another field"
            );
            assert_eq!(parameter(name).map(|e| e.name), Some(*name));
        }
        assert!(parameter("K").is_none() && parameter("").is_none());
        // The defaults are the table's.
        let d = Params::default();
        for ((name, value), entry) in field_values(&d).iter().zip(PARAMETERS) {
            assert_eq!(
                value.to_bits(),
                entry.default.to_bits(),
                "default of {name}"
            );
            assert!(entry.rule.holds(entry.default), "default of {name}");
        }
    }

    #[test]
    fn each_field_doc_is_its_entrys_sentence() {
        // The doc comment of each field of `Params` (its first sentence, the text before
        // the first ". " or the end) is `Parameter::sentence`: what it is, unit, rule.
        let source = include_str!("params.rs");
        let body = source
            .split("pub struct Params {")
            .nth(1)
            .and_then(|rest| rest.split("\n}").next())
            .expect("the struct Params in params.rs");
        let mut doc = String::new();
        let mut documented = Vec::new();
        for line in body.lines().map(str::trim) {
            if let Some(text) = line.strip_prefix("///") {
                doc.push_str(text.trim());
                doc.push(' ');
            } else if let Some(field) = line.strip_prefix("pub ") {
                let name = field.split(':').next().unwrap().trim();
                let entry = parameter(name)
                    .unwrap_or_else(|| panic!("the field {name} has no entry in PARAMETERS"));
                let sentence = entry.sentence();
                let text = doc.trim_end();
                assert!(
                    text == sentence || text.starts_with(&format!("{sentence} ")),
                    "the doc of Params::{name} is {text:?}; its entry says {sentence:?}"
                );
                documented.push(name);
                doc.clear();
            }
        }
        let names: Vec<_> = PARAMETERS.iter().map(|p| p.name).collect();
        assert_eq!(
            documented, names,
            "the fields of Params and the entries' order"
        );
    }

    #[test]
    fn sentences_and_rules() {
        let k = parameter("k").unwrap();
        assert_eq!(
            k.sentence(),
            "Stiffness k of the spring, kg/s^2 (non-negative)."
        );
        assert_eq!(format!("{k:?}").split(", get").count(), 1);
        assert!(format!("{k:?}").contains("unit: \"kg/s^2\""));
        assert!(Rule::Positive.holds(1e-300) && !Rule::Positive.holds(0.0));
        assert!(Rule::NonNegative.holds(0.0) && !Rule::NonNegative.holds(-0.1));
        assert!(!Rule::Positive.holds(f64::NAN) && !Rule::NonNegative.holds(f64::NAN));
        // Each entry's unit, once: SI, as the rest of the crate states it.
        let units: Vec<_> = PARAMETERS.iter().map(|p| (p.name, p.unit)).collect();
        assert_eq!(
            units,
            [
                ("gm", "m^3/s^2"),
                ("m1", "kg"),
                ("m2", "kg"),
                ("k", "kg/s^2"),
                ("l", "m"),
                ("mu", "kg/s"),
                ("planet_radius", "m"),
            ]
        );
    }

    fn rejects(p: Params, name: &str, rule: &str) {
        match p.validate() {
            Err(Error::InvalidParameter {
                name: n, rule: r, ..
            }) => {
                assert_eq!(n, name);
                assert_eq!(r, rule);
            }
            other => panic!("expected {name} to be rejected, got {other:?}"),
        }
    }

    #[test]
    fn every_rule_names_its_parameter() {
        let d = Params::default();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            rejects(Params { gm: bad, ..d }, "gm", "must be a finite number");
            rejects(Params { m1: bad, ..d }, "m1", "must be a finite number");
            rejects(Params { m2: bad, ..d }, "m2", "must be a finite number");
            rejects(Params { k: bad, ..d }, "k", "must be a finite number");
            rejects(Params { l: bad, ..d }, "l", "must be a finite number");
            rejects(Params { mu: bad, ..d }, "mu", "must be a finite number");
            rejects(
                Params {
                    planet_radius: bad,
                    ..d
                },
                "planet_radius",
                "must be a finite number",
            );
        }
        for bad in [0.0, -1.0] {
            rejects(Params { gm: bad, ..d }, "gm", "must be positive");
            rejects(Params { m1: bad, ..d }, "m1", "must be positive");
            rejects(Params { m2: bad, ..d }, "m2", "must be positive");
        }
        rejects(Params { k: -1e-9, ..d }, "k", "must not be negative");
        rejects(Params { l: -1.0, ..d }, "l", "must not be negative");
        rejects(Params { mu: -0.1, ..d }, "mu", "must not be negative");
        rejects(
            Params {
                planet_radius: -1.0,
                ..d
            },
            "planet_radius",
            "must not be negative",
        );
        // Zero is allowed where the rule is "not negative".
        Params {
            k: 0.0,
            l: 0.0,
            mu: 0.0,
            planet_radius: 0.0,
            ..d
        }
        .validate()
        .unwrap();
    }
}
