//! The Co-Simulation step: check the arguments, integrate the model with its
//! inputs moving along their polynomials, settle (the state, the inputs,
//! time, and what the importer is told).
//!
//! **Landing or stepping across.** While the inputs stay as they were, the
//! integrator takes its natural steps, past the communication points, and
//! the outputs at each point come from the continuous extension of the step
//! that covers it; the results then do not depend on the communication grid.
//! A step never goes past `stopTime`. When an input changed at the
//! communication point (bit for bit), an input moves over the step (input
//! derivatives), a parameter or a state was set, or the method has no
//! continuous extension (RK4), the integrator starts again from the state
//! at the communication point and lands exactly on the end of the step, as
//! a master that sets its inputs at every step (a closed loop) needs: that
//! costs what it always did. One step with its inputs unchanged is enough
//! to step across again.
//!
//! **The bound.** Where the model's bound function reaches 0 inside the
//! step, the crossing is located on the continuous extension (Illinois
//! regula falsi, [`super::crossing`]) and the FMU stops there.

use super::crossing::locate;
use super::{Simulation, Work, same_time};
use crate::declarations::state_jacobian;
use crate::input::MovingInput;
use crate::model::FmuModel;
use crate::solver::{
    Budget, DIVERGED, Failure, MAX_STEPS_PER_CALL, OdeSystem, Solver, StateVector,
};
use crate::status::Refusal;

/// How a step ended.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum StepEnd {
    /// At the end of the step.
    Reached,
    /// The integration failed at `time` (s); the state there is kept.
    Failed { time: f64, why: String },
    /// The model's bound was reached at `time` (s), where the FMU now is.
    Bound { time: f64, why: String },
}

/// Internal steps taken before the budget's forecast is trusted (and only
/// while the step size does not grow): the step size grows up to tenfold
/// per step after a restart.
const FORECAST_AFTER: u32 = 64;

/// The model as the integrator sees it: `f(t, x)` with the inputs at `t`.
struct ModelSystem<'a, M: FmuModel> {
    /// The model at the start of the step.
    start: &'a M,
    inputs: &'a [MovingInput<M>],
    /// s, where the step (and the inputs' polynomials) start.
    t0: f64,
    /// A copy whose inputs move with `t`, when any input moves.
    moving: Option<M>,
    /// A copy for the Jacobian at the integrator's own states.
    jacobian: Option<M>,
    /// Counts of the evaluations.
    work: Work,
}

impl<'a, M: FmuModel> ModelSystem<'a, M> {
    /// The model as it stands, its inputs held.
    fn held(start: &'a M, inputs: &'a [MovingInput<M>], t0: f64) -> Self {
        Self {
            start,
            inputs,
            t0,
            moving: None,
            jacobian: None,
            work: Work::default(),
        }
    }
}

/// `model` with the inputs set to their values at `t`, from their values
/// in `start` at `t0`.
#[inline]
fn inputs_at<M>(inputs: &[MovingInput<M>], start: &M, t0: f64, model: &mut M, t: f64) {
    for input in inputs {
        input.apply(start, model, t - t0);
    }
}

impl<M: FmuModel> OdeSystem<M::State> for ModelSystem<'_, M> {
    // Always inlined into the method's stages: out of line, each of the six
    // or seven calls per step spills and reloads the stage vectors (measured:
    // 0.73x the time per 1 ms step with F = sin(2 pi t), 0.83x the tutorial's).
    #[inline(always)]
    fn f(&mut self, t: f64, x: &M::State) -> M::State {
        self.work.right_hand_sides += 1;
        match self.moving.as_mut() {
            None => self.start.derivatives(t, x),
            Some(m) => {
                inputs_at(self.inputs, self.start, self.t0, m, t);
                m.derivatives(t, x)
            }
        }
    }

    fn jacobian(&mut self, t: f64, x: &M::State) -> Option<<M::State as StateVector>::Matrix> {
        self.work.jacobians += 1;
        let m = self.jacobian.get_or_insert_with(|| self.start.clone());
        if self.moving.is_some() {
            inputs_at(self.inputs, self.start, self.t0, m, t);
        }
        m.set_states(x);
        Some(state_jacobian::<M>(m))
    }
}

/// A refused step's message, formatted out of the hot path.
#[cold]
#[inline(never)]
fn refused(message: std::fmt::Arguments<'_>) -> Refusal {
    Refusal::error(message.to_string())
}

