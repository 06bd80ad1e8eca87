//! SI quantities: physical dimensions and unit conversion shared by the checker and the runtime.
