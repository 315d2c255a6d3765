//! The FMU-state functions of both versions (`GetFMUstate`, `SetFMUstate`,
//! `FreeFMUstate` and serialization): the handles the importer holds, each
//! a boxed [`Snapshot`], and the checks that an FMU state handed back is one
//! of this FMU and could have been saved by this instance
//! ([`crate::snapshot`] holds the format and the checks of its contents).

use std::ffi::c_void;
use std::ptr;

use crate::boundary::{out, slice, slice_mut};
use crate::instance::Instance;
use crate::model::FmuModel;
use crate::simulation::{Simulation, same_time};
use crate::snapshot::{self, Snapshot};
use crate::status::{CallResult, Refusal, Status};
use crate::version::{Interface, State, Version};

/// What an FMU-state pointer (`fmi2FMUstate`, `fmi3FMUState`) points to.
type FmuState<M, V> = Snapshot<M, <V as Version>::State>;

/// Borrows an FMU state handed back by the importer, refusing a foreign one.
///
/// # Safety
/// `state` is NULL or a pointer this FMU's `GetFMUstate` or
/// `DeSerializeFMUstate` returned and `FreeFMUstate` has not freed.
unsafe fn snapshot<'a, M: FmuModel, V: Version>(
    state: *mut c_void,
    id: &[u8; 16],
) -> Result<&'a mut FmuState<M, V>, Refusal> {
    let snap = state.cast::<FmuState<M, V>>();
    if snap.is_null() {
        return Err(Refusal::error("argument FMUstate is NULL"));
    }
    if !snap.is_aligned() {
        return Err(Refusal::error("FMUstate is not an FMU state of this FMU"));
    }
    // SAFETY: the caller's contract; the tag and identity check below catches
    // states of other FMUs built on this runtime.
    let snap = unsafe { &mut *snap };
    if !snap.belongs_to(id) {
        return Err(Refusal::error("FMUstate is not an FMU state of this FMU"));
    }
    Ok(snap)
}

/// Stores `(machine, sim)` into `*state`: a new FMU state if `*state` is
/// NULL, else the one it points to.
///
/// # Safety
/// `*state` is NULL or an FMU state of this FMU (see [`snapshot()`]).
unsafe fn store<M: FmuModel, V: Version>(
    i: &Instance<M, V>,
    state: &mut *mut c_void,
    machine: V::State,
    sim: Simulation<M>,
) -> CallResult {
    if state.is_null() {
        *state = Box::into_raw(Box::new(Snapshot::new(i.id, machine, sim))).cast();
    } else {
        // SAFETY: the caller's contract.
        let snap = unsafe { snapshot::<M, V>(*state, &i.id) }?;
        (snap.state, snap.sim) = (machine, sim);
    }
    Ok(Status::Ok)
}

/// An FMU state is restored only if this instance's `GetFMUstate` could
/// have saved it: a machine state that call is allowed in, of the
/// interface this instance was instantiated for and possible with the
/// options it was instantiated with (a Co-Simulation step state means
/// nothing to Model Exchange; FMI 3.0 Event Mode needs `eventModeUsed` in
/// Co-Simulation). The simulation's own consistency is checked when it is
/// decoded ([`snapshot::decode`]); a state taken by `GetFMUstate` is
/// consistent.
fn could_have_saved<M: FmuModel, V: Version>(
    i: &Instance<M, V>,
    machine: V::State,
    sim: &Simulation<M>,
) -> Result<(), Refusal> {
    use crate::version::Call as _;
    if !machine.belongs_to(i.interface) {
        return Err(Refusal::error(format!(
            "the FMU state (state {machine}) was taken from an instance of the other interface; this one is {}",
            i.interface
        )));
    }
    if !V::GET_FMU_STATE.is_allowed_in(machine) || !V::possible(machine, i.interface, &i.importer) {
        return Err(Refusal::error(format!(
            "the FMU state's machine state {machine} is one this instance can never save \
             (GetFMUState is not allowed there, or its options exclude it)"
        )));
    }
    // Co-Simulation time only advances from the start (Model Exchange time
    // is the importer's, set freely).
    let before_start = sim.time < sim.start_time && !same_time(sim.time, sim.start_time);
    if i.interface == Interface::CoSimulation && before_start {
        return Err(Refusal::error(format!(
            "the FMU state's time {} s is before its start time {} s",
            sim.time, sim.start_time
        )));
    }
    Ok(())
}

/// `GetFMUstate`.
///
/// # Safety
/// `state` is NULL (refused) or points to NULL or to an FMU state of this FMU.
pub unsafe fn get_fmu_state<M: FmuModel, V: Version>(
    i: &mut Instance<M, V>,
    state: *mut *mut c_void,
) -> CallResult {
    // SAFETY: the caller's contract.
    let state = unsafe { out(state, "FMUstate") }?;
    let sim = i.sim.clone();
    // SAFETY: the caller's contract.
    unsafe { store(i, state, i.state, sim) }?;
    let t = i.sim.time;
    i.logger.event(|| format!("FMU state saved at t = {t} s"));
    Ok(Status::Ok)
}

