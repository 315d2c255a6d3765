//! The runtime's API is sound: safe code cannot reach the C boundary's raw
//! pointers. The functions the export macros call take them as `unsafe fn`,
//! so a crate that forbids `unsafe` cannot call them with the pointer 64;
//! everything else of the boundary is private to the runtime.
//!
//! Each case in `compile_fail/` must fail to compile with exactly the
//! message beside it (`.stderr`): the one reason it states, not any other
//! error (a wrong number of type arguments, a renamed item).

#[test]
fn the_boundary_is_not_callable_from_safe_code() {
    let cases = trybuild::TestCases::new();
    cases.compile_fail("tests/compile_fail/*.rs");
}
