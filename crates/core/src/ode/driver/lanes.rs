//! Lanes: `L` runs of one method integrated in lock-step, each attempt of every lane computed
//! together (structure of arrays: component `i` of lane `l` at `[i][l]`), so that one
//! instruction serves `L` runs. Each lane keeps its own step, step control, recording,
//! events and statistics, exactly as [`super::drive`] would for the run alone: a lane's
//! attempt computes the scalar attempt's operations in the same order, so each run's results
//! are the same bits as alone. A lane whose run ends takes the next run.

use super::{
    Begun, Counted, Hook, Judged, Problem, Progression, Step, Stepper, begin_adaptive, finish,
};
use crate::error::Result;
use crate::ode::events::StepObserver;
use crate::ode::settings::validate_start;
use crate::ode::solution::StepInterpolant;
use crate::ode::{AdaptiveOptions, OdeSystem, Solution};
use crate::simd::SimdPath;
use std::cell::Cell;

/// `L` instances of one system (each lane its own parameters), evaluated together.
pub(crate) trait LaneSystem<const N: usize, const L: usize> {
    /// The system of one lane.
    type Scalar: OdeSystem<N> + ?Sized;

    /// Makes lane `lane` the system `system`.
    fn set_lane(&mut self, lane: usize, system: &Self::Scalar);

    /// `dydt[i][l] = f_l(t[l], y[.][l])_i` for every lane `l`: the same operations, in the
    /// same order, as [`OdeSystem::rhs`] of each lane's system.
    fn rhs_lanes(&self, t: &[f64; L], y: &[[f64; L]; N], dydt: &mut [[f64; L]; N]);
}

/// A [`Stepper`] whose attempt can run in lanes.
pub(crate) trait LaneStepper<const N: usize>: Stepper<N> + Sized {
    /// The evaluations of the system in one attempt (what [`Stepper::attempt`] makes).
    const EVALUATIONS_PER_ATTEMPT: usize;

    /// The evaluations of the system that [`Stepper::interpolant`] makes, which
    /// [`LaneStepper::prepare_interpolants`] makes instead.
    const INTERPOLANT_EVALUATIONS: usize;

    /// What the lanes' attempts work in, kept between them.
    type Scratch<const L: usize>;

    /// A stepper before its start.
    fn fresh() -> Self;

    /// The lanes' work space.
    fn scratch<const L: usize>() -> Box<Self::Scratch<L>>;

    /// [`Stepper::attempt`] of every lane `l` (stepper `steppers[l]`, step `steps[l]`, state
    /// `y[l]`), the same bits as each lane's own attempt, its work compiled for `path`; a lane
    /// without a run computes anything, and is ignored.
    fn attempt_lanes<const L: usize, LS: LaneSystem<N, L>>(
        path: SimdPath,
        scratch: &mut Self::Scratch<L>,
        steppers: &mut [Self; L],
        system: &LS,
        steps: &[Step; L],
        y: &[[f64; N]; L],
        y_new: &mut [[f64; N]; L],
    ) -> [Option<f64>; L];

    /// Makes the next [`Stepper::interpolant`] of every lane `l` with `wanted[l]` (after its
    /// accepted attempt, before `accept`) use evaluations computed here for all those lanes
    /// at once, the same bits as it would compute alone.
    #[allow(clippy::too_many_arguments)] // the lanes' parts of the step
    fn prepare_interpolants<const L: usize, LS: LaneSystem<N, L>>(
        path: SimdPath,
        scratch: &mut Self::Scratch<L>,
        steppers: &mut [Self; L],
        system: &LS,
        steps: &[Step; L],
        y: &[[f64; N]; L],
        y_new: &[[f64; N]; L],
        wanted: &[bool; L],
    );
}

/// One run for the lanes: its problem, its adaptive settings, and its observer.
pub(crate) struct LaneJob<'a, S: ?Sized, O: ?Sized, const N: usize> {
    /// The run's index, given back with its solution.
    pub(crate) id: usize,
    pub(crate) problem: Problem<'a, S, N>,
    pub(crate) options: &'a AdaptiveOptions<N>,
    pub(crate) observer: &'a mut O,
}