/// The part of the integration not yet searched for the bound: it starts at
/// `t` (s), where the bound function is `g`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Unsearched {
    t: f64,
    g: Option<f64>,
}

impl<M: FmuModel> Simulation<M> {
    /// The end of a step of `h` from the communication point `t`, if the
    /// step may be taken. Inlined, its messages out of line: it runs on
    /// every `fmi2DoStep` and `fmi3DoStep`, and the formatting's stack frame
    /// cost more than the checks (measured: 72 instructions a call before).
    #[inline]
    pub fn check_step(&self, t: f64, h: f64) -> Result<f64, Refusal> {
        if !(h > 0.0 && h.is_finite()) {
            return Err(refused(format_args!(
                "communicationStepSize = {h} must be > 0 and finite"
            )));
        }
        if !(t.is_finite() && same_time(t, self.time)) {
            return Err(refused(format_args!(
                "currentCommunicationPoint = {t} s does not match the FMU's time {} s",
                self.time
            )));
        }
        let t_end = t + h;
        if let Some(stop) = self.stop_time {
            if t_end > stop && !same_time(t_end, stop) {
                return Err(refused(format_args!(
                    "the step would end at {t_end} s, past stopTime = {stop} s"
                )));
            }
        }
        Ok(t_end)
    }

    /// Whether this step lands on its end (see the module docs).
    fn lands(&self) -> bool {
        self.inputs_changed || self.inputs_move() || !self.solver.has_extension()
    }

    /// Integrates from the current time to `t_end` and settles: the state
    /// there (from the continuous extension when the integrator stepped
    /// past it), and the inputs moved on along their polynomials; after a
    /// failure the state where the integration got; at the bound, the state
    /// at the crossing.
    pub fn integrate(&mut self, t_end: f64) -> StepEnd {
        match self.begin_step(t_end) {
            Ok(mut plan) => {
                let progress = self.advance_step(&mut plan, false);
                self.finish_step(&plan, progress)
            }
            Err(end) => end,
        }
    }

    /// The start of a step to `t_end`: what it needs, or how it ended at
    /// once (no states, the bound already reached, or the last step of the
    /// integrator covers it).
    pub(crate) fn begin_step(&mut self, t_end: f64) -> Result<StepPlan<M::State>, StepEnd> {
        let t0 = self.time;
        if <M::State as StateVector>::DIM == 0 {
            // Nothing to integrate: the outputs follow the inputs.
            self.settle(t0, t_end);
            return Err(StepEnd::Reached);
        }
        let land = self.lands();
        self.inputs_changed = false;
        let limit = match (land, self.stop_time) {
            (true, _) => t_end,
            (false, Some(stop)) => stop.max(t_end),
            (false, None) => f64::INFINITY,
        };
        let x0 = self.model.states();
        let g0 = self.model.bound(&x0);
        if g0.is_some_and(|g| g <= 0.0) {
            self.stop(t0);
            return Err(StepEnd::Bound {
                time: t0,
                why: format!("{} before the step", self.model.bound_reached()),
            });
        }
        if !land && g0.is_none() {
            // Stepping across, the last step covers this one: read it off
            // the continuous extension.
            if let Some(x) = self.with_held_system(|solver, sys| solver.covering(sys, t0, t_end)) {
                self.model.set_states(&x);
                (self.time, self.last_successful_time) = (t_end, t_end);
                return Err(StepEnd::Reached);
            }
        }
        // Another method for this kind of step: it starts afresh from here,
        // from the step size the other had come to (not a first-step
        // estimate toward this step's end, which would hold a landing
        // method to the communication step).
        if let Some(mut solver) = self
            .model
            .switch_solver(self.tolerance, !land, &self.solver)
        {
            solver.take_step_size(self.solver.next_step_size());
            self.solver = solver;
        }
        match self.solver.position() {
            Some((t, _)) if t >= t0 || same_time(t, t0) => {}
            _ => {
                self.solver.restart(t0, &x0);
                self.work.restarts += 1;
            }
        }
        Ok(StepPlan {
            t0,
            t_end,
            limit,
            // A first step is sized for the span it heads for: the end of
            // the step when landing, else the limit, so that it does not
            // depend on the communication grid.
            heading: if land { t_end } else { limit },
            moves: self.inputs_move(),
            budget: Budget::new(MAX_STEPS_PER_CALL),
            accepted: 0,
            unsearched: Unsearched { t: t0, g: g0 },
            x0,
        })
    }

