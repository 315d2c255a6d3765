//! Everything derived from a model's variable list: value references, the
//! states, derivatives, inputs and knowns in the order the standard gives
//! them, the state Jacobian from the declared partials, the model
//! description, and the check of the declarations against the standard's
//! rules and against the model itself.

use fmu_model_description::{
    BaseType, Causality, Fmi3Description, ModelDescription, ScalarVariable,
};

use crate::model::{Access, FmuModel, Variable};
use crate::solver::StateVector;

/// The variable of value reference `vr`, if any (0 is `time`).
#[inline]
pub(crate) fn variable<M: FmuModel>(vr: u32) -> Option<&'static Variable<M>> {
    M::VARIABLES.get((vr as usize).checked_sub(1)?)
}

/// The value reference of the variable called `name`.
pub(crate) fn vr_of<M: FmuModel>(name: &str) -> Option<u32> {
    M::VARIABLES
        .iter()
        .position(|v| v.meta.name == name)
        .map(|i| i as u32 + 1)
}

/// The continuous states' value references, in state order: the variables
/// the `derivative` attributes name, in the order of those declarations.
pub(crate) fn state_vrs<M: FmuModel>() -> Vec<u32> {
    M::VARIABLES
        .iter()
        .filter_map(|v| v.meta.derivative().and_then(vr_of::<M>))
        .collect()
}

/// The state derivatives' value references, in state order.
pub(crate) fn derivative_vrs<M: FmuModel>() -> Vec<u32> {
    (1..=M::VARIABLES.len() as u32)
        .filter(|&vr| variable::<M>(vr).is_some_and(|v| v.meta.derivative().is_some()))
        .collect()
}

/// The inputs' value references, in declaration order.
pub(crate) fn input_vrs<M: FmuModel>() -> Vec<u32> {
    (1..=M::VARIABLES.len() as u32)
        .filter(|&vr| variable::<M>(vr).is_some_and(|v| v.meta.causality == Causality::Input))
        .collect()
}

/// The knowns of directional derivatives: the states, then the inputs.
pub(crate) fn knowns<M: FmuModel>() -> Vec<u32> {
    state_vrs::<M>()
        .into_iter()
        .chain(input_vrs::<M>())
        .collect()
}

/// Most knowns (states plus inputs) a model may have: the partials of one
/// unknown are written into a buffer of this size on the stack.
pub(crate) const MAX_KNOWNS: usize = 64;

/// `d f / d x` at the model's current state, from the state derivatives'
/// declared partials (for the implicit integrator).
pub(crate) fn state_jacobian<M: FmuModel>(model: &M) -> <M::State as StateVector>::Matrix {
    let mut buf = [0.0; MAX_KNOWNS];
    let n = <M::State as StateVector>::DIM;
    let mut derivatives = M::VARIABLES
        .iter()
        .filter(|v| v.meta.derivative().is_some());
    M::State::matrix_from_rows(|_, row| {
        buf.iter_mut().for_each(|v| *v = 0.0);
        if let Some(p) = derivatives.next().and_then(|v| v.partials) {
            p(model, &mut buf);
        }
        row.copy_from_slice(&buf[..n]);
    })
}

/// All variables' declarations, `time` first: the list the XML is written from.
pub fn scalar_variables<M: FmuModel>() -> Vec<ScalarVariable> {
    std::iter::once(ScalarVariable::time())
        .chain(M::VARIABLES.iter().map(|v| v.meta))
        .collect()
}

/// Checks the model's declarations: the rules of both standards, that each
/// variable's accessors fit its declaration, that the declared states and
/// derivatives are the model's state vector and its derivative, that the
/// unknowns of directional derivatives have partials, and that the bound's
/// event indicator depends on no state it does not declare.
pub fn check_declarations<M: FmuModel>() -> Result<(), String> {
    let vars = scalar_variables::<M>();
    ModelDescription {
        info: &M::INFO,
        variables: &vars,
    }
    .check()?;
    with_fmi3_model_description::<M, _>(|md| md.check()).map_err(|e| format!("FMI 3.0: {e}"))?;
    M::VARIABLES.iter().try_for_each(check_accessors)?;
    if knowns::<M>().len() > MAX_KNOWNS {
        return Err(format!("more than {MAX_KNOWNS} states and inputs"));
    }
    let model = check_states::<M>()?;
    check_output_linearity::<M>(&model)?;
    check_dependencies::<M>(&model)?;
    check_bound_indicator(&model, M::BOUND_INDICATOR.as_ref())
}

