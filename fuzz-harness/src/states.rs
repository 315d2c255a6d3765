//! The FMU states of the call-sequence harnesses, for both FMI versions
//! (`fmi2FMUstate` and `fmi3FMUState` are both `void *`): the slots a
//! sequence fills and frees, and the snapshots the invariants compare.

use std::ffi::c_void;
use std::fmt::Debug;
use std::ptr;

/// An FMU state of either version.
pub type State = *mut c_void;

pub const SLOTS: usize = 3;

/// The live FMU states a sequence holds, each NULL or live.
pub struct Slots(pub [State; SLOTS]);

impl Default for Slots {
    fn default() -> Slots {
        Slots([ptr::null_mut(); SLOTS])
    }
}

impl Slots {
    /// The state argument of a Serialize: slot `b % SLOTS`.
    pub fn at(&self, b: u8) -> State {
        self.0[b as usize % SLOTS]
    }
    /// The state argument of a SetFMUState: NULL (bit 7 of `b`) or slot
    /// `b % SLOTS`.
    pub fn get(&self, b: u8) -> State {
        if b & 0x80 != 0 {
            ptr::null_mut()
        } else {
            self.at(b)
        }
    }
    /// The `FMUState *` argument of a Get/Free/DeserializeFMUState: NULL
    /// (bit 7 of `b`) or slot `b % SLOTS`, valid while `self` is.
    pub fn out(&mut self, b: u8) -> *mut State {
        if b & 0x80 != 0 {
            ptr::null_mut()
        } else {
            &mut self.0[b as usize % SLOTS]
        }
    }
    /// Each slot's state serialized by `serialize`, None for an empty slot.
    pub fn bytes(&self, serialize: impl Fn(State) -> Option<Vec<u8>>) -> Vec<Option<Vec<u8>>> {
        self.0
            .iter()
            .map(|&s| (!s.is_null()).then(|| serialize(s)).flatten())
            .collect()
    }
    /// Calls `free` on each live slot (the instance's Drop).
    pub fn free_all(&mut self, mut free: impl FnMut(&mut State)) {
        for s in &mut self.0 {
            if !s.is_null() {
                free(s);
            }
        }
    }
}

/// SerializedFMUStateSize + SerializeFMUState of a live state: `size`
/// answers the size (false where refused), `write` fills the buffer (false
/// where refused); `what` names the serializing call.
pub fn serialize_with(
    size: impl FnOnce(&mut usize) -> bool,
    write: impl FnOnce(&mut [u8]) -> bool,
    what: &str,
) -> Option<Vec<u8>> {
    let mut n = usize::MAX;
    if !size(&mut n) {
        return None;
    }
    assert!(n < 1 << 20, "absurd serialized size {n}");
    let mut bytes = vec![0u8; n];
    assert!(write(&mut bytes), "{what} refused the size it gave");
    Some(bytes)
}

/// SerializedFMUStateSize + SerializeFMUState of the state a sequence
/// names (NULL or live, the calls may refuse): the status of the refused
/// size, else of the serialization, whose bytes replace `blob` where it
/// is `ok`.
pub fn serialize_into<S: PartialEq>(
    blob: &mut Vec<u8>,
    ok: S,
    size: impl FnOnce(&mut usize) -> S,
    write: impl FnOnce(&mut [u8]) -> S,
) -> S {
    let mut n = 0usize;
    let r = size(&mut n);
    if r != ok {
        return r;
    }
    assert!(n < 1 << 20, "absurd serialized size {n}");
    let mut buf = vec![0u8; n];
    let r = write(&mut buf);
    if r == ok {
        *blob = buf;
    }
    r
}

/// GetFMUState + serialize + FreeFMUState: the current state serialized,
/// or None where `get` (named `get_name`) refuses. `get` and `free` answer
/// whether the FMU said OK.
pub fn snapshot_with(
    get: impl FnOnce(&mut State) -> bool,
    serialize: impl FnOnce(State) -> Option<Vec<u8>>,
    free: impl FnOnce(&mut State) -> bool,
    get_name: &str,
) -> Option<Vec<u8>> {
    let mut st: State = ptr::null_mut();
    if !get(&mut st) {
        assert!(st.is_null(), "refused {get_name} wrote a state");
        return None;
    }
    assert!(!st.is_null());
    let bytes = serialize(st);
    assert!(
        free(&mut st),
        "freeing the state {get_name} made was refused"
    );
    assert!(st.is_null());
    Some(bytes.unwrap_or_else(|| panic!("serializing a state {get_name} just made was refused")))
}

/// Asserts each of `values` (of [`crate::OUTPUTS`]) is finite where the
/// getter `getter` answered OK or Warning (`answered`) with `status`.
pub fn assert_finite(
    what: &str,
    getter: &str,
    answered: bool,
    status: impl Debug,
    values: [f64; 5],
) {
    if answered {
        for (name, x) in crate::OUTPUTS.iter().zip(values) {
            assert!(
                x.is_finite(),
                "after {what}: {name} = {x} ({getter} {status:?})"
            );
        }
    }
}
