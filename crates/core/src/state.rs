//! The state of the two mass points and its flat layout.

use nalgebra::{SMatrix, Vector3};

use crate::error::{Error, Result};
use crate::params::Params;

/// Number of components of a state in the flat layout.
pub const DIM: usize = 12;

/// A flat state `[r1, r2, v1, v2]` (m, m, m/s, m/s): the layout used by the integrators and
/// by Python arrays of shape `(12,)` and `(n, 12)`.
pub type FlatState = [f64; DIM];

/// A `DIM x DIM` matrix over the flat state: a Jacobian `d f / d y`, or a state transition
/// matrix.
pub type Matrix12 = SMatrix<f64, DIM, DIM>;

/// Positions (m) and velocities (m/s) of both points in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// Position of `A1`, m.
    pub r1: Vector3<f64>,
    /// Position of `A2`, m.
    pub r2: Vector3<f64>,
    /// Velocity of `A1`, m/s.
    pub v1: Vector3<f64>,
    /// Velocity of `A2`, m/s.
    pub v2: Vector3<f64>,
}

/// The three components starting at `offset` of a flat array.
#[inline(always)]
pub(crate) fn vec3_at(y: &[f64], offset: usize) -> Vector3<f64> {
    Vector3::new(y[offset], y[offset + 1], y[offset + 2])
}

/// Writes `v` into the three components starting at `offset`.
#[inline(always)]
pub(crate) fn put_vec3(y: &mut [f64], offset: usize, v: &Vector3<f64>) {
    y[offset] = v.x;
    y[offset + 1] = v.y;
    y[offset + 2] = v.z;
}

impl State {
    /// The state stored in the flat layout `[r1, r2, v1, v2]`.
    pub fn from_flat(y: &FlatState) -> Self {
        Self {
            r1: vec3_at(y, 0),
            r2: vec3_at(y, 3),
            v1: vec3_at(y, 6),
            v2: vec3_at(y, 9),
        }
    }

    /// This state in the flat layout `[r1, r2, v1, v2]`.
    pub fn to_flat(&self) -> FlatState {
        let mut y = [0.0; DIM];
        put_vec3(&mut y, 0, &self.r1);
        put_vec3(&mut y, 3, &self.r2);
        put_vec3(&mut y, 6, &self.v1);
        put_vec3(&mut y, 9, &self.v2);
        y
    }

    /// Separation vector `d = r1 - r2`, m.
    pub fn separation_vector(&self) -> Vector3<f64> {
        self.r1 - self.r2
    }

    /// Relative velocity `d' = v1 - v2`, m/s.
    pub fn relative_velocity(&self) -> Vector3<f64> {
        self.v1 - self.v2
    }

    /// Checks that the state can start a motion of the model with `params`: every component
    /// finite, the points apart (`|r1 - r2| > 0`, where the spring's direction is defined),
    /// and both points above the planet's surface (`|ri| > planet_radius`).
    pub fn validate(&self, params: &Params) -> Result<()> {
        let parts = [
            ("r1", &self.r1),
            ("r2", &self.r2),
            ("v1", &self.v1),
            ("v2", &self.v2),
        ];
        for (name, v) in parts {
            if let Some(i) = v.iter().position(|c| !c.is_finite()) {
                return Err(Error::InvalidState {
                    name: name.to_string(),
                    rule: format!("component {i} is {:?}, must be a finite number", v[i]),
                });
            }
        }
        if self.separation_vector() == Vector3::zeros() {
            return Err(Error::InvalidState {
                name: "separation".to_string(),
                rule: "r1 and r2 coincide; the spring's direction is undefined at zero separation"
                    .to_string(),
            });
        }
        for (name, r) in [("r1", &self.r1), ("r2", &self.r2)] {
            let radius = r.norm();
            // Written so that a radius or a planet that is not a number is refused too.
            if radius.partial_cmp(&params.planet_radius) != Some(std::cmp::Ordering::Greater) {
                return Err(Error::InvalidState {
                    name: name.to_string(),
                    rule: format!(
                        "|{name}| = {radius:?} m is not above the planet's surface (radius {:?} m)",
                        params.planet_radius
                    ),
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> State {
        State {
            r1: Vector3::new(7.0e6, 1.0, 2.0),
            r2: Vector3::new(7.0e6 - 2.0, 0.0, 0.0),
            v1: Vector3::new(0.1, 7546.0, 0.3),
            v2: Vector3::new(0.0, 7545.0, 0.0),
        }
    }

    #[test]
    fn flat_layout_round_trips_in_order() {
        let s = sample();
        let y = s.to_flat();
        assert_eq!(&y[0..3], s.r1.as_slice());
        assert_eq!(&y[3..6], s.r2.as_slice());
        assert_eq!(&y[6..9], s.v1.as_slice());
        assert_eq!(&y[9..12], s.v2.as_slice());
        assert_eq!(State::from_flat(&y), s);
    }

    fn rejected(s: State, name: &str, words: &str) {
        match s.validate(&Params::default()) {
            Err(Error::InvalidState { name: n, rule }) => {
                assert_eq!(n, name);
                assert!(rule.contains(words), "{rule}");
            }
            other => panic!("expected {name} to be rejected, got {other:?}"),
        }
    }

    #[test]
    fn validation_names_the_broken_rule() {
        sample().validate(&Params::default()).unwrap();
        let mut s = sample();
        s.v2.y = f64::NAN;
        rejected(s, "v2", "finite");
        let mut s = sample();
        s.r1.z = f64::INFINITY;
        rejected(s, "r1", "finite");
        let mut s = sample();
        s.r2 = s.r1;
        rejected(s, "separation", "coincide");
        let mut s = sample();
        s.r2 = Vector3::new(6.0e6, 0.0, 0.0);
        rejected(s, "r2", "planet");
        let mut s = sample();
        s.r1 = Vector3::new(0.0, 6_371_000.0, 0.0);
        rejected(s, "r1", "planet");
    }
}
