//! The `/particles` point cloud's packed layout (DESIGN.md §3): 7 float32 fields, then `id`
//! (uint32) and `kind` (uint8), padded to 36 bytes per point. Writer and readers take the
//! offsets from here, so they cannot disagree.

use super::messages::{numeric_type, PackedElementField, PointCloud, Pose, Time};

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

/// The frame the cloud is drawn in: the tank's own (x along it from the hinge, y up).
pub const FRAME_ID: &str = "tank";

/// Packs points into a `foxglove.PointCloud` in this layout. Point `id` goes to record `id`, so
/// a cloud is in stable-id order however the solver has sorted its particles.
#[derive(Debug)]
pub struct Packer {
    data: Vec<u8>,
}

impl Packer {
    /// A cloud of `points` records, all zero until put.
    pub fn new(points: usize) -> Self {
        Self {
            data: vec![0; points * STRIDE as usize],
        }
    }

    /// Write record `id`: `[x, y, vx, vy, p, rho]` in SI units (z is 0 in the 2D tank), stored
    /// as float32 (the precision viewers draw with), and its `kind` ([`KIND_FLUID`],
    /// [`KIND_BOUNDARY`] or [`KIND_FLAP`]).
    pub fn put(&mut self, id: usize, [x, y, vx, vy, p, rho]: [f64; 6], kind: u8) {
        let stride = STRIDE as usize;
        let rec = &mut self.data[id * stride..(id + 1) * stride];
        for (k, v) in [x, y, 0.0, vx, vy, p, rho].iter().enumerate() {
            rec[4 * k..4 * k + 4].copy_from_slice(&(*v as f32).to_le_bytes());
        }
        let io = ID_OFFSET as usize;
        rec[io..io + 4].copy_from_slice(&(id as u32).to_le_bytes());
        rec[KIND_OFFSET as usize] = kind;
    }

    /// The message at simulated time t.
    pub fn finish(self, t: f64) -> PointCloud {
        use base64::Engine;
        PointCloud {
            timestamp: Time::from_seconds(t),
            frame_id: FRAME_ID.into(),
            pose: Pose::IDENTITY,
            point_stride: STRIDE,
            fields: fields(),
            data: base64::engine::general_purpose::STANDARD.encode(&self.data),
        }
    }
}
