//! FMU states of both versions: the in-memory copy behind `fmi2FMUstate` and
//! `fmi3FMUState`, and its serialized form, a versioned, position-independent
//! byte format (the same for both versions).
//!
//! ```text
//! offset  size  field
//! 0       8     magic "RSFMI2ST" (both versions; named when there was one)
//! 8       2     format version (little endian), currently 3
//! 10      16    the FMU's identity: the bytes of its GUID (FMI 2.0) or
//!               instantiation token (FMI 3.0); a state of another FMU (or of
//!               the other version) is refused
//! 26      4     payload length n (little endian)
//! 30      n     payload (below)
//! 30+n    8     FNV-1a 64 checksum of bytes 0 .. 30+n
//!
//! payload: machine state (u8), terminated (u8), stop time defined (u8),
//!          inputs changed since the last communication point (u8),
//!          time, start time, stop time, tolerance, last successful time (f64),
//!          solver kind (u8: 1 Dormand-Prince, 2 RK4, 3 Rosenbrock, 4 DOP853) and its
//!          memory: settings, step size, the controller's memory, where it
//!          stands and the continuous extension of its last step (flags as
//!          u8, numbers as f64; `solver::memory` lists the fields),
//!          variable count (u32), then for every settable variable in
//!          value-reference order: value reference (u32), type (u8: 1 Real,
//!          2 Integer), value (f64 or i32);
//!          input count (u32), then for every input its derivatives of
//!          order 1 and 2 (f64).
//! ```
//!
//! Version 1 (before the integrator stepped past communication points)
//! held no look-ahead; such a blob is refused with a message that says so.
//! Version 2 is version 3 without solver kind 4 (DOP853), and is read.
//!
//! All numbers are little endian. Nothing in it is a pointer, so a state
//! written by one process restores in another. Decoding checks every field
//! (magic, version, identity, length, checksum, the variable list, finite values,
//! the model's own parameter check) and builds a new simulation, so a bad
//! blob is refused without touching the instance.

use crate::model::{Access, FmuModel};
use crate::simulation::Simulation;
use crate::simulation::values::Scalar;
use crate::solver::Solver;
use crate::solver::memory::{Sink, Source};

/// A machine state as an FMU state stores it: one byte.
pub trait MachineCode: Copy {
    /// The value's code in the FMU-state format.
    fn code(self) -> u8;
    /// The value of a code; `None` for a code of no value.
    fn from_code(code: u8) -> Option<Self>;
    /// Whether initialization is over (the integrator is then the one the
    /// parameters select).
    fn initialized(self) -> bool;
}

const MAGIC: &[u8; 8] = b"RSFMI2ST";
const VERSION: u16 = 3;
/// The oldest version read (a subset of this one).
const OLDEST: u16 = 2;
const HEADER: usize = 8 + 2 + 16 + 4;
const CHECKSUM: usize = 8;

/// What an FMU-state pointer (`fmi2FMUstate`, `fmi3FMUState`) points to: the
/// machine state and the simulation.
pub(crate) struct Snapshot<M: FmuModel, St> {
    /// [`SNAPSHOT_TAG`]: a cheap check that a pointer handed back is ours.
    tag: u64,
    /// The GUID's (FMI 2.0) or instantiation token's (FMI 3.0) bytes.
    id: [u8; 16],
    pub state: St,
    pub sim: Simulation<M>,
}

const SNAPSHOT_TAG: u64 = u64::from_le_bytes(*b"FMUSTATE");

impl<M: FmuModel, St> Snapshot<M, St> {
    pub fn new(id: [u8; 16], state: St, sim: Simulation<M>) -> Self {
        Self {
            tag: SNAPSHOT_TAG,
            id,
            state,
            sim,
        }
    }

