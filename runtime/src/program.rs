//! The checked program: what the language front end hands to the runtime, in SI units, without source text.
