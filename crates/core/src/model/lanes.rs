//! Every formulation in `L` lanes at once (each lane its own parameters, and its own
//! reference or frame rate): the formulation's right-hand side written over any scalar,
//! instantiated for [`Lanes`], so each lane's derivative is the bits of the run alone.

use super::deviation::{DeviationTerms, ReferenceAt, deviation_rhs};
use super::relative::relative_rhs;
use super::{Deviation, Model, Reference, Relative};
use crate::ode::driver::lanes::LaneSystem;
use crate::physics::{AddedForces, Lanes, Real, Satellite, Vec3};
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

/// [`Deviation`] in lanes, each lane its own reference, turned to the lane's own time by the
/// scalar [`Reference::state_at`].
pub(crate) struct DeviationLanes<const L: usize> {
    terms: DeviationTerms<Lanes<L>>,
    forces: AddedForces,
    references: [Reference; L],
}

impl LanedModel for Deviation {
    type Lanes<const L: usize> = DeviationLanes<L>;

    fn lanes<const L: usize>(&self) -> DeviationLanes<L> {
        DeviationLanes {
            terms: self.terms(Lanes::constant),
            forces: self.forces().clone(),
            references: [*self.reference(); L],
        }
    }
}

impl<const L: usize> LaneSystem<12, L> for DeviationLanes<L> {
    type Scalar = Deviation;

    fn set_lane(&mut self, lane: usize, system: &Deviation) {
        let terms = system.terms(|x| x);
        let to = &mut self.terms;
        to.satellite.set_lane(lane, &terms.satellite);
        to.com_gravity.0[lane] = terms.com_gravity;
        to.centripetal_excess.0[lane] = terms.centripetal_excess;
        to.omega.0[lane] = terms.omega;
        to.extension.0[lane] = terms.extension;
        self.references[lane] = *system.reference();
        self.forces = system.forces().clone();
    }

    #[inline(always)]
    fn rhs_lanes(&self, t: &[f64; L], y: &[[f64; L]; 12], dydt: &mut [[f64; L]; 12]) {
        let zero = Vec3([Lanes([0.0; L]); 3]);
        let mut reference = ReferenceAt {
            com: zero,
            com_velocity: zero,
            separation: zero,
            separation_velocity: zero,
        };
        for (lane, (r, &t)) in self.references.iter().zip(t).enumerate() {
            let at = ReferenceAt::of(r, t);
            for i in 0..3 {
                reference.com.0[i].0[lane] = at.com.0[i];
                reference.com_velocity.0[i].0[lane] = at.com_velocity.0[i];
                reference.separation.0[i].0[lane] = at.separation.0[i];
                reference.separation_velocity.0[i].0[lane] = at.separation_velocity.0[i];
            }
        }
        let (y, dydt) = (as_lanes(y), as_lanes_mut(dydt));
        deviation_rhs(&self.terms, &self.forces, Lanes(*t), &reference, y, dydt);
    }
}