    /// Whether this is a state of the FMU with this identity (the bytes of
    /// its GUID or instantiation token).
    pub fn belongs_to(&self, id: &[u8; 16]) -> bool {
        self.tag == SNAPSHOT_TAG && &self.id == id
    }
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Appends little-endian fields.
struct Writer(Vec<u8>);

impl Writer {
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
}

impl Sink for Writer {
    fn f64(&mut self, v: f64) {
        Writer::f64(self, v);
    }
    fn flag(&mut self, v: bool) {
        self.u8(v as u8);
    }
}

/// Serializes a simulation in machine state `state`, for the FMU with the
/// identity `id` (the bytes of its GUID or instantiation token).
pub(crate) fn encode<M: FmuModel, St: MachineCode>(
    state: St,
    sim: &Simulation<M>,
    id: &[u8; 16],
) -> Vec<u8> {
    let mut p = Writer(Vec::with_capacity(128));
    p.u8(state.code());
    p.u8(sim.terminated as u8);
    p.u8(sim.stop_time.is_some() as u8);
    p.u8(sim.inputs_changed as u8);
    for v in [
        sim.time,
        sim.start_time,
        sim.stop_time.unwrap_or(0.0),
        sim.tolerance,
        sim.last_successful_time,
    ] {
        p.f64(v);
    }
    // The memory goes after its kind: written to a scratch buffer first.
    let (mut kind, mut memory) = (0, Writer(Vec::new()));
    sim.solver_with_extension().write(&mut kind, &mut memory);
    p.u8(kind);
    p.0.extend_from_slice(&memory.0);
    write_variables(&mut p, &sim.model);
    p.u32(sim.inputs.len() as u32);
    for d in sim.inputs.iter().flat_map(|input| input.derivatives) {
        p.f64(d);
    }
    let p = p.0;
    let mut out = Vec::with_capacity(HEADER + p.len() + CHECKSUM);
    out.extend_from_slice(MAGIC);
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(id);
    out.extend_from_slice(&(p.len() as u32).to_le_bytes());
    out.extend_from_slice(&p);
    let sum = fnv1a(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// Every settable variable: value reference, type, value.
fn write_variables<M: FmuModel>(p: &mut Writer, model: &M) {
    let settable = settable::<M>();
    p.u32(settable.clone().count() as u32);
    for (vr, access) in settable {
        p.u32(vr);
        match access {
            Access::Real { get, .. } => {
                p.u8(1);
                p.f64(get(model));
            }
            Access::Integer { get, .. } => {
                p.u8(2);
                p.0.extend_from_slice(&get(model).to_le_bytes());
            }
        }
    }
}

/// The settable variables, in value-reference order: what defines the model.
fn settable<M: FmuModel>() -> impl Iterator<Item = (u32, Access<M>)> + Clone {
    M::VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_settable_somewhere())
        .map(|(i, v)| (i as u32 + 1, v.access))
}

/// Reads fields in order, refusing to run past the end.
struct Reader<'a> {
    bytes: &'a [u8],
}

impl Reader<'_> {
    fn take<const N: usize>(&mut self) -> Result<[u8; N], String> {
        if self.bytes.len() < N {
            return Err("the serialized state is truncated".into());
        }
        let (head, rest) = self.bytes.split_at(N);
        self.bytes = rest;
        let mut out = [0; N];
        out.copy_from_slice(head);
        Ok(out)
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take::<1>()?[0])
    }
    fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.take()?))
    }
    fn i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.take()?))
    }
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        let v = f64::from_le_bytes(self.take()?);
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("the serialized state holds a non-finite {what}"))
        }
    }
    fn flag(&mut self, what: &str) -> Result<bool, String> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            other => Err(format!("the serialized state's {what} flag is {other}")),
        }
    }
}

impl Source for Reader<'_> {
    fn f64(&mut self, what: &str) -> Result<f64, String> {
        Reader::f64(self, what)
    }
    fn flag(&mut self, what: &str) -> Result<bool, String> {
        Reader::flag(self, what)
    }
}