/// The accessors fit the declaration: its type, its settability, and
/// partials exactly for the unknowns.
fn check_accessors<M>(v: &Variable<M>) -> Result<(), String> {
    let (base, settable) = match v.access {
        Access::Real { set, .. } => (BaseType::Real, set.is_some()),
        Access::Integer { set, .. } => (BaseType::Integer, set.is_some()),
    };
    if base != v.meta.ty.base_type() {
        return Err(format!(
            "{}: accessor type differs from its declaration",
            v.meta.name
        ));
    }
    if settable != v.is_settable_somewhere() {
        return Err(format!(
            "{}: a setter is {} by its causality/initial",
            v.meta.name,
            if settable { "not allowed" } else { "required" }
        ));
    }
    let unknown = v.meta.causality == Causality::Output || v.meta.derivative().is_some();
    if unknown != v.partials.is_some() {
        return Err(format!(
            "{}: partials are {} (outputs and state derivatives have them, nothing else)",
            v.meta.name,
            if unknown { "required" } else { "not allowed" }
        ));
    }
    Ok(())
}

/// The states and derivatives the declarations name are the model's own:
/// returns the model at a state off its start values, where they were
/// compared.
fn check_states<M: FmuModel>() -> Result<M, String> {
    let (states, derivatives) = (state_vrs::<M>(), derivative_vrs::<M>());
    let mut model = M::new();
    let n = <M::State as StateVector>::DIM;
    if states.len() != n || derivatives.len() != n {
        return Err(format!(
            "{} state and {} derivative declarations for {n} continuous states",
            states.len(),
            derivatives.len()
        ));
    }
    let mut x = model.states();
    for (i, v) in x.as_mut_slice().iter_mut().enumerate() {
        *v += 0.1 * (i as f64 + 1.0);
    }
    model.set_states(&x);
    let dx = model.derivatives(0.0, &x);
    let real = |vr: u32| match variable::<M>(vr).map(|v| v.access) {
        Some(Access::Real { get, .. }) => Some(get(&model)),
        _ => None,
    };
    for i in 0..n {
        if real(states[i]) != Some(x.as_slice()[i])
            || real(derivatives[i]) != Some(dx.as_slice()[i])
        {
            return Err(format!(
                "state {i}: its declared variables do not read the model's state and derivative"
            ));
        }
    }
    Ok(model)
}

/// Second output derivatives assume outputs linear in the knowns: their
/// partials at the start values and at `moved` agree.
fn check_output_linearity<M: FmuModel>(moved: &M) -> Result<(), String> {
    let order = (M::INFO.co_simulation.max_output_derivative_order)
        .max(M::INFO.fmi3_co_simulation.max_output_derivative_order);
    if order < 2 {
        return Ok(());
    }
    let fresh = M::new();
    let k = knowns::<M>().len();
    let (mut p0, mut p1) = (vec![0.0; k], vec![0.0; k]);
    for v in M::VARIABLES
        .iter()
        .filter(|v| v.meta.causality == Causality::Output)
    {
        if let Some(f) = v.partials {
            f(&fresh, &mut p0);
            f(moved, &mut p1);
            if p0 != p1 {
                return Err(format!(
                    "{}: maxOutputDerivativeOrder 2 needs outputs linear in the states and inputs",
                    v.meta.name
                ));
            }
        }
    }
    Ok(())
}