    /// Steps on until the step's end is covered, the bound reached or the
    /// integration failed; with `report`, also returns after each internal
    /// step that ends within the step.
    pub(crate) fn advance_step(&mut self, plan: &mut StepPlan<M::State>, report: bool) -> Progress {
        let mut stepper = Stepper {
            solver: &mut self.solver,
            model: &self.model,
            inputs: &self.inputs,
        };
        let mut sys = None;
        let progress = match stepper.advance(plan, report, &mut sys) {
            Ok(progress) => progress,
            Err(failure) => Progress::Failed(failure),
        };
        if let Some(sys) = sys {
            self.work.right_hand_sides += sys.work.right_hand_sides;
            self.work.jacobians += sys.work.jacobians;
        }
        progress
    }

    /// The state at an internal step's end `t` (s), for the importer to read
    /// during the step (FMI 3.0 intermediate update).
    pub(crate) fn show_internal(&mut self, t: f64) {
        if let Some(x) = self.with_held_system(|solver, sys| solver.interpolate(sys, t)) {
            self.model.set_states(&x);
            self.time = t;
        }
    }

    /// Where the FMU is when the step ends with `progress`: the end of the
    /// step, an internal step's end (an early return), the crossing, or
    /// where the integration failed.
    pub(crate) fn finish_step(&mut self, plan: &StepPlan<M::State>, progress: Progress) -> StepEnd {
        self.work.steps += u64::from(plan.budget.used);
        self.work.rejected += u64::from(plan.budget.used - plan.accepted);
        let (time, end) = match progress {
            Progress::Covered => (plan.t_end, StepEnd::Reached),
            Progress::Internal(t) => (t, StepEnd::Reached),
            Progress::Bound(t) => (
                t,
                StepEnd::Bound {
                    time: t,
                    why: self.model.bound_reached(),
                },
            ),
            Progress::Failed(failure) => {
                let t = self.solver.position().map_or(plan.t0, |p| p.0);
                let why = failure.to_string();
                (t, StepEnd::Failed { time: t, why })
            }
        };
        // RK4 has no extension: its position, which may differ from the
        // end by the rounding of many fixed steps added up.
        let x = self
            .with_held_system(|solver, sys| solver.interpolate(sys, time))
            .or_else(|| {
                self.solver
                    .position()
                    .filter(|p| same_time(p.0, time))
                    .map(|p| p.1)
            })
            .unwrap_or(plan.x0);
        if plan.moves {
            // The derivative where the integrator stands used the inputs'
            // polynomials; the next step starts them afresh.
            self.solver.invalidate();
        }
        self.model.set_states(&x);
        self.time = plan.t0;
        self.settle(plan.t0, time);
        if end != StepEnd::Reached {
            self.stop(time);
        }
        end
    }

    /// `read` on the integrator and the model as it stands, its inputs held,
    /// as the system of the integrator's last step: a step's extension
    /// outlives the call only while nothing the right-hand side depends on
    /// changed (setting a value or an input that moved forgets it), and
    /// within a call whose inputs move it is evaluated where the bound is
    /// searched, with the moving inputs.
    fn with_held_system<R>(
        &mut self,
        read: impl FnOnce(&mut Solver<M::State>, &mut ModelSystem<'_, M>) -> R,
    ) -> R {
        let mut sys = ModelSystem::held(&self.model, &self.inputs, self.time);
        let r = read(&mut self.solver, &mut sys);
        self.work.right_hand_sides += sys.work.right_hand_sides;
        r
    }

    /// The integrator with its last step's extension evaluated, for an FMU
    /// state to keep.
    pub(crate) fn solver_with_extension(&self) -> Solver<M::State> {
        let mut solver = self.solver;
        solver.complete_extension(&mut ModelSystem::held(&self.model, &self.inputs, self.time));
        solver
    }

    /// Time and the inputs move on from `t0` to `t`.
    fn settle(&mut self, t0: f64, t: f64) {
        for input in self.inputs.iter_mut().filter(|input| input.moves()) {
            input.advance(&mut self.model, t - t0);
        }
        self.time = t;
        self.last_successful_time = t;
    }

    /// The FMU cannot go on from `t`.
    fn stop(&mut self, t: f64) {
        self.time = t;
        self.last_successful_time = t;
        self.terminated = true;
        self.solver.invalidate();
    }
}

/// A communication step under way (see [`Simulation::begin_step`]).
#[derive(Debug)]
pub(crate) struct StepPlan<S> {
    /// s: where the step starts (and the inputs' polynomials).
    t0: f64,
    /// s: where it ends.
    pub t_end: f64,
    /// s: no internal step goes past this (the end when landing, else
    /// stopTime).
    limit: f64,
    /// s: what a first step is sized for.
    heading: f64,
    /// Whether any input moves over the step.
    moves: bool,
    budget: Budget,
    /// Accepted internal steps (the budget counts every trial).
    accepted: u32,
    unsearched: Unsearched,
    /// The state at the start.
    x0: S,
}

/// How far a step got.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Progress {
    /// The integrator covers the step's end.
    Covered,
    /// An internal step ended at this time (s), within the step.
    Internal(f64),
    /// The bound is reached at this time (s).
    Bound(f64),
    Failed(Failure),
}

