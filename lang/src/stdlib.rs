//! The stdlib shipped inside the binary (`include_str!`): hands of the papers
//! (the Karlsruhe paper §7 Karlsruhe, Murray 1989 App. A.3 Styx, Barkat & Lallemand 1994 §4 Barkat) and
//! example objects of every analytic shape, so `use hand karlsruhe` works from
//! any directory.

/// (directory, name, text) of every stdlib file.
pub const FILES: &[(&str, &str, &str)] = &[
    (
        "hands",
        "karlsruhe",
        include_str!("../../stdlib/hands/karlsruhe.dex"),
    ),
    ("hands", "styx", include_str!("../../stdlib/hands/styx.dex")),
    (
        "hands",
        "barkat",
        include_str!("../../stdlib/hands/barkat.dex"),
    ),
    (
        "shapes",
        "sphere",
        include_str!("../../stdlib/shapes/sphere.dex"),
    ),
    (
        "shapes",
        "cylinder",
        include_str!("../../stdlib/shapes/cylinder.dex"),
    ),
    (
        "shapes",
        "ellipsoid",
        include_str!("../../stdlib/shapes/ellipsoid.dex"),
    ),
    ("shapes", "box", include_str!("../../stdlib/shapes/box.dex")),
    (
        "shapes",
        "plane",
        include_str!("../../stdlib/shapes/plane.dex"),
    ),
    (
        "shapes",
        "cone",
        include_str!("../../stdlib/shapes/cone.dex"),
    ),
    (
        "shapes",
        "torus",
        include_str!("../../stdlib/shapes/torus.dex"),
    ),
    (
        "shapes",
        "plate_with_hole",
        include_str!("../../stdlib/shapes/plate_with_hole.dex"),
    ),
];

/// The text of `dir/name.dex`.
pub fn file(dir: &str, name: &str) -> Option<&'static str> {
    FILES
        .iter()
        .find(|(d, n, _)| *d == dir && *n == name)
        .map(|(_, _, t)| *t)
}

/// The names available in `dir`.
pub fn names(dir: &str) -> Vec<&'static str> {
    FILES
        .iter()
        .filter(|(d, _, _)| *d == dir)
        .map(|(_, n, _)| *n)
        .collect()
}
