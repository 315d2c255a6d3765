//! Getting and setting variables: value references checked, every value
//! checked before any is applied, parameters checked by the model on a copy.

use fmu_model_description::{Causality, ModelInfo, Type};

use super::Simulation;
use crate::declarations::variable;
use crate::model::{Access, FmuModel, Phase, Variable};
use crate::status::Refusal;

/// A variable's name for messages.
pub(crate) fn name_of<M: FmuModel>(vr: u32) -> &'static str {
    match vr {
        0 => "time",
        _ => variable::<M>(vr).map_or("no variable", |v| v.meta.name),
    }
}

fn unknown(vr: u32, kind: &str) -> Refusal {
    Refusal::error(format!(
        "value reference {vr} is not a variable of type {kind}"
    ))
}

/// Whether `phase` lets `v` be set; `state` names the machine state for
/// the message.
#[inline]
fn check_settable<M: FmuModel>(phase: Phase, state: &str, v: &Variable<M>) -> Result<(), Refusal> {
    if v.settable & phase.bit() != 0 {
        return Ok(());
    }
    not_settable(state, v)
}

/// The refusal of [`check_settable`], out of the hot path of every set.
#[cold]
#[inline(never)]
fn not_settable<M: FmuModel>(state: &str, v: &Variable<M>) -> Result<(), Refusal> {
    let m = &v.meta;
    Err(Refusal::error(format!(
        "{} (causality {:?}, variability {:?}) cannot be set in state {state}",
        m.name, m.causality, m.variability
    )))
}

impl<M: FmuModel> Simulation<M> {
    /// Get of a type the model has no variables of: only an empty call succeeds.
    pub fn no_variables(vrs: &[u32], kind: &str) -> Result<(), Refusal> {
        match vrs.first() {
            None => Ok(()),
            Some(&vr) => Err(unknown(vr, kind)),
        }
    }

    /// `fmi2GetReal`, `fmi2GetInteger`.
    pub fn get<T: Scalar>(&self, vrs: &[u32], values: &mut [T]) -> Result<(), Refusal> {
        for (&vr, out) in vrs.iter().zip(values) {
            *out = match (vr, variable::<M>(vr).and_then(|v| T::accessors(&v.access))) {
                (_, Some((get, _))) => get(&self.model),
                (0, None) => T::time(self.time).ok_or_else(|| unknown(vr, T::KIND))?,
                _ => return Err(unknown(vr, T::KIND)),
            };
            if !out.is_finite_value() {
                return Err(Refusal::error(format!(
                    "{} is not finite at these states",
                    variable::<M>(vr).map_or("time", |v| v.meta.name)
                )));
            }
        }
        Ok(())
    }

    /// `fmi2SetReal`, `fmi2SetInteger`: every value is checked before any is
    /// applied. With parameters among them, the values go to a copy that the
    /// model checks first, so a refused set changes nothing. A value that
    /// changed invalidates the integrator's derivative at the current point
    /// (importers set unchanged inputs before every step: that costs
    /// nothing). Returns whether any value changed.
    pub fn set<T: Scalar>(
        &mut self,
        (phase, state): (Phase, &str),
        vrs: &[u32],
        values: &[T],
    ) -> Result<bool, Refusal> {
        let mut parameters = false;
        for (&vr, &value) in vrs.iter().zip(values) {
            let v = match variable::<M>(vr) {
                Some(v) if T::accessors(&v.access).is_some() => v,
                _ if vr == 0 => {
                    return Err(Refusal::error("time (value reference 0) cannot be set"));
                }
                _ => return Err(unknown(vr, T::KIND)),
            };
            check_settable(phase, state, v)?;
            T::check(v, value, &M::INFO).map_err(Refusal::error)?;
            parameters |= v.meta.causality == Causality::Parameter;
        }
        // Whether anything changed, and whether an input did.
        let apply = |model: &mut M| {
            let (mut changed, mut input) = (false, false);
            for (&vr, &value) in vrs.iter().zip(values) {
                let Some(v) = variable::<M>(vr) else { continue };
                if let Some((get, Some(set))) = T::accessors(&v.access) {
                    let differs = !get(model).same(value);
                    changed |= differs;
                    input |= differs && v.meta.causality == Causality::Input;
                    set(model, value);
                }
            }
            (changed, input)
        };
        let (changed, input) = if parameters {
            let mut candidate = self.model.clone();
            let changed = apply(&mut candidate);
            candidate
                .check()
                .map_err(|e| Refusal::error(format!("{e}; nothing was set")))?;
            self.model = candidate;
            changed
        } else {
            apply(&mut self.model)
        };
        if changed {
            self.solver.invalidate();
        }
        self.inputs_changed |= input;
        Ok(changed)
    }
}

