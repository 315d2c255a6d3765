//! SI unit definitions that models share, each with its base-unit exponents
//! (the `BaseUnit` of both standards); a model lists the ones it uses in its
//! `ModelInfo::units` and declares its own where it needs a display unit.

use crate::{BaseUnit, UnitDefinition};

const ONE: BaseUnit = BaseUnit::ONE;

/// Builds a unit named `name` with the given exponents (the others 0).
const fn unit(name: &'static str, kg: i32, m: i32, s: i32, rad: i32) -> UnitDefinition {
    UnitDefinition::new(
        name,
        BaseUnit {
            kg,
            m,
            s,
            rad,
            ..ONE
        },
    )
}

/// The unit second.
pub const S: UnitDefinition = unit("s", 0, 0, 1, 0);
/// The unit metre.
pub const M: UnitDefinition = unit("m", 0, 1, 0, 0);
/// The unit metre per second.
pub const M_PER_S: UnitDefinition = unit("m/s", 0, 1, -1, 0);
/// The unit metre per second squared.
pub const M_PER_S2: UnitDefinition = unit("m/s2", 0, 1, -2, 0);
/// The unit radian.
pub const RAD: UnitDefinition = unit("rad", 0, 0, 0, 1);
/// The unit radian per second.
pub const RAD_PER_S: UnitDefinition = unit("rad/s", 0, 0, -1, 1);
/// The unit kilogram.
pub const KG: UnitDefinition = unit("kg", 1, 0, 0, 0);
/// The unit kilogram square metre (a moment of inertia).
pub const KG_M2: UnitDefinition = unit("kg.m2", 1, 2, 0, 0);
/// newton
pub const N: UnitDefinition = unit("N", 1, 1, -2, 0);
/// The unit newton per metre.
pub const N_PER_M: UnitDefinition = unit("N/m", 1, 0, -2, 0);
/// viscous friction, N per m/s
pub const N_S_PER_M: UnitDefinition = unit("N.s/m", 1, 0, -1, 0);
/// The unit newton per radian.
pub const N_PER_RAD: UnitDefinition = unit("N/rad", 1, 1, -2, -1);
/// The unit newton second per radian.
pub const N_S_PER_RAD: UnitDefinition = unit("N.s/rad", 1, 1, -1, -1);