/// The payload of a serialized state of the FMU with the identity `id`,
/// once the magic, version, identity, length and checksum are right.
fn payload<'a>(bytes: &'a [u8], id: &[u8; 16]) -> Result<&'a [u8], String> {
    if bytes.len() < HEADER + CHECKSUM {
        return Err(format!(
            "{} bytes are too few for a serialized FMU state",
            bytes.len()
        ));
    }
    if &bytes[..8] != MAGIC {
        return Err(
            "the bytes are not a serialized FMU state of this runtime (wrong magic)".into(),
        );
    }
    let version = u16::from_le_bytes([bytes[8], bytes[9]]);
    if version == 1 {
        return Err(format!(
            "serialized FMU state format version 1 is from an older release of this FMU, \
             whose integrator kept no look-ahead; this FMU reads versions {OLDEST} to {VERSION}"
        ));
    }
    if !(OLDEST..=VERSION).contains(&version) {
        return Err(format!(
            "serialized FMU state format version {version} is not supported (this FMU reads {OLDEST} to {VERSION})"
        ));
    }
    if &bytes[10..26] != id {
        return Err(
            "the serialized FMU state belongs to another FMU (GUID or instantiation token differs)"
                .into(),
        );
    }
    let n = u32::from_le_bytes([bytes[26], bytes[27], bytes[28], bytes[29]]) as usize;
    if bytes.len() != HEADER + n + CHECKSUM {
        return Err(format!(
            "the serialized FMU state is {} bytes, its header says {}",
            bytes.len(),
            HEADER + n + CHECKSUM
        ));
    }
    let (body, sum) = bytes.split_at(HEADER + n);
    let mut stored = [0; 8];
    stored.copy_from_slice(sum);
    if fnv1a(body) != u64::from_le_bytes(stored) {
        return Err("the serialized FMU state is corrupt (checksum mismatch)".into());
    }
    Ok(&body[HEADER..])
}

/// Deserializes and checks a state of the FMU with the identity `id`.
pub(crate) fn decode<M: FmuModel, St: MachineCode>(
    bytes: &[u8],
    id: &[u8; 16],
) -> Result<(St, Simulation<M>), String> {
    let mut r = Reader {
        bytes: payload(bytes, id)?,
    };
    let code = r.u8()?;
    let state = St::from_code(code)
        .ok_or_else(|| format!("the serialized state's machine state {code} is unknown"))?;
    let terminated = r.flag("terminated")?;
    let stop_defined = r.flag("stop time")?;
    let inputs_changed = r.flag("inputs changed")?;
    let mut sim = Simulation::<M>::new();
    sim.inputs_changed = inputs_changed;
    sim.time = r.f64("time")?;
    sim.start_time = r.f64("start time")?;
    let stop_time = r.f64("stop time")?;
    sim.stop_time = stop_defined.then_some(stop_time);
    sim.tolerance = r.f64("tolerance")?;
    sim.last_successful_time = r.f64("last successful time")?;
    sim.terminated = terminated;
    // What the experiment's setup accepts (it raises smaller ones).
    let tolerances = crate::simulation::MIN_TOLERANCE..1.0;
    if !tolerances.contains(&sim.tolerance) {
        return Err(format!(
            "the serialized state's tolerance {} is outside [{:e}, 1)",
            sim.tolerance,
            crate::simulation::MIN_TOLERANCE
        ));
    }
    let kind = r.u8()?;
    sim.solver = Solver::read(kind, &mut r)?;
    if let Some(stop) = sim.stop_time {
        if stop < sim.start_time {
            return Err(format!(
                "the serialized state's stop time {stop} s is before its start time {} s",
                sim.start_time
            ));
        }
    }
    integrator_at_time(&sim)?;
    read_variables(&mut r, &mut sim.model)?;
    read_inputs(&mut r, &mut sim)?;
    if !r.bytes.is_empty() {
        return Err("the serialized state has trailing bytes".into());
    }
    sim.model
        .check()
        .map_err(|e| format!("the serialized state's parameters are refused: {e}"))?;
    // After initialization the integrator is the one the parameters select
    // (for landing or for stepping across).
    let landing = sim.model.solver(sim.tolerance);
    let across = sim.model.switch_solver(sim.tolerance, true, &landing);
    if state.initialized()
        && !sim.solver.same_configuration(&landing)
        && !across.is_some_and(|s| sim.solver.same_configuration(&s))
    {
        return Err(
            "the serialized state's solver differs from the one its parameters select".into(),
        );
    }
    Ok((state, sim))
}

/// The FMU's time lies within the integrator's last step: it stands at the
/// time or ahead of it (it steps past communication points), by one step at
/// most. Written for any method through [`Solver::position`] and
/// [`Solver::last_step_size`], so a new method needs nothing here.
fn integrator_at_time<M: FmuModel>(sim: &Simulation<M>) -> Result<(), String> {
    let Some((t, _)) = sim.solver.position() else {
        return Ok(());
    };
    let step = sim.solver.last_step_size().unwrap_or(0.0);
    let at_or_after = t >= sim.time || crate::simulation::same_time(t, sim.time);
    let within = t - step <= sim.time || crate::simulation::same_time(t - step, sim.time);
    if at_or_after && within {
        Ok(())
    } else {
        Err(format!(
            "the serialized state's FMU time {} s does not lie within the integrator's last step \
             (it stands at {t} s after a step of {step} s)",
            sim.time
        ))
    }
}

