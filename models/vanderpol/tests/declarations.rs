//! The example's declarations follow both standards' rules and read the
//! model's own states and derivatives (the runtime's check).

#[test]
fn the_declarations_follow_the_standard() {
    fmu_runtime::check_declarations::<vanderpol::VanDerPol>().unwrap();
}
