//! The tests' FMI 2.0 importer: an FMU as an importer holds it after
//! loading it ([`LoadedFmu`]: the table of its 44 functions and its parsed
//! `modelDescription.xml`), and an owner of one instance ([`Fmu`]) whose
//! methods are one C call each, through that table only.
//!
//! Variables are found by name in the model description, the GUID is read
//! from it, and the logger is a C-variadic C function that formats as
//! printf does ([`log`]).

mod functions;
pub mod log;
pub mod model_description;

use std::ffi::{CStr, CString, c_int};
use std::ptr;

use fmu_runtime::FmuModel;
pub use fmu_runtime::c_types::fmi2::*;

pub use functions::Fmi2Functions;
pub use log::{Log, LogRecord, callbacks, logger};
pub use model_description::ModelDescription;

use super::loaded::{Description, Loaded};
use super::logged::{Logged, errors, experiment};
use super::states;
use fmi2Status::*;

/// An FMU as an importer has it loaded: its functions and its model
/// description.
pub type LoadedFmu = Loaded<Fmi2Functions, ModelDescription>;

impl Description for ModelDescription {
    fn parse(xml: &str) -> Self {
        ModelDescription::parse(xml)
    }

    fn xml_of<M: FmuModel>() -> String {
        fmu_runtime::with_model_description::<M, _>(|md| md.to_xml("2026-01-01T00:00:00Z"))
    }

    fn token(&self) -> &str {
        &self.guid
    }

    fn vr(&self, name: &str) -> u32 {
        self.variable(name).value_reference
    }
}

impl LoadedFmu {
    /// The GUID as an importer passes it: the `guid` attribute.
    pub fn guid(&self) -> &CStr {
        &self.token
    }

    /// `fmi2Instantiate` with the right GUID and `logger` (with the
    /// recording [`Log`] as its environment); on NULL, the log of the
    /// refusal.
    pub fn instantiate_with(
        &'static self,
        name: &str,
        fmu_type: c_int,
        logging_on: bool,
        logger: Option<fmi2CallbackLogger>,
    ) -> Result<Fmu, Box<Log>> {
        let log = Box::new(Log::default());
        let name = CString::new(name).expect("a name without NUL");
        let cb = fmi2CallbackFunctions {
            logger,
            ..callbacks(&log)
        };
        // SAFETY: every pointer is valid for the call; the logger's
        // environment (`log`) is boxed, so it does not move, and outlives
        // the instance (`Fmu` frees the instance before its fields drop).
        let c = unsafe {
            (self.functions.fmi2Instantiate)(
                name.as_ptr(),
                fmu_type,
                self.token.as_ptr(),
                ptr::null(),
                &cb,
                fmi2False,
                fmi2Boolean::from(logging_on),
            )
        };
        if c.is_null() {
            return Err(log);
        }
        Ok(Fmu {
            loaded: self,
            c,
            log,
            name,
            fmu_type,
        })
    }

    /// `fmi2Instantiate` with the recording logger; panics on NULL.
    pub fn instance(&'static self, name: &str, fmu_type: c_int, logging_on: bool) -> Fmu {
        self.instantiate_with(name, fmu_type, logging_on, Some(logger()))
            .unwrap_or_else(|log| {
                panic!(
                    "fmi2Instantiate (fmuType {fmu_type}) returned NULL: {:?}",
                    log.records()
                )
            })
    }

    /// A Co-Simulation instance, logging off.
    pub fn co_simulation(&'static self, name: &str) -> Fmu {
        self.instance(name, fmi2CoSimulation, false)
    }

    /// A Model Exchange instance, logging off.
    pub fn model_exchange(&'static self, name: &str) -> Fmu {
        self.instance(name, fmi2ModelExchange, false)
    }
}

/// One FMU instance, freed on drop; every method is one C call.
pub struct Fmu {
    pub loaded: &'static LoadedFmu,
    pub c: fmi2Component,
    /// Boxed so its address (the component environment) never moves.
    pub log: Box<Log>,
    pub name: CString,
    /// `fmi2CoSimulation` or `fmi2ModelExchange`, as instantiated.
    pub fmu_type: c_int,
}

impl Drop for Fmu {
    fn drop(&mut self) {
        self.loaded.states.forget_instance(self.c);
        // SAFETY: `c` came from fmi2Instantiate and is freed once, here.
        unsafe { (self.api().fmi2FreeInstance)(self.c) };
    }
}

