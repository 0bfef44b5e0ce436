//! The runs of an ensemble integrated in lanes ([`super::EnsembleOptions::lanes`]): a group of
//! runs, those that lanes can integrate (RKN12 or DOP853, the relative formulation) in `L`
//! lanes per
//! method and formulation that take the next run as each ends, the others one by one; every
//! run the same bits as alone.

use super::extremes::ExtremesObserver;
use super::{Control, Slot, one_run};
use crate::model::{LanedModel, Model};
use crate::ode::driver::lanes::{LaneJob, drive_lanes};
use crate::ode::driver::{Hook, progress_hook};
use crate::ode::events::{NoObserver, StepObserver, StepView};
use crate::ode::{Dop853Stages, Problem, Rkn12Stages, Solution};
use crate::simd::SimdPath;
use crate::simulate::{
    AnyLaneRun, LaneRun, Mapped, Method, RunObserver, SimulationOptions, lane_run, lane_trajectory,
    mapped_observer,
};

/// The observer of a run in a lane: nobody, or its extremes.
enum LaneObserver<'o, M> {
    Nobody(NoObserver),
    Extremes(Mapped<'o, M>),
}

impl<M: Model> StepObserver<12> for LaneObserver<'_, M> {
    fn needs_interpolant(&self) -> bool {
        match self {
            LaneObserver::Nobody(o) => StepObserver::<12>::needs_interpolant(o),
            LaneObserver::Extremes(o) => o.needs_interpolant(),
        }
    }

    fn step(&mut self, t_new: f64, y_new: &[f64; 12], interpolant: Option<&StepView<'_, 12>>) {
        match self {
            LaneObserver::Nobody(o) => o.step(t_new, y_new, interpolant),
            LaneObserver::Extremes(o) => o.step(t_new, y_new, interpolant),
        }
    }
}

/// Runs every slot of `slots`, `L` at a time in lanes on the instruction set `path` where
/// lanes can integrate them, the others alone; `finished` is told of each run's end.
pub(super) fn run_group<const L: usize>(
    slots: Vec<Slot<'_>>,
    t_span: (f64, f64),
    options: &SimulationOptions,
    control: &Control,
    path: SimdPath,
    finished: &(dyn Fn() + Sync),
) {
    let mut relative = Vec::new();
    for slot in slots {
        let run = slot.run;
        let formulation = run.formulation.unwrap_or(options.formulation);
        match lane_run(&run.params, &run.initial, t_span, options, formulation) {
            Ok(Some(AnyLaneRun::Relative(lane))) => relative.push((slot, lane)),
            Ok(None) => {
                one_run(slot, t_span, options, control);
                finished();
            }
            Err(error) => {
                slot.refuse(error);
                control
                    .done
                    .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                finished();
            }
        }
    }
    run_laned::<L, _>(relative, t_span, options, control, path, finished);
}

/// Runs the lane runs `entries` of the formulation `M` in lanes, those of each method in
/// their own.
fn run_laned<const L: usize, M: LanedModel>(
    entries: Vec<(Slot<'_>, LaneRun<M>)>,
    t_span: (f64, f64),
    options: &SimulationOptions,
    control: &Control,
    path: SimdPath,
    finished: &(dyn Fn() + Sync),
) {
    if entries.is_empty() {
        return;
    }
    let (lane_slots, runs): (Vec<_>, Vec<_>) = entries.into_iter().unzip();
    let mut lane_slots: Vec<Option<Slot<'_>>> = lane_slots.into_iter().map(Some).collect();
    let mut trajectories: Vec<Option<crate::error::Result<crate::Trajectory>>> =
        (0..runs.len()).map(|_| None).collect();
    let mut observers: Vec<Option<ExtremesObserver>> = lane_slots
        .iter()
        .map(|slot| {
            let slot = slot.as_ref().expect("every lane slot is filled");
            slot.extremes
                .is_some()
                .then(|| ExtremesObserver::new(slot.run.params))
        })
        .collect();
    {
        let mut mapped: Vec<LaneObserver<'_, M>> = runs
            .iter()
            .zip(observers.iter_mut())
            .map(|(run, observer)| match observer {
                Some(observer) => LaneObserver::Extremes(mapped_observer(
                    &run.model,
                    t_span.0,
                    &run.y0,
                    observer as &mut dyn RunObserver,
                )),
                None => LaneObserver::Nobody(NoObserver),
            })
            .collect();
        let mut jobs: [Vec<LaneJob<'_, M, LaneObserver<'_, M>, 12>>; 2] = [Vec::new(), Vec::new()];
        for (id, (run, observer)) in runs.iter().zip(mapped.iter_mut()).enumerate() {
            let job = LaneJob {
                id,
                problem: Problem {
                    system: &run.model,
                    t_span,
                    y0: run.y0,
                    output: &run.output,
                    events: &run.events,
                },
                options: &run.adaptive,
                observer,
            };
            jobs[usize::from(run.method == Method::Dop853)].push(job);
        }
        let mut hook = progress_hook(control);
        let hook: &mut Hook<'_> = &mut hook;
        let mut done = |id: usize, solution: crate::error::Result<Solution<12>>| {
            trajectories[id] =
                Some(solution.and_then(|solution| lane_trajectory(&runs[id], solution, options)));
            control
                .done
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            finished();
        };
        let [rkn12, dop853] = jobs;
        if let Some(first) = rkn12.first() {
            let mut system: M::Lanes<L> = first.problem.system.lanes();
            drive_lanes::<12, L, Rkn12Stages<12>, _, _>(
                &mut system,
                rkn12.into_iter(),
                hook,
                path,
                &mut done,
            );
        }
        if let Some(first) = dop853.first() {
            let mut system: M::Lanes<L> = first.problem.system.lanes();
            drive_lanes::<12, L, Dop853Stages<12>, _, _>(
                &mut system,
                dop853.into_iter(),
                hook,
                path,
                &mut done,
            );
        }
    }
    for ((slot, trajectory), observer) in lane_slots.iter_mut().zip(trajectories).zip(observers) {
        let slot = slot.take().expect("every lane slot is filled once");
        let trajectory = trajectory.expect("every lane run ends");
        slot.write(trajectory, observer.and_then(|o| o.extremes()));
    }
}