/// Every nonzero partial at `model` is a declared dependency.
fn check_dependencies<M: FmuModel>(model: &M) -> Result<(), String> {
    let known_vrs = knowns::<M>();
    let mut partials = vec![0.0; known_vrs.len()];
    for v in M::VARIABLES {
        let (Some(f), Some(deps)) = (v.partials, v.meta.dependencies) else {
            continue;
        };
        partials.iter_mut().for_each(|p| *p = 0.0);
        f(model, &mut partials);
        for (&vr, p) in known_vrs.iter().zip(&partials) {
            let name = variable::<M>(vr).map_or("", |k| k.meta.name);
            if *p != 0.0 && !deps.contains(&name) {
                return Err(format!(
                    "{}: depends on {name}, which its dependencies leave out",
                    v.meta.name
                ));
            }
        }
    }
    Ok(())
}

/// Where the bound is defined at `model`, moving a state the event
/// `indicator` does not declare leaves the bound as it was.
fn check_bound_indicator<M: FmuModel>(
    model: &M,
    indicator: Option<&ScalarVariable>,
) -> Result<(), String> {
    let Some(deps) = indicator.and_then(|v| v.dependencies) else {
        return Ok(());
    };
    let x = model.states();
    let Some(b0) = model.bound(&x) else {
        return Ok(());
    };
    for (i, vr) in state_vrs::<M>().into_iter().enumerate() {
        let name = variable::<M>(vr).map_or("", |v| v.meta.name);
        if deps.contains(&name) {
            continue;
        }
        let mut moved = x;
        moved.as_mut_slice()[i] += 0.1;
        if model.bound(&moved) != Some(b0) {
            return Err(format!(
                "the bound depends on {name}, which its event indicator's dependencies leave out"
            ));
        }
    }
    Ok(())
}

/// The model description of `M` (for the GUID and the XML).
pub fn with_model_description<M: FmuModel, R>(f: impl FnOnce(&ModelDescription) -> R) -> R {
    let vars = scalar_variables::<M>();
    f(&ModelDescription {
        info: &M::INFO,
        variables: &vars,
    })
}

/// The FMI 3.0 model description of `M` (for the instantiation token and
/// the XML): `time`, the model's variables, then the bound's event
/// indicator [`FmuModel::BOUND_INDICATOR`], if any.
pub fn with_fmi3_model_description<M: FmuModel, R>(f: impl FnOnce(&Fmi3Description) -> R) -> R {
    let vars = scalar_variables::<M>();
    let indicators: Vec<ScalarVariable> = M::BOUND_INDICATOR.into_iter().collect();
    let md = ModelDescription {
        info: &M::INFO,
        variables: &vars,
    };
    f(&md.fmi3(&indicators))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_model::Oscillator;

    /// The oscillator's bound, `bound - |v|`, depends on v only: an
    /// indicator that declares x instead is caught.
    #[test]
    fn an_indicator_must_declare_what_the_bound_depends_on() {
        let model = check_states::<Oscillator>().unwrap();
        let declared = Oscillator::BOUND_INDICATOR.unwrap();
        check_bound_indicator(&model, Some(&declared)).unwrap();
        let wrong = declared.depends_on(&["x"]);
        let e = check_bound_indicator(&model, Some(&wrong)).unwrap_err();
        assert!(e.contains("depends on v"), "{e}");
    }

    /// FMI 3.0 keeps the FMI 2.0 value references and appends the
    /// indicator; FMI 2.0 does not see it.
    #[test]
    fn the_indicator_comes_after_the_variables_in_fmi3_only() {
        let n = Oscillator::VARIABLES.len() as u32;
        with_fmi3_model_description::<Oscillator, _>(|md| {
            for (vr, v) in scalar_variables::<Oscillator>().iter().enumerate() {
                assert_eq!(md.value_reference(v.name), Some(vr as u32));
            }
            assert_eq!(md.value_reference("vMargin"), Some(n + 1));
            assert!(md.is_event_indicator(n + 1));
            let ms = md.structure();
            assert_eq!(ms.event_indicators.len(), 1);
            assert_eq!(ms.event_indicators[0].value_reference, n + 1);
        });
        with_model_description::<Oscillator, _>(|md| {
            assert!(md.variables.iter().all(|v| v.name != "vMargin"));
            assert!(!md.to_xml("2026-01-01T00:00:00Z").contains("vMargin"));
        });
    }
}