/// A scalar type of the get/set functions: `fmi2Real` or `fmi2Integer`.
pub trait Scalar: Copy {
    /// The type's name, for messages.
    const KIND: &'static str;
    #[allow(clippy::type_complexity)]
    /// The getter and setter of `access`, if it is of this type.
    fn accessors<M>(access: &Access<M>) -> Option<(fn(&M) -> Self, Option<fn(&mut M, Self)>)>;
    /// The independent variable's value, for the type it is declared with.
    fn time(t: f64) -> Option<Self>;
    /// Whether a value may be set into this variable (finite, in range).
    fn check<M>(v: &Variable<M>, value: Self, info: &ModelInfo) -> Result<(), String>;
    /// Same value, bit for bit (so that -0.0 and NaN payloads count as changes).
    fn same(self, other: Self) -> bool;
    /// Whether the value may be handed out (a computed Real may overflow).
    fn is_finite_value(self) -> bool;
}

/// [`Scalar::KIND`] and [`Scalar::accessors`] of `$ty`, read and written
/// through the [`Access`] variant `$variant` (the FMI type's name).
macro_rules! scalar_access {
    ($ty:ty, $variant:ident) => {
        const KIND: &'static str = stringify!($variant);
        fn accessors<M>(access: &Access<M>) -> Option<(fn(&M) -> $ty, Option<fn(&mut M, $ty)>)> {
            match *access {
                Access::$variant { get, set } => Some((get, set)),
                _ => None,
            }
        }
    };
}

impl Scalar for f64 {
    scalar_access!(f64, Real);
    fn time(t: f64) -> Option<f64> {
        Some(t)
    }
    #[inline]
    fn check<M>(v: &Variable<M>, value: f64, _info: &ModelInfo) -> Result<(), String> {
        let below = match v.meta.ty {
            Type::Real { min: Some(min), .. } => value < min,
            _ => false,
        };
        if value.is_finite() && !below {
            return Ok(());
        }
        Err(real_refused(v, value))
    }
    fn same(self, other: f64) -> bool {
        self.to_bits() == other.to_bits()
    }
    fn is_finite_value(self) -> bool {
        self.is_finite()
    }
}

/// Why `value` may not be set into `v` (out of the hot path of every set).
#[cold]
#[inline(never)]
fn real_refused<M>(v: &Variable<M>, value: f64) -> String {
    let name = v.meta.name;
    match v.meta.ty {
        Type::Real { min: Some(min), .. } if value.is_finite() => {
            format!("{name} = {value} is below its minimum {min}")
        }
        _ => format!("{name} = {value} is not finite"),
    }
}

impl Scalar for i32 {
    scalar_access!(i32, Integer);
    fn time(_t: f64) -> Option<i32> {
        None
    }
    fn check<M>(v: &Variable<M>, value: i32, info: &ModelInfo) -> Result<(), String> {
        let Type::Enumeration { declared_type, .. } = v.meta.ty else {
            return Ok(());
        };
        let items = info
            .enumeration_types
            .iter()
            .find(|t| t.name == declared_type)
            .map_or(&[][..], |t| t.items);
        if items.iter().any(|i| i.value == value) {
            return Ok(());
        }
        let known: Vec<String> = items
            .iter()
            .map(|i| format!("{} = {}", i.value, i.name))
            .collect();
        Err(format!(
            "{value} is not an item of {declared_type} ({}) for {}",
            known.join(", "),
            v.meta.name
        ))
    }
    fn same(self, other: i32) -> bool {
        self == other
    }
    fn is_finite_value(self) -> bool {
        true
    }
}
