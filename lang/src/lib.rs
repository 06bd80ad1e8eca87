//! dexl-lang: the dexl language front end: grammar, AST, parser, checker, diagnostics, formatter.
