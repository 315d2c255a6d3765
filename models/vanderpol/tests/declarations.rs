//! The example's declarations follow both standards' rules and read the
//! model's own states and derivatives (the runtime's check), and the
//! derivative variables (`V::derivative`) are the equations, written here
//! again.

use fmu_runtime::{Access, FmuModel};
use nalgebra::Vector2;
use vanderpol::VanDerPol;

#[test]
fn the_declarations_follow_the_standard() {
    fmu_runtime::check_declarations::<VanDerPol>().unwrap();
}

/// The value of the variable called `name`.
fn read(model: &VanDerPol, name: &str) -> f64 {
    let v = VanDerPol::VARIABLES.iter().find(|v| v.meta.name == name);
    match v.map(|v| v.access) {
        Some(Access::Real { get, .. }) => get(model),
        _ => panic!("no Real variable {name}"),
    }
}

#[test]
fn the_derivative_variables_are_the_van_der_pol_equations() {
    let mut model = VanDerPol::new();
    let (x0, x1) = (0.5, -1.25);
    model.set_states(&Vector2::new(x0, x1));
    let mu = read(&model, "mu");
    assert_eq!(read(&model, "der(x0)"), x1);
    assert_eq!(read(&model, "der(x1)"), mu * (1.0 - x0 * x0) * x1 - x0);
}
