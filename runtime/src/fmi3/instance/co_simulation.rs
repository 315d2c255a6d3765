//! `fmi3DoStep` (FMI 3.0.2, 4.2.1): check the step, integrate with an
//! intermediate update after each internal step when the importer gave the
//! callback, settle what the importer is told.
//!
//! Choices:
//!
//! - With an intermediate-update callback every internal step ends within
//!   the communication step (the integrator lands on its end, as after an
//!   input change), so that each accepted internal step is reported once,
//!   at its end, with `intermediateStepFinished = fmi3True`; the outputs
//!   read there are the integrator's solution. Rejected trials are not
//!   reported. Inputs are never requested (`intermediateVariableSetRequested
//!   = fmi3False`): no input is declared `intermediateUpdate`.
//! - An early return the callback asks for happens at that internal step's
//!   end, or at `earlyReturnTime` when it lies within the step just taken
//!   (read off the continuous extension).
//! - The model's bound is an event, see [`settle`].
//! - A step the integrator cannot finish returns `fmi3Discard` with the FMU
//!   as it was before the call (so a smaller step may be tried).

use crate::boundary::Handle;
use crate::fmi3::c_types::*;
use crate::fmi3::states::MachineState;
use crate::fmi3::{Fmi3, Instance};
use crate::model::FmuModel;
use crate::simulation::stepping::{Progress, StepEnd, StepPlan};
use crate::solver::Solver;
use crate::status::{CallResult, Refusal, Status};

/// `fmi3DoStep`'s output arguments.
pub struct StepReport<'a> {
    /// `eventHandlingNeeded`.
    pub event_handling_needed: &'a mut fmi3Boolean,
    /// `terminateSimulation`.
    pub terminate_simulation: &'a mut fmi3Boolean,
    /// `earlyReturn`.
    pub early_return: &'a mut fmi3Boolean,
    /// s
    pub last_successful_time: &'a mut f64,
}

/// What a failed step restores: the FMU as it was before the call.
struct Before<M: FmuModel> {
    model: M,
    solver: Solver<M::State>,
    time: f64,
    last_successful_time: f64,
    inputs_changed: bool,
    terminated: bool,
}

impl<M: FmuModel> Before<M> {
    fn of(i: &Instance<M>) -> Self {
        let s = &i.sim;
        Self {
            model: s.model.clone(),
            solver: s.solver,
            time: s.time,
            last_successful_time: s.last_successful_time,
            inputs_changed: s.inputs_changed,
            terminated: s.terminated,
        }
    }

    fn restore(self, i: &mut Instance<M>) {
        let s = &mut i.sim;
        (s.model, s.solver, s.time) = (self.model, self.solver, self.time);
        s.last_successful_time = self.last_successful_time;
        s.inputs_changed = self.inputs_changed;
        s.terminated = self.terminated;
    }
}

/// `fmi3DoStep` through a handle, so that no borrow of the instance is live
/// while the importer's intermediate-update callback runs (it may call
/// `fmi3GetFloat64` on this instance).
///
/// # Safety
/// As for [`Handle::instance`].
pub unsafe fn do_step<M: FmuModel>(
    h: &Handle<M, Fmi3>,
    t: f64,
    dt: f64,
    report: StepReport,
) -> CallResult {
    // SAFETY: the caller's contract; this borrow ends before any callback.
    let i = unsafe { h.instance() };
    *report.event_handling_needed = fmi3False;
    *report.terminate_simulation = fmi3False;
    *report.early_return = fmi3False;
    *report.last_successful_time = i.sim.time;
    let t_end = i.sim.check_step(t, dt)?;
    let before = Before::of(i);
    let reporting = i.importer.intermediate_update.is_some();
    if reporting {
        // Every internal step must end within this step: land on its end.
        i.sim.inputs_changed = true;
    }
    let end = match i.sim.begin_step(t_end) {
        Err(end) => end,
        Ok(mut plan) => {
            let progress = if reporting {
                // SAFETY: as above; no borrow of the instance is live here.
                match unsafe { with_updates(h, &mut plan) } {
                    Ok(progress) => progress,
                    Err(refusal) => {
                        // SAFETY: as above.
                        before.restore(unsafe { h.instance() });
                        return Err(refusal);
                    }
                }
            } else {
                // SAFETY: as above.
                unsafe { h.instance() }.sim.advance_step(&mut plan, false)
            };
            // SAFETY: as above.
            unsafe { h.instance() }.sim.finish_step(&plan, progress)
        }
    };
    // SAFETY: as above.
    settle(unsafe { h.instance() }, t, t_end, end, before, report)
}

