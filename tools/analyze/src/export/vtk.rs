//! `/particles` as a ParaView time series: one VTK XML PolyData file (`<stem>_NNNNNN.vtp`) per
//! snapshot and a collection (`<stem>.pvd`) that gives each file its simulated time.
//!
//! The XML is written here rather than with the `vtkio` crate: vtkio 0.7 is still a release
//! candidate, its default features pull C code (compression libraries) into a build that
//! otherwise needs only zstd, and what we need is one fixed, small subset of the format (points,
//! point data, vertex cells, inline binary arrays) that fits in a page and is checked against
//! Kitware's own reader (tests/python/test_exports.py).
//!
//! Format (VTK File Formats, "XML File Formats", Kitware): `format="binary"` arrays are inline
//! base64 of a UInt32 byte count followed by the little-endian values (`header_type="UInt32"`,
//! no compression). The 2D tank's points get z = 0. Each particle is also a vertex cell
//! (`Verts`: connectivity 0..N, offsets 1..N), since ParaView draws a PolyData's cells and
//! would otherwise show nothing without a Glyph filter. Point data: `vx`, `vy`, `p`, `rho`
//! (Float32, as logged), `id` (UInt32: the same particle in every snapshot) and `kind` (UInt8:
//! 0 fluid, 1 fixed boundary, 2 flap); `p` is the active scalar, so ParaView colours by pressure.

use std::fmt::Write as _;
use std::path::Path;

use base64::Engine;
use wavetank::messages::{self, numeric_type, PointCloud};

use super::{write_atomically, Written};
use crate::error::Error;
use crate::log_reader::Log;

/// The float32 fields of the cloud that become point data, in output order.
const FLOAT_POINT_DATA: [&str; 4] = ["vx", "vy", "p", "rho"];

/// One snapshot's points, decoded from the packed cloud by the offsets its field table gives.
struct Snapshot {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    /// `FLOAT_POINT_DATA` in order.
    floats: [Vec<f32>; 4],
    id: Vec<u32>,
    kind: Vec<u8>,
}

pub fn export(log: &Log, dir: &Path, stem: &str) -> Result<Vec<Written>, Error> {
    let Some(ch) = log.channel(messages::TOPIC_PARTICLES) else {
        return Ok(Vec::new());
    };
    if ch.messages.is_empty() {
        return Ok(Vec::new());
    }
    let mut pvd = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    let mut points = 0usize;
    for (i, m) in ch.messages.iter().enumerate() {
        let undecodable = |detail: String| Error::Undecodable {
            path: log.path.clone(),
            detail: format!("/particles at t = {} s: {detail}", m.t()),
        };
        let cloud: PointCloud =
            serde_json::from_slice(&m.data).map_err(|e| undecodable(e.to_string()))?;
        let snap = decode(&cloud).map_err(undecodable)?;
        points = points.max(snap.id.len());
        let name = format!("{stem}_{i:06}.vtp");
        write_atomically(&dir.join(&name), poly_data(&snap).as_bytes())?;
        let _ = writeln!(
            pvd,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>",
            m.t(),
            xml_escape(&name)
        );
    }
    pvd.push_str("  </Collection>\n</VTKFile>\n");
    let path = dir.join(format!("{stem}.pvd"));
    write_atomically(&path, pvd.as_bytes())?;
    Ok(vec![Written {
        path,
        what: format!(
            "a collection of {} .vtp snapshots, up to {points} points each",
            ch.messages.len()
        ),
    }])
}

/// The points of `cloud`, each field found by name with the type DESIGN.md §3 gives it.
fn decode(cloud: &PointCloud) -> Result<Snapshot, String> {
    let bytes = base64::engine::general_purpose::STANDARD
        .decode(&cloud.data)
        .map_err(|e| format!("data is not base64: {e}"))?;
    let stride = cloud.point_stride as usize;
    if stride == 0 || bytes.len() % stride != 0 {
        return Err(format!(
            "{} data bytes are not a multiple of point_stride {stride}",
            bytes.len()
        ));
    }
    let n = bytes.len() / stride;
    let field = |name: &str, ty: u8, size: usize| -> Result<usize, String> {
        let f = cloud
            .fields
            .iter()
            .find(|f| f.name == name)
            .ok_or_else(|| format!("the cloud has no field `{name}`"))?;
        if f.numeric_type != ty {
            return Err(format!(
                "field `{name}` has numeric type {}, expected {ty}",
                f.numeric_type
            ));
        }
        let off = f.offset as usize;
        if off + size > stride {
            return Err(format!("field `{name}` runs past point_stride {stride}"));
        }
        Ok(off)
    };
    let word = |i: usize, off: usize| -> [u8; 4] {
        let at = i * stride + off;
        bytes[at..at + 4].try_into().expect("4 bytes")
    };
    let float = |name: &str| -> Result<Vec<f32>, String> {
        let off = field(name, numeric_type::FLOAT32, 4)?;
        Ok((0..n).map(|i| f32::from_le_bytes(word(i, off))).collect())
    };
    let id_off = field("id", numeric_type::UINT32, 4)?;
    let kind_off = field("kind", numeric_type::UINT8, 1)?;
    Ok(Snapshot {
        x: float("x")?,
        y: float("y")?,
        z: float("z")?,
        floats: [
            float(FLOAT_POINT_DATA[0])?,
            float(FLOAT_POINT_DATA[1])?,
            float(FLOAT_POINT_DATA[2])?,
            float(FLOAT_POINT_DATA[3])?,
        ],
        id: (0..n)
            .map(|i| u32::from_le_bytes(word(i, id_off)))
            .collect(),
        kind: (0..n).map(|i| bytes[i * stride + kind_off]).collect(),
    })
}

