//! Shared pieces of springsat's benchmarks: the benchmark problem of `BENCHMARKS.md` and an
//! adapter that lets the `ode_solvers` crate integrate the same equations.

use nalgebra::Vector3;
use springsat::model::{Inertial, RelativeState};
use springsat::ode::OdeSystem;
use springsat::{Params, radial};

/// Radius of `A1` at the radial equilibrium the benchmark starts from, m.
pub const R1: f64 = 7_000_002.0;

/// The kick added to `v2` at the start, m/s.
pub const KICK: [f64; 3] = [0.001, 0.001, 0.0005];

/// One of the three variants of the benchmark problem.
#[derive(Debug, Clone, Copy)]
pub struct Variant {
    /// Short name: `A` (k = 0.001, mu = 0), `B` (k = 0.001, mu = 0.01), `C` (k = 0.07, mu = 0).
    pub name: &'static str,
    /// Spring stiffness, kg/s^2.
    pub k: f64,
    /// Friction coefficient, kg/s.
    pub mu: f64,
}

/// The three variants.
pub const VARIANTS: [Variant; 3] = [
    Variant {
        name: "A",
        k: 0.001,
        mu: 0.0,
    },
    Variant {
        name: "B",
        k: 0.001,
        mu: 0.01,
    },
    Variant {
        name: "C",
        k: 0.07,
        mu: 0.0,
    },
];

/// The benchmark problem: parameters, the start (relative form, the separation's digits
/// kept), and the span of 10 orbital periods (s).
#[derive(Debug, Clone, Copy)]
pub struct Problem {
    /// GM = 3.986005e14, m1 = m2 = 10, l = 2, the variant's k and mu.
    pub params: Params,
    /// The radial equilibrium with `r1 = 7000002` m, `v2` kicked by [`KICK`].
    pub start: RelativeState,
    /// Ten orbital periods `2 pi / w`, s.
    pub span: f64,
}

impl Problem {
    /// The problem for one variant.
    pub fn new(variant: Variant) -> Self {
        let params = Params {
            k: variant.k,
            mu: variant.mu,
            ..Params::default()
        };
        let eq = radial(&params, R1).expect("the benchmark's radial equilibrium exists");
        let mut start = eq.relative_state();
        let kick = Vector3::from(KICK);
        // v2 += kick: the centre of mass takes m2/M of it, the separation's rate loses it all.
        start.com_velocity += params.m2 / params.total_mass() * kick;
        start.separation_velocity -= kick;
        Self {
            params,
            start,
            span: 10.0 * 2.0 * std::f64::consts::PI / eq.omega(),
        }
    }

    /// The start as `[r1, r2, v1, v2]`, inertial frame.
    pub fn inertial_start(&self) -> [f64; 12] {
        self.start.to_state(&self.params).to_flat()
    }
}

/// The inertial equations (eq. 4) as an `ode_solvers` system, through springsat's own
/// right-hand side, so that the two crates' integrators are compared on identical work.
pub struct ForOdeSolvers(pub Inertial);

impl ode_solvers::System<f64, ode_solvers::SVector<f64, 12>> for ForOdeSolvers {
    fn system(
        &self,
        t: f64,
        y: &ode_solvers::SVector<f64, 12>,
        dy: &mut ode_solvers::SVector<f64, 12>,
    ) {
        let state: [f64; 12] = std::array::from_fn(|i| y[i]);
        let mut derivative = [0.0; 12];
        self.0.rhs(t, &state, &mut derivative);
        for (d, v) in dy.iter_mut().zip(derivative) {
            *d = v;
        }
    }
}