/// The integration of one step with the importer's callback after each
/// internal step, until the step's end, the bound, a failure or an early
/// return the importer asks for.
///
/// # Safety
/// As for [`Handle::instance`]; the instance has an intermediate-update
/// callback.
unsafe fn with_updates<M: FmuModel>(
    h: &Handle<M, Fmi3>,
    plan: &mut StepPlan<M::State>,
) -> Result<Progress, Refusal> {
    loop {
        // SAFETY: the caller's contract; no other borrow is live.
        let i = unsafe { h.instance() };
        // Each report follows one accepted step, from here.
        let from = i.sim.solver.position().map(|p| p.0);
        let progress = i.sim.advance_step(plan, true);
        let Progress::Internal(t_i) = progress else {
            return Ok(progress);
        };
        // SAFETY: as above; no borrow is live across the callback.
        if let Some(t_return) = unsafe { intermediate_update(h, t_i) }? {
            // SAFETY: as above.
            let i = unsafe { h.instance() };
            let within = match from {
                Some(from) if i.sim.solver.has_extension() => t_return.clamp(from, t_i),
                _ => t_i,
            };
            return Ok(Progress::Internal(within));
        }
        if plan.t_end <= t_i {
            return Ok(Progress::Covered);
        }
    }
}

/// One call of the importer's intermediate-update callback at the internal
/// step's end `t_i` (s), in Intermediate Update Mode. `Some(earlyReturnTime)`
/// when the importer asks for an early return and may have one.
///
/// # Safety
/// As for [`Handle::instance`].
unsafe fn intermediate_update<M: FmuModel>(
    h: &Handle<M, Fmi3>,
    t_i: f64,
) -> Result<Option<f64>, Refusal> {
    // SAFETY: the caller's contract; this borrow ends before the callback.
    let i = unsafe { h.instance() };
    let Some((update, environment)) = i.importer.intermediate_update else {
        return Ok(None);
    };
    let can_return_early = i.importer.early_return_allowed
        && M::INFO
            .fmi3_co_simulation
            .can_return_early_after_intermediate_update;
    i.sim.show_internal(t_i);
    i.state = MachineState::IntermediateUpdateMode;
    let (mut requested, mut requested_time) = (fmi3False, t_i);
    // SAFETY: no borrow of the instance is live now, and the guard checks
    // every call the callback makes against Intermediate Update Mode; the
    // importer's callback, given for the life of the instance, is called
    // with its environment and two writable locals.
    let refused = unsafe {
        h.calling_back(|| {
            update(
                environment,
                t_i,
                fmi3False,
                fmi3True,
                fmi3True,
                can_return_early as fmi3Boolean,
                &mut requested,
                &mut requested_time,
            )
        })
    };
    // SAFETY: the callback has returned; as above.
    let i = unsafe { h.instance() };
    if i.state == MachineState::IntermediateUpdateMode {
        i.state = MachineState::StepMode;
    }
    if refused {
        // The importer was told with fmi3Error; the step cannot go on from a
        // callback that did not get what it asked for.
        return Err(Refusal::error(format!(
            "a call during the intermediate update at t = {t_i} s was refused; the step ends there, the FMU is as it was before the step"
        )));
    }
    let asked = can_return_early && requested != fmi3False;
    Ok(asked.then_some(if requested_time.is_nan() {
        t_i
    } else {
        requested_time
    }))
}

/// What the importer is told of a step that ended with `end`.
///
/// The bound reached (the pendulum's `phiMax`) is an event that ends the
/// run: the FMU stops where it is crossed and says so with
/// `lastSuccessfulTime`, `earlyReturn` when the importer allows it, and
/// `eventHandlingNeeded` when it uses Event Mode (where
/// `fmi3UpdateDiscreteStates` then says `terminateSimulation`), else
/// `terminateSimulation` at once. Without early return this is the FMI 2.0
/// FMU's behaviour (which says `fmi2Discard` there): FMI 3.0.2 lets
/// `lastSuccessfulTime` deviate from the step's end with `earlyReturn =
/// fmi3False`, and `fmi3Discard` would mean the step changed nothing.
fn settle<M: FmuModel>(
    i: &mut Instance<M>,
    t: f64,
    t_end: f64,
    end: StepEnd,
    before: Before<M>,
    report: StepReport,
) -> CallResult {
    match end {
        StepEnd::Reached => {
            let reached = i.sim.time;
            *report.early_return = (reached < t_end) as fmi3Boolean;
            *report.last_successful_time = reached;
            Ok(Status::Ok)
        }
        StepEnd::Bound { time, why } => {
            let event_mode = i.importer.event_mode_used;
            *report.last_successful_time = time;
            *report.early_return = (i.importer.early_return_allowed && time < t_end) as fmi3Boolean;
            *report.event_handling_needed = event_mode as fmi3Boolean;
            *report.terminate_simulation = (!event_mode) as fmi3Boolean;
            let next = if event_mode {
                "event handling needed"
            } else {
                "terminateSimulation"
            };
            i.log(
                Status::Ok,
                &format!("fmi3DoStep from {t} s to {t_end} s: {why} at t = {time} s ({next})"),
            );
            Ok(Status::Ok)
        }
        StepEnd::Failed { time, why } => {
            before.restore(i);
            *report.last_successful_time = i.sim.time;
            i.log(
                Status::Discard,
                &format!(
                    "fmi3DoStep from {t} s to {t_end} s: {why} (at t = {time} s); the FMU is as it was before the step"
                ),
            );
            Ok(Status::Discard)
        }
    }
}