/// One `.vtp` file: the points, their point data and one vertex cell per point.
fn poly_data(s: &Snapshot) -> String {
    let n = s.id.len();
    let mut xml = String::with_capacity(n * 64 + 1024);
    xml.push_str(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt32\">\n  <PolyData>\n",
    );
    let _ = writeln!(
        xml,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">"
    );
    xml.push_str("      <PointData Scalars=\"p\">\n");
    for (name, values) in FLOAT_POINT_DATA.iter().zip(&s.floats) {
        data_array(
            &mut xml,
            "Float32",
            name,
            1,
            &le_bytes(values, |v| v.to_le_bytes()),
        );
    }
    data_array(
        &mut xml,
        "UInt32",
        "id",
        1,
        &le_bytes(&s.id, |v| v.to_le_bytes()),
    );
    data_array(&mut xml, "UInt8", "kind", 1, &s.kind);
    xml.push_str("      </PointData>\n      <Points>\n");
    let xyz: Vec<f32> = (0..n).flat_map(|i| [s.x[i], s.y[i], s.z[i]]).collect();
    data_array(
        &mut xml,
        "Float32",
        "Points",
        3,
        &le_bytes(&xyz, |v| v.to_le_bytes()),
    );
    xml.push_str("      </Points>\n      <Verts>\n");
    let connectivity: Vec<i32> = (0..n as i32).collect();
    let offsets: Vec<i32> = (1..=n as i32).collect();
    data_array(
        &mut xml,
        "Int32",
        "connectivity",
        1,
        &le_bytes(&connectivity, |v| v.to_le_bytes()),
    );
    data_array(
        &mut xml,
        "Int32",
        "offsets",
        1,
        &le_bytes(&offsets, |v| v.to_le_bytes()),
    );
    xml.push_str("      </Verts>\n    </Piece>\n  </PolyData>\n</VTKFile>\n");
    xml
}

fn le_bytes<T: Copy, const N: usize>(values: &[T], to: impl Fn(T) -> [u8; N]) -> Vec<u8> {
    values.iter().flat_map(|v| to(*v)).collect()
}

/// An inline binary `DataArray`: base64 of the UInt32 byte count, then the bytes.
fn data_array(xml: &mut String, ty: &str, name: &str, components: usize, bytes: &[u8]) {
    let mut block = Vec::with_capacity(4 + bytes.len());
    block.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
    block.extend_from_slice(bytes);
    let _ = writeln!(
        xml,
        "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{components}\" format=\"binary\">{}</DataArray>",
        base64::engine::general_purpose::STANDARD.encode(block)
    );
}

/// A file name as an XML attribute value.
fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use wavetank::log::point_cloud::{Packer, KIND_BOUNDARY, KIND_FLUID};

    fn decode_array(xml: &str, name: &str) -> Vec<u8> {
        let tag = format!("Name=\"{name}\"");
        let start = xml.find(&tag).expect("array present");
        let body = &xml[start..];
        let open = body.find('>').unwrap() + 1;
        let close = body.find("</DataArray>").unwrap();
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(&body[open..close])
            .unwrap();
        let len = u32::from_le_bytes(bytes[..4].try_into().unwrap()) as usize;
        assert_eq!(len, bytes.len() - 4, "{name}: the header counts the bytes");
        bytes[4..].to_vec()
    }

    /// The arrays of a `.vtp` decode to the cloud's values, in id order, with a vertex per point.
    #[test]
    fn poly_data_holds_the_cloud_values() {
        let mut packer = Packer::new(2);
        packer.put(0, [0.1, 0.2, 0.3, -0.4, 981.5, 1000.25], KIND_FLUID);
        packer.put(1, [1.0, 0.0, 0.0, 0.0, 0.0, 1000.0], KIND_BOUNDARY);
        let snap = decode(&packer.finish(0.5)).unwrap();
        let xml = poly_data(&snap);
        assert!(xml.contains("NumberOfPoints=\"2\" NumberOfVerts=\"2\""));
        let f32s = |b: Vec<u8>| -> Vec<f32> {
            b.chunks(4)
                .map(|c| f32::from_le_bytes(c.try_into().unwrap()))
                .collect()
        };
        assert_eq!(f32s(decode_array(&xml, "p")), [981.5, 0.0]);
        assert_eq!(f32s(decode_array(&xml, "vy")), [-0.4, 0.0]);
        assert_eq!(
            f32s(decode_array(&xml, "Points")),
            [0.1, 0.2, 0.0, 1.0, 0.0, 0.0]
        );
        assert_eq!(decode_array(&xml, "kind"), [KIND_FLUID, KIND_BOUNDARY]);
        assert_eq!(decode_array(&xml, "offsets"), [1, 0, 0, 0, 2, 0, 0, 0]);
    }

    /// A cloud without a field the export needs is refused with the field's name.
    #[test]
    fn a_missing_field_is_named() {
        let mut cloud = Packer::new(1).finish(0.0);
        cloud.fields.retain(|f| f.name != "rho");
        let e = decode(&cloud).err().unwrap();
        assert!(e.contains("`rho`"), "{e}");
    }
}