/// The integrator, and the model (with its inputs) that it integrates and
/// whose bound it watches, for one communication step.
struct Stepper<'a, M: FmuModel> {
    solver: &'a mut crate::solver::Solver<M::State>,
    /// The model at the start of the step.
    model: &'a M,
    inputs: &'a [MovingInput<M>],
}

impl<M: FmuModel> Stepper<'_, M> {
    /// Steps until the end of the plan's step is covered (the integrator may
    /// stand past it), never past its limit, searching each step's part
    /// after its start for the bound; with `report`, returns after each
    /// internal step that ends within the step. `sys` is left to the caller
    /// for its counts.
    fn advance<'s>(
        &mut self,
        plan: &mut StepPlan<M::State>,
        report: bool,
        sys: &mut Option<ModelSystem<'s, M>>,
    ) -> Result<Progress, Failure>
    where
        Self: 's,
    {
        let t_end = plan.t_end;
        let sys = sys.get_or_insert_with(|| ModelSystem {
            moving: plan.moves.then(|| self.model.clone()),
            ..ModelSystem::held(self.model, self.inputs, plan.t0)
        });
        let mut stepped = false;
        loop {
            let (t, x) = self.solver.position().ok_or(Failure::NoPosition)?;
            if t > plan.unsearched.t {
                if let Some(crossing) = self.search(sys, &mut plan.unsearched, t, &x, t_end) {
                    return Ok(Progress::Bound(crossing));
                }
            }
            let covered = t >= t_end || same_time(t, t_end);
            if stepped && report && (t <= t_end || same_time(t, t_end)) {
                return Ok(Progress::Internal(t.min(t_end)));
            }
            if covered {
                return Ok(Progress::Covered);
            }
            let h = self.solver.next_step_size();
            // The forecast is trusted once the steps have stopped growing:
            // after a fast transient (a stiff start) they grow by orders of
            // magnitude, and the step sizes of the transient say nothing
            // of the rest.
            let settled = self.solver.last_step_size().is_some_and(|last| h <= last);
            if plan.budget.used >= FORECAST_AFTER && h > 0.0 && settled {
                plan.budget.check_reach(t, h, t_end)?;
            }
            self.solver
                .step(sys, (plan.heading, plan.limit), &mut plan.budget)?;
            plan.accepted += 1;
            stepped = true;
            if let Some((t, x)) = self.solver.position() {
                if let Some(v) = x.as_slice().iter().find(|v| v.abs() > DIVERGED) {
                    return Err(Failure::Diverged { t, value: *v });
                }
            }
        }
    }

    /// Searches the last step's part from `from.t` to its end `t` (s, state
    /// `x`) for the bound, on the step's continuous extension (of the system
    /// `sys`), and moves `from` on to `t`. `Some(crossing)` when the bound
    /// is reached there, no later than `t_end`.
    fn search(
        &mut self,
        sys: &mut ModelSystem<'_, M>,
        from: &mut Unsearched,
        t: f64,
        x: &M::State,
        t_end: f64,
    ) -> Option<f64> {
        let g = self.model.bound(x);
        let crossing = match (from.g, g) {
            (Some(ga), Some(gb)) if ga > 0.0 && gb <= 0.0 => {
                let (solver, model) = (&mut *self.solver, self.model);
                Some(locate(from.t, ga, t, gb, |t| {
                    solver.interpolate(sys, t).and_then(|x| model.bound(&x))
                }))
            }
            _ => None,
        };
        *from = Unsearched { t, g };
        crossing.filter(|&c| c <= t_end || same_time(c, t_end))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Phase;
    use crate::test_model::Oscillator;

    fn running() -> Simulation<Oscillator> {
        let mut sim = Simulation::<Oscillator>::new();
        sim.initialize().unwrap();
        sim
    }

    /// A stateless model's inputs follow their polynomials too (it has no
    /// states, so only the epilogue moves them).
    #[test]
    fn inputs_move_along_their_polynomials_without_states() {
        use crate::test_model::Gain;
        let mut sim = Simulation::<Gain>::new();
        sim.initialize().unwrap();
        sim.set_input_derivatives(&[1, 1], &[1, 2], &[2.0, 6.0])
            .unwrap();
        assert_eq!(sim.integrate(0.5), StepEnd::Reached);
        // u = 0 + 2 t + 3 t^2 at t = 0.5, u' = 2 + 6 t.
        assert_eq!(sim.model.u, 1.75);
        assert_eq!(sim.inputs[0].derivatives, [5.0, 6.0]);
        assert_eq!(sim.time, 0.5);
    }

    #[test]
    fn a_step_ends_where_it_was_asked_to() {
        let mut sim = running();
        let t_end = sim.check_step(0.0, 0.25).unwrap();
        assert_eq!(sim.integrate(t_end), StepEnd::Reached);
        assert_eq!((sim.time, sim.last_successful_time), (0.25, 0.25));
        // x'' = -x from x = 1: x(t) = cos t.
        assert!((sim.model.x[0] - 0.25f64.cos()).abs() < 1e-8);
    }

    #[test]
    fn steps_are_checked_against_time_and_stop_time() {
        let mut sim = running();
        sim.stop_time = Some(1.0);
        for (t, h) in [
            (0.0, 0.0),
            (0.0, -1.0),
            (0.0, f64::NAN),
            (0.5, 0.1),
            (0.0, 1.5),
        ] {
            assert!(sim.check_step(t, h).is_err(), "{t} {h}");
        }
        assert_eq!(sim.check_step(0.0, 1.0 + 1e-14), Ok(1.0 + 1e-14));
    }

    /// With the inputs unchanged the integrator steps across communication
    /// points (it stands past the end of the step) and never past stopTime;
    /// an input that changes makes the next step land.
    #[test]
    fn unchanged_inputs_step_across_and_stop_at_stop_time() {
        let mut sim = running();
        sim.stop_time = Some(1.0);
        let mut t = 0.0;
        let mut ahead = false;
        while t < 1.0 - 1e-12 {
            let t_end = (t + 0.01f64).min(1.0);
            assert_eq!(sim.integrate(t_end), StepEnd::Reached);
            let stands = sim.solver.position().unwrap().0;
            ahead |= stands > t_end;
            assert!(stands <= 1.0, "past stopTime: {stands}");
            assert!((sim.model.x[0] - t_end.cos()).abs() < 1e-7, "at {t_end}");
            t = t_end;
        }
        assert!(ahead, "never stepped across a communication point");
        let mut sim = running();
        assert_eq!(sim.integrate(0.01), StepEnd::Reached);
        assert!(sim.solver.position().unwrap().0 > 0.01);
        assert_eq!(sim.set((Phase::Running, ""), &[1], &[0.5]), Ok(true));
        assert_eq!(sim.integrate(0.02), StepEnd::Reached);
        assert_eq!(sim.solver.position().unwrap().0, 0.02, "landed");
        assert_eq!(sim.integrate(0.03), StepEnd::Reached);
        assert!(sim.solver.position().unwrap().0 > 0.03, "across again");
    }

    /// The bound is located on the continuous extension: |v| = |sin t|
    /// reaches 0.5 at t = pi/6, and the FMU stops there.
    #[test]
    fn the_bound_is_located_where_it_is_crossed() {
        let mut sim = running();
        sim.model.bound = 0.5;
        match sim.integrate(1.0) {
            StepEnd::Bound { time, why } => {
                assert!(why.contains("bound"), "{why}");
                let exact = std::f64::consts::FRAC_PI_6;
                assert!((time - exact).abs() < 1e-9, "{time} vs {exact}");
            }
            other => panic!("{other:?}"),
        }
        assert!((sim.model.x[1].abs() - 0.5).abs() < 1e-9);
        assert!(sim.terminated);
        assert_eq!(sim.time, sim.last_successful_time);
    }
}
