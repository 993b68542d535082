//! The `/particles` point cloud's packed layout (DESIGN.md §3): 7 float32 fields, then `id`
//! (uint32) and `kind` (uint8), padded to 36 bytes per point. Writer and readers take the
//! offsets from here, so they cannot disagree.

use super::messages::{numeric_type, PackedElementField};

/// Names of the float32 fields, in packing order.
pub const FLOAT_FIELDS: [&str; 7] = ["x", "y", "z", "vx", "vy", "p", "rho"];
pub const ID_OFFSET: u32 = 28;
pub const KIND_OFFSET: u32 = 32;
/// Bytes per point (padded to 4).
pub const STRIDE: u32 = 36;
/// The `kind` field's values are the particles' own kinds.
pub use crate::particles::{KIND_BOUNDARY, KIND_FLAP, KIND_FLUID};

/// The field table of the cloud.
pub fn fields() -> Vec<PackedElementField> {
    let mut f: Vec<_> = FLOAT_FIELDS
        .iter()
        .enumerate()
        .map(|(i, n)| PackedElementField {
            name: (*n).to_string(),
            offset: 4 * i as u32,
            numeric_type: numeric_type::FLOAT32,
        })
        .collect();
    f.push(PackedElementField {
        name: "id".into(),
        offset: ID_OFFSET,
        numeric_type: numeric_type::UINT32,
    });
    f.push(PackedElementField {
        name: "kind".into(),
        offset: KIND_OFFSET,
        numeric_type: numeric_type::UINT8,
    });
    f
}
