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

/// Base64 characters per record: a record is 36 bytes, a whole number of 3-byte groups, so it
/// encodes to 48 characters on its own and the cloud's text is the records' texts end to end.
const ENCODED_STRIDE: usize = STRIDE as usize / 3 * 4;

/// Packs points into a `foxglove.PointCloud` in this layout. Point `id` goes to record `id`, so
/// a cloud is in stable-id order however the solver has sorted its particles. Each record is
/// base64-encoded as it is put, so a cloud costs its text alone (48 bytes a point), not the
/// packed bytes and their text side by side.
#[derive(Debug)]
pub struct Packer {
    text: Vec<u8>,
}

impl Packer {
    /// A cloud of `points` records, all zero until put ("A" is base64 for six zero bits).
    pub fn new(points: usize) -> Self {
        Self {
            text: vec![b'A'; points * ENCODED_STRIDE],
        }
    }

    /// Write record `id`: `[x, y, vx, vy, p, rho]` in SI units (z is 0 in the 2D tank), stored
    /// as float32 (the precision viewers draw with), and its `kind` ([`KIND_FLUID`],
    /// [`KIND_BOUNDARY`] or [`KIND_FLAP`]).
    pub fn put(&mut self, id: usize, [x, y, vx, vy, p, rho]: [f64; 6], kind: u8) {
        use base64::Engine;
        let mut rec = [0u8; STRIDE as usize];
        for (k, v) in [x, y, 0.0, vx, vy, p, rho].iter().enumerate() {
            rec[4 * k..4 * k + 4].copy_from_slice(&(*v as f32).to_le_bytes());
        }
        let io = ID_OFFSET as usize;
        rec[io..io + 4].copy_from_slice(&(id as u32).to_le_bytes());
        rec[KIND_OFFSET as usize] = kind;
        let out = &mut self.text[id * ENCODED_STRIDE..(id + 1) * ENCODED_STRIDE];
        let written = base64::engine::general_purpose::STANDARD
            .encode_slice(rec, out)
            .expect("48 characters hold a 36-byte record");
        debug_assert_eq!(written, ENCODED_STRIDE);
    }

    /// The message at simulated time t.
    pub fn finish(self, t: f64) -> PointCloud {
        PointCloud {
            timestamp: Time::from_seconds(t),
            frame_id: FRAME_ID.into(),
            pose: Pose::IDENTITY,
            point_stride: STRIDE,
            fields: fields(),
            data: String::from_utf8(self.text).expect("base64 is ASCII"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use base64::Engine;

    /// The cloud's text decodes to the layout: each point's fields at their offsets, in id
    /// order, and a point never put reads as zeros.
    #[test]
    fn packed_points_decode_at_their_offsets() {
        let mut packer = Packer::new(3);
        packer.put(2, [1.5, -0.25, 3.0, 4.0, 101325.0, 1000.5], KIND_FLAP);
        packer.put(0, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6], KIND_FLUID);
        let cloud = packer.finish(0.5);
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(&cloud.data)
            .unwrap();
        let stride = STRIDE as usize;
        assert_eq!(bytes.len(), 3 * stride);
        let f32_at = |rec: usize, off: usize| {
            let b = &bytes[rec * stride + off..rec * stride + off + 4];
            f32::from_le_bytes(b.try_into().unwrap())
        };
        let expect = [1.5, -0.25, 0.0, 3.0, 4.0, 101325.0, 1000.5];
        for (k, v) in expect.iter().enumerate() {
            assert_eq!(f32_at(2, 4 * k), *v as f32, "field {}", FLOAT_FIELDS[k]);
        }
        let id = &bytes[2 * stride + ID_OFFSET as usize..][..4];
        assert_eq!(u32::from_le_bytes(id.try_into().unwrap()), 2);
        assert_eq!(bytes[2 * stride + KIND_OFFSET as usize], KIND_FLAP);
        assert_eq!(f32_at(0, 4), 0.2);
        assert!(bytes[stride..2 * stride].iter().all(|&b| b == 0));
    }
}