/// A lane's run in progress.
struct Lane<'a, const N: usize, S: ?Sized, O: ?Sized + StepObserver<N>> {
    id: usize,
    t_span: (f64, f64),
    system: Counted<'a, S>,
    sizes: super::Adaptive,
    recorder: crate::ode::events::Recorder<'a, N, O>,
    progression: Progression<N>,
}

/// Integrates every job of `jobs` in `L` lanes with the stepper `P`, its lanes' work
/// compiled for `path`, each job as [`super::drive`] would alone, telling `hook` each lane's
/// progress (one hook for all), and gives each job's solution, or the error that refused it,
/// to `done` with its id.
pub(crate) fn drive_lanes<'a, const N: usize, const L: usize, P, LS, O>(
    system: &mut LS,
    jobs: impl Iterator<Item = LaneJob<'a, LS::Scalar, O, N>>,
    hook: &mut Hook<'_>,
    path: SimdPath,
    mut done: impl FnMut(usize, Result<Solution<N>>),
) where
    P: LaneStepper<N>,
    LS: LaneSystem<N, L>,
    LS::Scalar: 'a,
    O: StepObserver<N> + ?Sized + 'a,
{
    let mut jobs = jobs;
    let mut lanes: [Option<Lane<'a, N, LS::Scalar, O>>; L] = std::array::from_fn(|_| None);
    let mut steppers: [P; L] = std::array::from_fn(|_| P::fresh());
    let idle = Step {
        t: 0.0,
        h: 0.0,
        t_new: 0.0,
        last: false,
        index: 0,
    };
    let mut scratch = P::scratch::<L>();
    let mut steps = [idle; L];
    let mut y = [[0.0; N]; L];
    let mut y_new = [[0.0; N]; L];
    let mut exhausted = false;
    loop {
        for (l, lane) in lanes.iter_mut().enumerate() {
            while lane.is_none() && !exhausted {
                let Some(job) = jobs.next() else {
                    exhausted = true;
                    break;
                };
                let id = job.id;
                steppers[l] = P::fresh();
                match begin_lane(&mut steppers[l], job) {
                    Ok(Ok(running)) => {
                        system.set_lane(l, running.system.system);
                        *lane = Some(running);
                    }
                    Ok(Err(solution)) => done(id, Ok(solution)),
                    Err(error) => done(id, Err(error)),
                }
            }
        }
        let mut attempting = [false; L];
        for (l, slot) in lanes.iter_mut().enumerate() {
            let Some(lane) = slot else { continue };
            match lane
                .progression
                .propose(&mut lane.sizes, &lane.recorder, hook)
            {
                Ok(step) => {
                    steps[l] = step;
                    y[l] = lane.progression.y;
                    attempting[l] = true;
                }
                Err(status) => {
                    let lane = slot.take().expect("the lane is running");
                    end_lane(lane, (status, steppers[l].stiff_at()), hook, &mut done);
                }
            }
        }
        if !attempting.contains(&true) {
            if exhausted && lanes.iter().all(Option::is_none) {
                break;
            }
            continue;
        }
        let errors = P::attempt_lanes(
            path,
            &mut scratch,
            &mut steppers,
            system,
            &steps,
            &y,
            &mut y_new,
        );
        let mut judged: [Option<Judged>; L] = std::array::from_fn(|_| None);
        let mut interpolants = [false; L];
        for (l, slot) in lanes.iter_mut().enumerate() {
            if !attempting[l] {
                continue;
            }
            let Some(lane) = slot else { continue };
            let evaluations = &lane.system.evaluations;
            evaluations.set(evaluations.get() + P::EVALUATIONS_PER_ATTEMPT);
            let verdict = lane.progression.judge(
                &steppers[l],
                &lane.system,
                &mut lane.sizes,
                &mut lane.recorder,
                steps[l],
                errors[l],
                &y_new[l],
            );
            if let Judged::Accepted { interpolant: true } = verdict {
                interpolants[l] = true;
                evaluations.set(evaluations.get() + P::INTERPOLANT_EVALUATIONS);
            }
            judged[l] = Some(verdict);
        }
        if interpolants.contains(&true) {
            P::prepare_interpolants(
                path,
                &mut scratch,
                &mut steppers,
                system,
                &steps,
                &y,
                &y_new,
                &interpolants,
            );
        }
        for (l, slot) in lanes.iter_mut().enumerate() {
            let ended = match judged[l].take() {
                None | Some(Judged::Rejected) => None,
                Some(Judged::Ended(status)) => Some(status),
                Some(Judged::Accepted { interpolant }) => {
                    let lane = slot.as_mut().expect("the lane is running");
                    lane.progression.record(
                        &mut steppers[l],
                        &lane.system,
                        &mut lane.sizes,
                        &mut lane.recorder,
                        steps[l],
                        errors[l],
                        &y_new[l],
                        interpolant,
                    )
                }
            };
            if let Some(status) = ended {
                let lane = slot.take().expect("the lane is running");
                end_lane(lane, (status, steppers[l].stiff_at()), hook, &mut done);
            }
        }
    }
}

/// The start of a job in a lane: its run in progress, or its solution if it ended at the
/// start.
#[allow(clippy::type_complexity)] // a run, or its early end, or its refusal
fn begin_lane<'a, const N: usize, P, S, O>(
    stepper: &mut P,
    job: LaneJob<'a, S, O, N>,
) -> Result<std::result::Result<Lane<'a, N, S, O>, Solution<N>>>
where
    P: Stepper<N>,
    S: OdeSystem<N> + ?Sized,
    O: StepObserver<N> + ?Sized,
{
    let LaneJob {
        id,
        problem,
        options,
        observer,
    } = job;
    let Problem {
        system,
        t_span,
        y0,
        output,
        events,
    } = problem;
    validate_start(system, t_span, &y0, output)?;
    let system = Counted {
        system,
        evaluations: Cell::new(0),
    };
    let (t0, t_end) = t_span;
    Ok(
        match begin_adaptive(
            stepper, options, &system, t_span, &y0, output, events, observer,
        )? {
            Begun::Ended(solution) => Err(solution),
            Begun::Running(sizes, recorder) => Ok(Lane {
                id,
                t_span,
                system,
                sizes,
                recorder,
                progression: Progression::new((t0, y0, (t_end - t0).abs()), options.max_steps),
            }),
        },
    )
}