/// `SetFMUstate`.
///
/// # Safety
/// `state` is NULL (refused) or an FMU state of this FMU.
pub unsafe fn set_fmu_state<M: FmuModel, V: Version>(
    i: &mut Instance<M, V>,
    state: *mut c_void,
) -> CallResult {
    // SAFETY: the caller's contract.
    let snap = unsafe { snapshot::<M, V>(state, &i.id) }?;
    could_have_saved(i, snap.state, &snap.sim)?;
    let work = i.sim.work;
    (i.state, i.sim) = (snap.state, snap.sim.clone());
    i.sim.work = work;
    let (t, s) = (i.sim.time, i.state);
    i.logger
        .event(|| format!("FMU state restored: t = {t} s, state {s}"));
    Ok(Status::Ok)
}

/// `FreeFMUstate`: frees `*state` and sets it to NULL; NULL is ignored.
///
/// # Safety
/// `state` is NULL or points to NULL or to an FMU state of this FMU.
pub unsafe fn free_fmu_state<M: FmuModel, V: Version>(
    i: &mut Instance<M, V>,
    state: *mut *mut c_void,
) -> CallResult {
    if state.is_null() {
        return Ok(Status::Ok);
    }
    // SAFETY: the caller's contract.
    let state = unsafe { out(state, "FMUstate") }?;
    if state.is_null() {
        return Ok(Status::Ok);
    }
    // SAFETY: the caller's contract; checked to be ours before it is freed.
    let snap = unsafe { snapshot::<M, V>(*state, &i.id) }?;
    // SAFETY: every FMU state is a leaked Box<FmuState<M, V>> (see `store`).
    drop(unsafe { Box::from_raw(snap as *mut FmuState<M, V>) });
    *state = ptr::null_mut();
    Ok(Status::Ok)
}

/// `SerializedFMUstateSize`.
///
/// # Safety
/// As for [`set_fmu_state`]; `size` is NULL (refused) or writable.
pub unsafe fn serialized_size<M: FmuModel, V: Version>(
    i: &mut Instance<M, V>,
    state: *mut c_void,
    size: *mut usize,
) -> CallResult {
    // SAFETY: the caller's contract.
    let (snap, size) = unsafe { (snapshot::<M, V>(state, &i.id)?, out(size, "size")?) };
    *size = snapshot::encode(snap.state, &snap.sim, &i.id).len();
    Ok(Status::Ok)
}

/// `SerializeFMUstate`.
///
/// # Safety
/// As for [`set_fmu_state`]; `data` is NULL (refused) or `size` writable bytes.
pub unsafe fn serialize<M: FmuModel, V: Version>(
    i: &mut Instance<M, V>,
    state: *mut c_void,
    data: *mut u8,
    size: usize,
) -> CallResult {
    // SAFETY: the caller's contract.
    let snap = unsafe { snapshot::<M, V>(state, &i.id) }?;
    let bytes = snapshot::encode(snap.state, &snap.sim, &i.id);
    if size < bytes.len() {
        return Err(Refusal::error(format!(
            "size {size} is smaller than the {} bytes SerializedFMUstateSize gives",
            bytes.len()
        )));
    }
    // SAFETY: the caller's contract.
    let data = unsafe { slice_mut(data, bytes.len(), "serializedState") }?;
    data.copy_from_slice(&bytes);
    let (n, t) = (bytes.len(), snap.sim.time);
    i.logger
        .event(|| format!("FMU state at t = {t} s serialized ({n} bytes)"));
    Ok(Status::Ok)
}

/// `DeSerializeFMUstate`: checks the bytes completely before anything is
/// stored; a refused blob changes nothing.
///
/// # Safety
/// `data` is NULL (refused) or `size` readable bytes; `state` as for
/// [`get_fmu_state`].
pub unsafe fn deserialize<M: FmuModel, V: Version>(
    i: &mut Instance<M, V>,
    data: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> CallResult {
    // SAFETY: the caller's contract.
    let (bytes, state) = unsafe {
        (
            slice(data, size, "serializedState")?,
            out(state, "FMUstate")?,
        )
    };
    let (machine, sim) = snapshot::decode::<M, V::State>(bytes, &i.id).map_err(Refusal::error)?;
    could_have_saved(i, machine, &sim)?;
    let t = sim.time;
    // SAFETY: the caller's contract.
    unsafe { store(i, state, machine, sim) }?;
    i.logger
        .event(|| format!("FMU state deserialized ({size} bytes, t = {t} s)"));
    Ok(Status::Ok)
}
