//! The relative formulation in `L` lanes at once (each lane its own parameters): its
//! right-hand side written over any scalar, instantiated for [`Lanes`], so each lane's
//! derivative is the bits of the run alone. The other formulations' runs go alone: each laned
//! formulation adds its integrators' lane code for both lane counts and three instruction
//! sets to the compilation.

use super::relative::relative_rhs;
use super::{Model, Relative};
use crate::ode::driver::lanes::LaneSystem;
use crate::physics::{AddedForces, Lanes, Real, Satellite};
use crate::simd::{as_lanes, as_lanes_mut};

/// A formulation whose right-hand side runs in lanes: its lane system for `L` lanes.
pub(crate) trait LanedModel: Model + Sized {
    /// The lane system.
    type Lanes<const L: usize>: LaneSystem<12, L, Scalar = Self>;

    /// The lane system with every lane this system.
    fn lanes<const L: usize>(&self) -> Self::Lanes<L>;
}

/// [`Relative`] in lanes.
pub(crate) struct RelativeLanes<const L: usize> {
    satellite: Satellite<Lanes<L>>,
    forces: AddedForces,
}

impl LanedModel for Relative {
    type Lanes<const L: usize> = RelativeLanes<L>;

    fn lanes<const L: usize>(&self) -> RelativeLanes<L> {
        RelativeLanes {
            satellite: self.satellite().map(Lanes::constant),
            forces: self.forces().clone(),
        }
    }
}

impl<const L: usize> LaneSystem<12, L> for RelativeLanes<L> {
    type Scalar = Relative;

    fn set_lane(&mut self, lane: usize, system: &Relative) {
        self.satellite.set_lane(lane, system.satellite());
        self.forces = system.forces().clone();
    }

    #[inline(always)]
    fn rhs_lanes(&self, t: &[f64; L], y: &[[f64; L]; 12], dydt: &mut [[f64; L]; 12]) {
        relative_rhs(
            &self.satellite,
            &self.forces,
            Lanes(*t),
            as_lanes(y),
            as_lanes_mut(dydt),
        );
    }
}
