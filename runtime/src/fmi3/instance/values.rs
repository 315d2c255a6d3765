//! Getting and setting by FMI 3.0 type (FMI 3.0.2, 2.2.7.2): the value
//! counts, the type of each value reference, the bound's event indicator,
//! the intermediate variables, and the continuous states that FMI 3.0.2
//! lets Continuous-Time Mode set.

use fmu_model_description::{Causality, Type, Variability};

use super::super::states::MachineState;
use super::super::{Fmi3, Instance};
use crate::declarations::{state_vrs, variable};
use crate::model::FmuModel;
use crate::model::Phase;
use crate::simulation::Simulation;
use crate::status::{CallResult, Refusal, Status};

/// The FMI 3.0 type of a Get/Set call that has variables here.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Real variables (and `time`, and the bound's event indicator).
    Float64,
    /// Integer variables.
    Int32,
    /// Enumeration variables (FMI 3.0.2, 2.2.7.2: "fmi3SetInt64 and
    /// fmi3GetInt64 must be used").
    Int64,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Float64 => "Float64",
            Kind::Int32 => "Int32",
            Kind::Int64 => "Int64",
        }
    }

    /// Whether `vr` is a variable of this type.
    fn fits<M: FmuModel>(self, vr: u32) -> bool {
        let Some(v) = variable::<M>(vr) else {
            return self == Kind::Float64 && (vr == 0 || vr == bound_indicator_vr::<M>());
        };
        matches!(
            (self, v.meta.ty),
            (Kind::Float64, Type::Real { .. })
                | (Kind::Int32, Type::Integer { .. })
                | (Kind::Int64, Type::Enumeration { .. })
        )
    }
}

/// The value reference of the bound's event indicator (FMI 3.0 only), or
/// one no variable has.
pub(crate) fn bound_indicator_vr<M: FmuModel>() -> u32 {
    match M::BOUND_INDICATOR {
        Some(_) => M::VARIABLES.len() as u32 + 1,
        None => u32::MAX,
    }
}

/// The bound counts as reached in Event Mode when its indicator is at most
/// this (rad for the pendulum): an importer's event search stops within its
/// own tolerance of the crossing, on either side.
pub(crate) const BOUND_REACHED: f64 = 1e-8;

/// `nValues` must be `nValueReferences`: every variable is a scalar.
pub(crate) fn scalars(vrs: usize, values: usize) -> Result<(), Refusal> {
    if vrs == values {
        Ok(())
    } else {
        Err(Refusal::error(format!(
            "nValues = {values}, but the {vrs} value references are all of scalar variables (nValues must be {vrs})"
        )))
    }
}

impl<M: FmuModel> crate::instance::Instance<M, Fmi3> {
    /// `fmi3GetFloat64`, `fmi3GetInt32`, `fmi3GetInt64`: in Intermediate
    /// Update Mode only the variables the importer registered.
    pub fn get3<T: Value>(
        &self,
        kind: Kind,
        vrs: &[u32],
        values: &mut [T],
        n_values: usize,
    ) -> CallResult {
        scalars(vrs.len(), n_values)?;
        self.check_kind(kind, vrs)?;
        self.check_intermediate(vrs)?;
        for (&vr, out) in vrs.iter().zip(values.iter_mut()) {
            *out = T::get(self, vr)?;
        }
        Ok(Status::Ok)
    }

    /// `fmi3SetFloat64`, `fmi3SetInt32`, `fmi3SetInt64`: every value is
    /// checked before any is set.
    pub fn set3<T: Value>(
        &mut self,
        kind: Kind,
        vrs: &[u32],
        values: &[T],
        n_values: usize,
    ) -> CallResult {
        scalars(vrs.len(), n_values)?;
        self.check_kind(kind, vrs)?;
        if vrs.contains(&bound_indicator_vr::<M>()) {
            return Err(Refusal::error(
                "the event indicator (a calculated local) cannot be set",
            ));
        }
        T::set(self, vrs, values)?;
        Ok(Status::Ok)
    }

    /// Get/Set of a type the model has no variables of: only a call with no
    /// value references succeeds.
    pub fn no_values(&self, vrs: &[u32], n_values: usize, kind: &str) -> CallResult {
        scalars(vrs.len(), n_values)?;
        Simulation::<M>::no_variables(vrs, kind)?;
        Ok(Status::Ok)
    }

    fn check_kind(&self, kind: Kind, vrs: &[u32]) -> Result<(), Refusal> {
        match vrs.iter().find(|&&vr| !kind.fits::<M>(vr)) {
            None => Ok(()),
            Some(vr) => Err(Refusal::error(format!(
                "value reference {vr} is not a variable of type {}",
                kind.name()
            ))),
        }
    }

