//! What an FMU loaded by either importer holds, whichever FMI version:
//! the table of its functions, its parsed model description, the
//! GUID/instantiation token as a C string and the FMU states alive. The
//! version-specific instantiation is in `LoadedFmu` and `LoadedFmu3`.

use std::ffi::CString;

use fmu_runtime::FmuModel;

use super::states::LiveStates;

/// A parsed model description, as the loaded-FMU core needs it.
pub trait Description: Sized {
    /// Parses `xml`; panics where it is not a model description.
    fn parse(xml: &str) -> Self;
    /// The model description the runtime writes for `M` (what build-fmu
    /// packages).
    fn xml_of<M: FmuModel>() -> String;
    /// What instantiation passes: the GUID (FMI 2.0) or the
    /// instantiation token (FMI 3.0).
    fn token(&self) -> &str;
    /// The value reference of the variable called `name`; panics if there
    /// is none.
    fn vr(&self, name: &str) -> u32;
}

/// An FMU as an importer has it loaded: its functions `F` and its model
/// description `D`.
pub struct Loaded<F, D> {
    pub functions: F,
    pub description: D,
    /// `description`'s token, as instantiation passes it.
    pub(crate) token: CString,
    pub(crate) states: LiveStates,
}

impl<F, D: Description> Loaded<F, D> {
    /// `functions` with the model description `xml`.
    pub fn new(functions: F, xml: &str) -> Self {
        let description = D::parse(xml);
        let token = CString::new(description.token()).expect("a GUID or token without NUL");
        Self {
            functions,
            description,
            token,
            states: LiveStates::default(),
        }
    }

    /// `functions` with the model description the runtime writes for `M`
    /// (what build-fmu packages).
    pub fn of<M: FmuModel>(functions: F) -> Self {
        Self::new(functions, &D::xml_of::<M>())
    }

    /// The value reference of the variable called `name`.
    pub fn vr(&self, name: &str) -> u32 {
        self.description.vr(name)
    }

    pub fn vrs(&self, names: &[&str]) -> Vec<u32> {
        names.iter().map(|n| self.vr(n)).collect()
    }
}
