//! The input layer and the operations behind it: validation with field
//! paths, the impedance request, and property tests that no input makes
//! parsing or an operation panic, nor any extreme number a computation fail.
//! One test binary for the group.

mod design_entry_in_a_case;
mod extreme_numbers;
mod input_impedance;
mod input_proptest;
mod input_units;
mod input_validation;
mod line_request;
mod line_run;
mod measured_damper_input;
mod operations_proptest;
mod response_answer;
mod tb273_screening;