/// The end of a lane's run with `status`, stiff from `stiff_at` if so: its solution, given to
/// `done`.
fn end_lane<const N: usize, S: ?Sized, O: StepObserver<N> + ?Sized>(
    lane: Lane<'_, N, S, O>,
    (status, stiff_at): (crate::ode::Status, Option<f64>),
    hook: &mut Hook<'_>,
    done: &mut impl FnMut(usize, Result<Solution<N>>),
) {
    let Lane {
        id,
        t_span,
        system,
        recorder,
        progression,
        ..
    } = lane;
    let ended = (status, progression.stats, stiff_at);
    let solution = finish(recorder, ended, &system, hook, t_span);
    done(id, Ok(solution));
}

/// Makes `interpolant` lane `l`'s of `coefficients` (power `p` of component `i` of lane `l` at
/// `[p][i][l]`) over `step`: what [`LaneStepper::prepare_interpolants`] leaves each wanted
/// lane's stepper.
pub(crate) fn take_lane_interpolant<const N: usize, const K: usize, const L: usize>(
    interpolant: &mut StepInterpolant<N, K>,
    coefficients: &[[[f64; L]; N]; K],
    l: usize,
    step: &Step,
) {
    for (row, lanes) in interpolant.coefficients.iter_mut().zip(coefficients) {
        for (value, lane) in row.iter_mut().zip(lanes) {
            *value = lane[l];
        }
    }
    interpolant.t = step.t;
    interpolant.h = step.h;
}