fn read_variables<M: FmuModel>(r: &mut Reader, model: &mut M) -> Result<(), String> {
    let count = r.u32()? as usize;
    let expected = settable::<M>();
    if count != expected.clone().count() {
        return Err(format!(
            "the serialized state holds {count} variables, this FMU has {}",
            expected.count()
        ));
    }
    for (vr, access) in expected {
        let (got_vr, kind) = (r.u32()?, r.u8()?);
        match (access, kind) {
            (Access::Real { set: Some(set), .. }, 1) if got_vr == vr => {
                set(model, declared::<M, _>(vr, r.f64("variable value")?)?)
            }
            (Access::Integer { set: Some(set), .. }, 2) if got_vr == vr => {
                set(model, declared::<M, _>(vr, r.i32()?)?)
            }
            _ => {
                return Err(format!(
                    "the serialized state's variable list differs at value reference {got_vr}"
                ));
            }
        }
    }
    Ok(())
}

/// `value` of the variable `vr` if it is within its declared limits (the
/// checks of `Set`).
fn declared<M: FmuModel, T: Scalar>(vr: u32, value: T) -> Result<T, String> {
    match crate::declarations::variable::<M>(vr) {
        Some(v) => T::check(v, value, &M::INFO)
            .map(|()| value)
            .map_err(|e| format!("the serialized state's value is refused: {e}")),
        None => Err(format!(
            "the serialized state's value reference {vr} is unknown"
        )),
    }
}

fn read_inputs<M: FmuModel>(r: &mut Reader, sim: &mut Simulation<M>) -> Result<(), String> {
    let count = r.u32()? as usize;
    if count != sim.inputs.len() {
        return Err(format!(
            "the serialized state holds derivatives of {count} inputs, this FMU has {}",
            sim.inputs.len()
        ));
    }
    for d in sim
        .inputs
        .iter_mut()
        .flat_map(|input| input.derivatives.iter_mut())
    {
        *d = r.f64("input derivative")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::states::MachineState;
    use crate::solver::Rk4;
    use crate::test_model::Oscillator;

    const ID: [u8; 16] = [7; 16];

    fn stepping() -> Simulation<Oscillator> {
        let mut sim = Simulation::<Oscillator>::new();
        sim.model.x[1] = 2.5;
        sim.model.F = -0.75;
        sim.solver = Solver::Rk4(Rk4::new(1e-3));
        sim.time = 1.25;
        sim.inputs[0].derivatives = [0.5, -2.0];
        sim
    }

    #[test]
    fn round_trip_restores_everything() {
        let sim = stepping();
        let bytes = encode(MachineState::Instantiated, &sim, &ID);
        let (state, back) = decode::<Oscillator, MachineState>(&bytes, &ID).unwrap();
        assert_eq!(state, MachineState::Instantiated);
        assert_eq!(back.model, sim.model);
        assert_eq!(back.solver, sim.solver);
        assert_eq!(back.time.to_bits(), sim.time.to_bits());
        assert_eq!(back.inputs[0].derivatives, [0.5, -2.0]);
    }

    #[test]
    fn a_solver_that_contradicts_the_parameters_is_refused() {
        // The test model selects Dormand-Prince: after initialization an RK4
        // in the blob contradicts its parameters.
        let sim = stepping();
        let bytes = encode(MachineState::StepComplete, &sim, &ID);
        let err = decode::<Oscillator, MachineState>(&bytes, &ID)
            .err()
            .unwrap();
        assert!(err.contains("solver differs"), "{err}");
        // Before initialization the solver is only built later: no contradiction.
        let bytes = encode(MachineState::Instantiated, &sim, &ID);
        assert!(decode::<Oscillator, MachineState>(&bytes, &ID).is_ok());
    }

    #[test]
    fn another_fmus_state_is_refused() {
        let bytes = encode(MachineState::StepComplete, &stepping(), &ID);
        let err = decode::<Oscillator, MachineState>(&bytes, &[8; 16])
            .err()
            .unwrap();
        assert!(err.contains("another FMU"), "{err}");
    }
}