    /// In Intermediate Update Mode only the registered variables may be
    /// read (FMI 3.0.2, 4.2.2).
    pub(crate) fn check_intermediate(&self, vrs: &[u32]) -> Result<(), Refusal> {
        if self.state != MachineState::IntermediateUpdateMode {
            return Ok(());
        }
        match vrs
            .iter()
            .find(|vr| !self.importer.intermediate_outputs.contains(vr))
        {
            None => Ok(()),
            Some(vr) => Err(Refusal::error(format!(
                "value reference {vr} was not registered in requiredIntermediateVariables"
            ))),
        }
    }

    /// The bound's event indicator: positive inside, 1 when the model has
    /// no bound set (it then never changes sign).
    pub(crate) fn bound_indicator(&self) -> f64 {
        let m = &self.sim.model;
        m.bound(&m.states()).unwrap_or(1.0)
    }

    /// Whether the bound is reached: the indicator is at most
    /// [`BOUND_REACHED`].
    pub(crate) fn bound_reached(&self) -> bool {
        self.bound_indicator() <= BOUND_REACHED
    }

    /// A Float64 set in Continuous-Time Mode: FMI 3.0.2 (3.2.1) allows the
    /// continuous inputs and the continuous states. Both are settable before
    /// initialization, so the set goes through with that phase's rules once
    /// every value reference is one of them.
    fn set_continuous_time(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), Refusal> {
        let states = state_vrs::<M>();
        let allowed = |vr: &u32| {
            states.contains(vr)
                || variable::<M>(*vr).is_some_and(|v| {
                    v.meta.causality == Causality::Input
                        && v.meta.variability == Variability::Continuous
                })
        };
        if let Some(vr) = vrs.iter().find(|vr| !allowed(vr)) {
            return Err(Refusal::error(format!(
                "value reference {vr} is neither a continuous input nor a continuous state: it cannot be set in Continuous-Time Mode"
            )));
        }
        let name = self.state.to_string();
        self.sim
            .set((Phase::Instantiated, &name), vrs, values)
            .map(|_| ())
    }
}

/// A value type of FMI 3.0's Get/Set: `fmi3Float64` for Real variables
/// (and the bound's event indicator), `fmi3Int32` for Integer ones,
/// `fmi3Int64` for enumerations (held as `i32` by the model).
pub trait Value: Copy {
    fn get<M: FmuModel>(i: &Instance<M>, vr: u32) -> Result<Self, Refusal>;
    fn set<M: FmuModel>(i: &mut Instance<M>, vrs: &[u32], values: &[Self]) -> Result<(), Refusal>;
}

impl Value for f64 {
    fn get<M: FmuModel>(i: &Instance<M>, vr: u32) -> Result<f64, Refusal> {
        if vr == bound_indicator_vr::<M>() {
            return Ok(i.bound_indicator());
        }
        let mut out = [0.0];
        i.sim.get(&[vr], &mut out)?;
        Ok(out[0])
    }
    fn set<M: FmuModel>(i: &mut Instance<M>, vrs: &[u32], values: &[f64]) -> Result<(), Refusal> {
        if i.state == MachineState::ContinuousTimeMode {
            return i.set_continuous_time(vrs, values);
        }
        i.sim.set(i.phase(), vrs, values).map(|_| ())
    }
}

impl Value for i32 {
    fn get<M: FmuModel>(i: &Instance<M>, vr: u32) -> Result<i32, Refusal> {
        let mut out = [0];
        i.sim.get(&[vr], &mut out)?;
        Ok(out[0])
    }
    fn set<M: FmuModel>(i: &mut Instance<M>, vrs: &[u32], values: &[i32]) -> Result<(), Refusal> {
        i.sim.set(i.phase(), vrs, values).map(|_| ())
    }
}

impl Value for i64 {
    fn get<M: FmuModel>(i: &Instance<M>, vr: u32) -> Result<i64, Refusal> {
        i32::get(i, vr).map(i64::from)
    }
    fn set<M: FmuModel>(i: &mut Instance<M>, vrs: &[u32], values: &[i64]) -> Result<(), Refusal> {
        let narrow: Vec<i32> = values
            .iter()
            .map(|&v| {
                i32::try_from(v)
                    .map_err(|_| Refusal::error(format!("{v} is not an item of the enumeration")))
            })
            .collect::<Result<_, _>>()?;
        i32::set(i, vrs, &narrow)
    }
}
