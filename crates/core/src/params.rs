//! Physical parameters of the planet and the satellite.

use crate::error::{Error, Result};

/// The physical parameters (SI units).
///
/// [`Params::default`] is the paper's Earth example: `GM = 3.986005e14 m^3/s^2`,
/// `m1 = m2 = 10 kg`, `k = 0.001 kg/s^2`, `l = 2 m`, `mu = 0`, planet radius 6 371 000 m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Gravitational parameter of the planet `GM`, m^3/s^2 (positive).
    pub gm: f64,
    /// Mass of point `A1`, kg (positive).
    pub m1: f64,
    /// Mass of point `A2`, kg (positive).
    pub m2: f64,
    /// Spring stiffness `k`, kg/s^2 (N/m, non-negative).
    pub k: f64,
    /// Natural length of the spring `l`, m (non-negative).
    pub l: f64,
    /// Viscous friction coefficient `mu` along the line `A1A2`, kg/s (non-negative).
    pub mu: f64,
    /// Radius of the planet, m (non-negative); a point below it has hit the planet.
    pub planet_radius: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            gm: 3.986005e14,
            m1: 10.0,
            m2: 10.0,
            k: 0.001,
            l: 2.0,
            mu: 0.0,
            planet_radius: 6_371_000.0,
        }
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

    /// Checks every rule: all values finite; `gm`, `m1`, `m2` positive; `k`, `l`, `mu`,
    /// `planet_radius` non-negative; and the derived quantities that the models divide by
    /// finite and positive: the total mass `m1 + m2`, the reduced mass and the inverses
    /// `1/m1`, `1/m2`, `1/m_red` (masses near `1e308` or near the smallest subnormal break
    /// these). The error names the first parameter that breaks one.
    pub fn validate(&self) -> Result<()> {
        let fields: [(&'static str, f64, bool); 7] = [
            ("gm", self.gm, true),
            ("m1", self.m1, true),
            ("m2", self.m2, true),
            ("k", self.k, false),
            ("l", self.l, false),
            ("mu", self.mu, false),
            ("planet_radius", self.planet_radius, false),
        ];
        for (name, value, strictly_positive) in fields {
            if !value.is_finite() {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    rule: "must be a finite number",
                });
            }
            if strictly_positive && value <= 0.0 {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    rule: "must be positive",
                });
            }
            if !strictly_positive && value < 0.0 {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    rule: "must not be negative",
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