/// An `fmi2EventInfo` with every field set to a value the FMU must overwrite.
pub fn poisoned_event_info() -> fmi2EventInfo {
    fmi2EventInfo {
        new_discrete_states_needed: -1,
        terminate_simulation: -1,
        nominals_of_continuous_states_changed: -1,
        values_of_continuous_states_changed: -1,
        next_event_time_defined: -1,
        next_event_time: f64::NAN,
    }
}

impl Logged for LogRecord {
    fn is_error(&self) -> bool {
        self.status == fmi2Error
    }

    fn into_message(self) -> String {
        self.message
    }
}

// Each method below is one call of the FMU's table on `self.c`, a live
// instance of that FMU; the SAFETY comments say why its other arguments are
// valid.
impl Fmu {
    fn api(&self) -> &'static Fmi2Functions {
        &self.loaded.functions
    }

    pub fn vr(&self, name: &str) -> fmi2ValueReference {
        self.loaded.vr(name)
    }

    pub fn records(&self) -> Vec<LogRecord> {
        self.log.records()
    }

    pub fn clear_log(&self) {
        self.log.clear();
    }

    /// The error-status messages logged so far.
    pub fn errors(&self) -> Vec<String> {
        errors(self.records())
    }

    pub fn setup(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> fmi2Status {
        let (tol_defined, tol, start, stop_defined, stop) = experiment(tolerance, start, stop);
        let setup = self.api().fmi2SetupExperiment;
        // SAFETY: scalars only.
        unsafe { setup(self.c, tol_defined, tol, start, stop_defined, stop) }
    }

    pub fn enter_init(&self) -> fmi2Status {
        // SAFETY: no other argument.
        unsafe { (self.api().fmi2EnterInitializationMode)(self.c) }
    }

    pub fn exit_init(&self) -> fmi2Status {
        // SAFETY: no other argument.
        unsafe { (self.api().fmi2ExitInitializationMode)(self.c) }
    }

    /// Setup (default tolerance, start 0, no stop time), enter and exit
    /// initialization mode; asserts each is fmi2OK.
    pub fn init(&self) {
        self.init_with(None, 0.0, None);
    }

    /// [`init`](Self::init) with the arguments of `fmi2SetupExperiment`.
    pub fn init_with(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) {
        let s = self.setup(tolerance, start, stop);
        assert_eq!(s, fmi2OK, "fmi2SetupExperiment: {:?}", self.records());
        assert_eq!(self.enter_init(), fmi2OK, "{:?}", self.records());
        assert_eq!(self.exit_init(), fmi2OK, "{:?}", self.records());
    }

    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: no other argument.
        unsafe { (self.api().fmi2Terminate)(self.c) }
    }

    pub fn reset(&self) -> fmi2Status {
        // SAFETY: no other argument.
        unsafe { (self.api().fmi2Reset)(self.c) }
    }

    pub fn set_real(&self, vrs: &[fmi2ValueReference], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        unsafe { (self.api().fmi2SetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_real_into(&self, vrs: &[fmi2ValueReference], values: &mut [f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        unsafe { (self.api().fmi2GetReal)(self.c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
    }

    /// `fmi2GetReal`, asserting fmi2OK.
    pub fn get_real(&self, vrs: &[fmi2ValueReference]) -> Vec<f64> {
        let mut v = vec![f64::NAN; vrs.len()];
        let s = self.get_real_into(vrs, &mut v);
        assert_eq!(s, fmi2OK, "fmi2GetReal {vrs:?}: {:?}", self.records());
        v
    }

    /// The Reals called `names`, asserting fmi2OK.
    pub fn get(&self, names: &[&str]) -> Vec<f64> {
        self.get_real(&self.loaded.vrs(names))
    }

    pub fn real(&self, name: &str) -> f64 {
        self.get(&[name])[0]
    }

    /// Sets the Reals called `names`, asserting fmi2OK.
    pub fn set(&self, names: &[&str], values: &[f64]) {
        let s = self.set_real(&self.loaded.vrs(names), values);
        assert_eq!(s, fmi2OK, "fmi2SetReal {names:?}: {:?}", self.records());
    }

    pub fn set_integer(&self, vrs: &[fmi2ValueReference], values: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays hold `vrs.len()` elements.
        unsafe { (self.api().fmi2SetInteger)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn get_integer(&self, vrs: &[fmi2ValueReference]) -> (fmi2Status, Vec<i32>) {
        let mut v = vec![i32::MIN; vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        let s =
            unsafe { (self.api().fmi2GetInteger)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }

    /// Sets the enumeration `variable` to its item called `item` (the value
    /// read from the model description), asserting fmi2OK.
    pub fn set_item(&self, variable: &str, item: &str) {
        let value = self.loaded.description.item_value(variable, item);
        let s = self.set_integer(&[self.vr(variable)], &[value]);
        assert_eq!(s, fmi2OK, "{variable} = {item}: {:?}", self.records());
    }

    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: scalars only.
        unsafe { (self.api().fmi2DoStep)(self.c, t, h, fmi2False) }
    }

    pub fn real_status(&self, kind: c_int) -> (fmi2Status, f64) {
        let mut v = f64::NAN;
        // SAFETY: `v` is writable.
        let s = unsafe { (self.api().fmi2GetRealStatus)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn boolean_status(&self, kind: c_int) -> (fmi2Status, fmi2Boolean) {
        let mut v = -1;
        // SAFETY: `v` is writable.
        let s = unsafe { (self.api().fmi2GetBooleanStatus)(self.c, kind, &mut v) };
        (s, v)
    }

    pub fn set_input_derivatives(
        &self,
        vrs: &[fmi2ValueReference],
        orders: &[i32],
        values: &[f64],
    ) -> fmi2Status {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        let (n, order, value) = (vrs.len(), orders.as_ptr(), values.as_ptr());
        // SAFETY: the three arrays hold `n` elements each.
        unsafe { (self.api().fmi2SetRealInputDerivatives)(self.c, vrs.as_ptr(), n, order, value) }
    }

    pub fn output_derivatives_into(
        &self,
        vrs: &[fmi2ValueReference],
        orders: &[i32],
        values: &mut [f64],
    ) -> fmi2Status {
        assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        let (n, order, value) = (vrs.len(), orders.as_ptr(), values.as_mut_ptr());
        // SAFETY: the three arrays hold `n` elements each.
        unsafe { (self.api().fmi2GetRealOutputDerivatives)(self.c, vrs.as_ptr(), n, order, value) }
    }

    /// Derivative `order` of the outputs called `names`, asserting fmi2OK.
    pub fn output_derivatives(&self, names: &[&str], order: i32) -> Vec<f64> {
        let vrs = self.loaded.vrs(names);
        let mut out = vec![f64::NAN; vrs.len()];
        let s = self.output_derivatives_into(&vrs, &vec![order; vrs.len()], &mut out);
        assert_eq!(s, fmi2OK, "{names:?} order {order}: {:?}", self.records());
        out
    }

    states::fmu_state_calls!(fmi2FMUstate, fmi2Status, fmi2OK;
        fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate,
        fmi2SerializedFMUstateSize, fmi2SerializeFMUstate, fmi2DeSerializeFMUstate);

    pub fn enter_event_mode(&self) -> fmi2Status {
        // SAFETY: no other argument.
        unsafe { (self.api().fmi2EnterEventMode)(self.c) }
    }

    /// `fmi2NewDiscreteStates` into a poisoned event info.
    pub fn new_discrete_states(&self) -> (fmi2Status, fmi2EventInfo) {
        let mut info = poisoned_event_info();
        // SAFETY: `info` is a writable fmi2EventInfo.
        let s = unsafe { (self.api().fmi2NewDiscreteStates)(self.c, &mut info) };
        (s, info)
    }

    pub fn enter_continuous_time_mode(&self) -> fmi2Status {
        // SAFETY: no other argument.
        unsafe { (self.api().fmi2EnterContinuousTimeMode)(self.c) }
    }

    /// `fmi2CompletedIntegratorStep`: (status, enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&self) -> (fmi2Status, fmi2Boolean, fmi2Boolean) {
        let (mut event, mut terminate) = (-1, -1);
        // SAFETY: both outputs are writable.
        let s = unsafe {
            (self.api().fmi2CompletedIntegratorStep)(self.c, fmi2True, &mut event, &mut terminate)
        };
        (s, event, terminate)
    }

    pub fn set_time(&self, t: f64) -> fmi2Status {
        // SAFETY: scalars only.
        unsafe { (self.api().fmi2SetTime)(self.c, t) }
    }

    pub fn set_continuous_states(&self, x: &[f64]) -> fmi2Status {
        // SAFETY: `x` holds `x.len()` readable values.
        unsafe { (self.api().fmi2SetContinuousStates)(self.c, x.as_ptr(), x.len()) }
    }

    pub fn get_derivatives_into(&self, dx: &mut [f64]) -> fmi2Status {
        // SAFETY: `dx` holds `dx.len()` writable values.
        unsafe { (self.api().fmi2GetDerivatives)(self.c, dx.as_mut_ptr(), dx.len()) }
    }

    pub fn get_continuous_states_into(&self, x: &mut [f64]) -> fmi2Status {
        // SAFETY: `x` holds `x.len()` writable values.
        unsafe { (self.api().fmi2GetContinuousStates)(self.c, x.as_mut_ptr(), x.len()) }
    }

    pub fn get_nominals_into(&self, x: &mut [f64]) -> fmi2Status {
        // SAFETY: `x` holds `x.len()` writable values.
        unsafe { (self.api().fmi2GetNominalsOfContinuousStates)(self.c, x.as_mut_ptr(), x.len()) }
    }

    pub fn get_event_indicators_into(&self, z: &mut [f64]) -> fmi2Status {
        // SAFETY: `z` holds `z.len()` writable values.
        unsafe { (self.api().fmi2GetEventIndicators)(self.c, z.as_mut_ptr(), z.len()) }
    }

    /// The number of continuous states (the model description's Derivatives).
    pub fn nx(&self) -> usize {
        self.loaded.description.derivatives.len()
    }

    /// `fmi2GetDerivatives` (all [`nx`](Self::nx)), asserting fmi2OK.
    pub fn derivatives(&self) -> Vec<f64> {
        let mut dx = vec![f64::NAN; self.nx()];
        let s = self.get_derivatives_into(&mut dx);
        assert_eq!(s, fmi2OK, "fmi2GetDerivatives: {:?}", self.records());
        dx
    }

    /// `fmi2GetContinuousStates` (all [`nx`](Self::nx)), asserting fmi2OK.
    pub fn continuous_states(&self) -> Vec<f64> {
        let mut x = vec![f64::NAN; self.nx()];
        let s = self.get_continuous_states_into(&mut x);
        assert_eq!(s, fmi2OK, "fmi2GetContinuousStates: {:?}", self.records());
        x
    }

    /// `fmi2GetDirectionalDerivative` with the lengths of the slices
    /// (`dv_known` as long as `known`, `dv_unknown` as long as `unknown`).
    pub fn directional_derivative_into(
        &self,
        unknown: &[fmi2ValueReference],
        known: &[fmi2ValueReference],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> fmi2Status {
        assert_eq!(known.len(), dv_known.len());
        assert_eq!(unknown.len(), dv_unknown.len());
        // SAFETY: every array holds as many elements as its count says.
        unsafe {
            (self.api().fmi2GetDirectionalDerivative)(
                self.c,
                unknown.as_ptr(),
                unknown.len(),
                known.as_ptr(),
                known.len(),
                dv_known.as_ptr(),
                dv_unknown.as_mut_ptr(),
            )
        }
    }

    /// `fmi2GetDirectionalDerivative`, asserting fmi2OK.
    pub fn directional_derivative(
        &self,
        unknown: &[fmi2ValueReference],
        known: &[fmi2ValueReference],
        dv_known: &[f64],
    ) -> Vec<f64> {
        let mut out = vec![f64::NAN; unknown.len()];
        let s = self.directional_derivative_into(unknown, known, dv_known, &mut out);
        assert_eq!(
            s,
            fmi2OK,
            "fmi2GetDirectionalDerivative {unknown:?} wrt {known:?}: {:?}",
            self.records()
        );
        out
    }
}

/// Asserts that the log holds exactly one new fmi2Error message, in category
/// logStatusError, from this instance, that names `function`; clears the log.
#[track_caller]
pub fn assert_refusal_logged(fmu: &Fmu, function: &str) {
    let recs = fmu.log.take();
    let errors: Vec<_> = recs.iter().filter(|r| r.status == fmi2Error).collect();
    assert_eq!(
        errors.len(),
        1,
        "expected one fmi2Error message naming {function}, got {recs:#?}"
    );
    let r = errors[0];
    assert!(
        r.message.contains(function),
        "message {:?} does not name {function}",
        r.message
    );
    assert_eq!(r.category, "logStatusError", "{r:?}");
    assert_eq!(r.instance, fmu.name.to_str().unwrap(), "{r:?}");
}
