//! The interpreter's step loop allocates nothing after each move's first step
//! (issue 13): the kinematic peg-in-hole, whose free, guarded and compliant moves
//! stop on contact and force conditions, counted with the counting allocator. A
//! test binary of its own, since the allocator counts the whole process.

#[path = "../benches/common/counting_alloc.rs"]
mod counting_alloc;
#[path = "../benches/common/step_allocations.rs"]
mod step_allocations;

#[test]
fn the_step_loop_allocates_nothing_after_each_moves_first_step() {
    step_allocations::assert_none();
}
