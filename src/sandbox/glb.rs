//! Binary glTF 2.0 (`.glb`) for every exporter (trees and terrain, skinned and morphing
//! meshes), written with `serde_json` alone so the core builds without the `gltf` crate.
//!
//! A [`GlbBuilder`] collects the binary chunk and the JSON arrays as they grow: each accessor
//! gets its own buffer view, 4-byte aligned in the one buffer, with `min`/`max` where glTF asks
//! for them (positions, animation key times). Then meshes, materials, nodes, skins and linear
//! animations refer to those by index, and [`GlbBuilder::finish`] writes the container: the
//! 12-byte header, the JSON chunk (padded with spaces) and the BIN chunk (padded with zeros).
//! [`parse`] reads a container back into its JSON and binary chunk.

use serde_json::{Map, Value, json};
use std::collections::BTreeMap;

/// An index into one of the file's arrays (accessors, meshes, nodes, ...).
pub type Index = u32;

/// What the exporters write in `asset.generator`.
pub const GENERATOR: &str = "graphics-sandbox";

const MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// The number type of an accessor's components.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ComponentType {
    U16,
    U32,
    F32,
}

impl ComponentType {
    /// glTF's code for it (`componentType`).
    pub fn code(self) -> u32 {
        match self {
            Self::U16 => 5123,
            Self::U32 => 5125,
            Self::F32 => 5126,
        }
    }

    /// Bytes per component.
    pub fn size(self) -> usize {
        match self {
            Self::U16 => 2,
            Self::U32 | Self::F32 => 4,
        }
    }
}

/// The shape of an accessor's elements.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccessorType {
    Scalar,
    Vec3,
    Vec4,
    Mat4,
}

impl AccessorType {
    /// glTF's name for it (`type`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Scalar => "SCALAR",
            Self::Vec3 => "VEC3",
            Self::Vec4 => "VEC4",
            Self::Mat4 => "MAT4",
        }
    }

    /// Components per element.
    pub fn components(self) -> usize {
        match self {
            Self::Scalar => 1,
            Self::Vec3 => 3,
            Self::Vec4 => 4,
            Self::Mat4 => 16,
        }
    }
}

/// What a buffer view feeds on the GPU (`target`); none for skins' and animations' data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// Vertex attributes.
    Vertices,
    /// Triangle indices.
    Indices,
}

impl Target {
    fn code(self) -> u32 {
        match self {
            Self::Vertices => 34962,
            Self::Indices => 34963,
        }
    }
}

/// The property an animation channel drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Property {
    Translation,
    Rotation,
    Scale,
    /// Morph target weights.
    Weights,
}

impl Property {
    fn name(self) -> &'static str {
        match self {
            Self::Translation => "translation",
            Self::Rotation => "rotation",
            Self::Scale => "scale",
            Self::Weights => "weights",
        }
    }
}

/// A metallic-roughness material with a constant colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// Linear RGBA.
    pub base_color: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
}

/// One triangle list of a mesh: attributes by glTF semantic (`POSITION`, `NORMAL`,
/// `JOINTS_0`, `WEIGHTS_0`), its indices and material, and its morph targets (each the
/// displaced attributes by semantic).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Primitive {
    pub attributes: BTreeMap<String, Index>,
    pub indices: Option<Index>,
    pub material: Option<Index>,
    pub targets: Vec<BTreeMap<String, Index>>,
}

impl Primitive {
    /// Triangles with the given attributes, indices and material.
    pub fn triangles(attributes: &[(&str, Index)], indices: Index, material: Index) -> Self {
        Self {
            attributes: attributes
                .iter()
                .map(|(k, v)| (k.to_string(), *v))
                .collect(),
            indices: Some(indices),
            material: Some(material),
            targets: Vec::new(),
        }
    }
}

/// A mesh: its primitives and, with morph targets, their default weights.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub name: String,
    pub primitives: Vec<Primitive>,
    pub weights: Option<Vec<f32>>,
}

/// A node of the scene: a transform (translation, rotation as x, y, z, w, scale), children
/// and what it shows.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Node {
    pub name: Option<String>,
    pub mesh: Option<Index>,
    pub skin: Option<Index>,
    pub children: Vec<Index>,
    pub translation: Option<[f32; 3]>,
    pub rotation: Option<[f32; 4]>,
    pub scale: Option<[f32; 3]>,
}

/// A skin: its joint nodes, their inverse bind matrices and the skeleton's root node.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skin {
    pub name: Option<String>,
    pub joints: Vec<Index>,
    pub inverse_bind_matrices: Option<Index>,
    pub skeleton: Option<Index>,
}

/// One channel of an animation: a node's property keyed at `times` (an accessor of scalars)
/// with `values` (an accessor of that property's values), interpolated linearly.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Channel {
    pub node: Index,
    pub property: Property,
    pub times: Index,
    pub values: Index,
}

/// A `.glb` file as it grows. Everything added returns its index; see the module docs.
#[derive(Debug, Default)]
pub struct GlbBuilder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
    materials: Vec<Value>,
    meshes: Vec<Value>,
    nodes: Vec<Value>,
    skins: Vec<Value>,
    animations: Vec<Value>,
}

fn push(list: &mut Vec<Value>, v: Value) -> Index {
    list.push(v);
    (list.len() - 1) as Index
}

fn bounds<const N: usize>(items: &[[f32; N]]) -> (Vec<f32>, Vec<f32>) {
    let mut lo = [f32::MAX; N];
    let mut hi = [f32::MIN; N];
    for v in items {
        for k in 0..N {
            lo[k] = lo[k].min(v[k]);
            hi[k] = hi[k].max(v[k]);
        }
    }
    (lo.to_vec(), hi.to_vec())
}

/// Floats written as their shortest decimal (`0.9`, not `0.8999999761581421`): they read back
/// as the same `f32`. Accessor bounds keep the exact value widened to `f64` instead, so that
/// readers comparing them with the data in double precision find them equal.
fn short(v: &[f32]) -> Value {
    Value::Array(
        v.iter()
            .map(|x| {
                x.to_string()
                    .parse::<f64>()
                    .map(Value::from)
                    .unwrap_or(Value::Null)
            })
            .collect(),
    )
}

fn le_bytes<const N: usize>(items: &[[f32; N]]) -> Vec<u8> {
    items
        .iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect()
}

impl GlbBuilder {
    /// An empty file: no buffer, no nodes.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends `count` elements of `ty` made of `ct` components (`bytes`, little-endian) as a
    /// buffer view, 4-byte aligned, and an accessor over it.
    fn accessor(
        &mut self,
        bytes: &[u8],
        count: usize,
        ty: AccessorType,
        ct: ComponentType,
        target: Option<Target>,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> Index {
        debug_assert_eq!(bytes.len(), count * ty.components() * ct.size());
        self.pad_bin();
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        let mut view = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
        if let Some(t) = target {
            view["target"] = json!(t.code());
        }
        let view = push(&mut self.views, view);
        let mut accessor = json!({ "bufferView": view, "componentType": ct.code(), "count": count, "type": ty.name() });
        if let Some((min, max)) = bounds {
            accessor["min"] = json!(min);
            accessor["max"] = json!(max);
        }
        push(&mut self.accessors, accessor)
    }

    fn pad_bin(&mut self) {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
    }

    /// 3-vectors of floats as vertex data, with their bounds when `bounded` (positions, which
    /// glTF requires to have them, and morph targets' position displacements).
    pub fn vec3s(&mut self, v: &[[f32; 3]], bounded: bool) -> Index {
        let b = bounded.then(|| bounds(v));
        self.accessor(
            &le_bytes(v),
            v.len(),
            AccessorType::Vec3,
            ComponentType::F32,
            Some(Target::Vertices),
            b,
        )
    }

    /// 3-vectors of floats that are not vertex data (animation translations).
    pub fn vec3_keys(&mut self, v: &[[f32; 3]]) -> Index {
        self.accessor(
            &le_bytes(v),
            v.len(),
            AccessorType::Vec3,
            ComponentType::F32,
            None,
            None,
        )
    }

    /// 4-vectors of floats: vertex data (joint weights) with `Target::Vertices`, animation
    /// values (rotations) with none.
    pub fn vec4s(&mut self, v: &[[f32; 4]], target: Option<Target>) -> Index {
        self.accessor(
            &le_bytes(v),
            v.len(),
            AccessorType::Vec4,
            ComponentType::F32,
            target,
            None,
        )
    }

    /// Four joint indices per vertex (`JOINTS_0`).
    pub fn joints(&mut self, v: &[[u16; 4]]) -> Index {
        let bytes: Vec<u8> = v.iter().flatten().flat_map(|j| j.to_le_bytes()).collect();
        self.accessor(
            &bytes,
            v.len(),
            AccessorType::Vec4,
            ComponentType::U16,
            Some(Target::Vertices),
            None,
        )
    }

    /// Plain floats (animation key times, with bounds as glTF requires; morph weights).
    pub fn scalars(&mut self, v: &[f32], bounded: bool) -> Index {
        let one: Vec<[f32; 1]> = v.iter().map(|x| [*x]).collect();
        let b = bounded.then(|| bounds(&one));
        self.accessor(
            &le_bytes(&one),
            v.len(),
            AccessorType::Scalar,
            ComponentType::F32,
            None,
            b,
        )
    }

    /// Triangle indices.
    pub fn indices(&mut self, idx: &[u32]) -> Index {
        let bytes: Vec<u8> = idx.iter().flat_map(|i| i.to_le_bytes()).collect();
        self.accessor(
            &bytes,
            idx.len(),
            AccessorType::Scalar,
            ComponentType::U32,
            Some(Target::Indices),
            None,
        )
    }

    /// 4x4 matrices, column-major (inverse bind matrices).
    pub fn mat4s(&mut self, m: &[[f32; 16]]) -> Index {
        self.accessor(
            &le_bytes(m),
            m.len(),
            AccessorType::Mat4,
            ComponentType::F32,
            None,
            None,
        )
    }

    /// Adds a material.
    pub fn material(&mut self, m: Material) -> Index {
        let pbr = json!({ "baseColorFactor": short(&m.base_color), "metallicFactor": short(&[m.metallic])[0], "roughnessFactor": short(&[m.roughness])[0] });
        // The defaults written out, as the gltf crate's writer did: opaque, one-sided, no glow.
        push(
            &mut self.materials,
            json!({ "pbrMetallicRoughness": pbr, "alphaMode": "OPAQUE", "doubleSided": false, "emissiveFactor": [0.0, 0.0, 0.0] }),
        )
    }

    /// Adds a mesh; its primitives name accessors and materials added before.
    pub fn mesh(&mut self, m: Mesh) -> Index {
        let primitives: Vec<Value> = m
            .primitives
            .into_iter()
            .map(|p| {
                let mut v = json!({ "attributes": p.attributes });
                if let Some(i) = p.indices {
                    v["indices"] = json!(i);
                }
                if let Some(i) = p.material {
                    v["material"] = json!(i);
                }
                if !p.targets.is_empty() {
                    v["targets"] = json!(p.targets);
                }
                v
            })
            .collect();
        let mut v = json!({ "name": m.name, "primitives": primitives });
        if let Some(w) = m.weights {
            v["weights"] = short(&w);
        }
        push(&mut self.meshes, v)
    }

    /// Adds a node. Children may name nodes added later.
    pub fn node(&mut self, n: Node) -> Index {
        let mut v = Map::new();
        let mut put = |k: &str, x: Value| {
            v.insert(k.into(), x);
        };
        if let Some(x) = n.name {
            put("name", json!(x));
        }
        if let Some(x) = n.mesh {
            put("mesh", json!(x));
        }
        if let Some(x) = n.skin {
            put("skin", json!(x));
        }
        if !n.children.is_empty() {
            put("children", json!(n.children));
        }
        if let Some(x) = n.translation {
            put("translation", short(&x));
        }
        if let Some(x) = n.rotation {
            put("rotation", short(&x));
        }
        if let Some(x) = n.scale {
            put("scale", short(&x));
        }
        push(&mut self.nodes, Value::Object(v))
    }

    /// Adds a skin; its joints are nodes (added before or after).
    pub fn skin(&mut self, s: Skin) -> Index {
        let mut v = json!({ "joints": s.joints });
        if let Some(x) = s.name {
            v["name"] = json!(x);
        }
        if let Some(x) = s.inverse_bind_matrices {
            v["inverseBindMatrices"] = json!(x);
        }
        if let Some(x) = s.skeleton {
            v["skeleton"] = json!(x);
        }
        push(&mut self.skins, v)
    }

    /// An animation of linear channels, one sampler each.
    pub fn animation(&mut self, name: &str, channels: &[Channel]) -> Index {
        let samplers: Vec<Value> = channels
            .iter()
            .map(|c| json!({ "input": c.times, "output": c.values, "interpolation": "LINEAR" }))
            .collect();
        let chans: Vec<Value> = channels.iter().enumerate().map(|(i, c)| json!({ "sampler": i, "target": { "node": c.node, "path": c.property.name() } })).collect();
        push(
            &mut self.animations,
            json!({ "name": name, "channels": chans, "samplers": samplers }),
        )
    }

    /// The file's bytes, with one scene of the given root nodes.
    pub fn finish(mut self, scene_nodes: &[Index]) -> Result<Vec<u8>, String> {
        self.pad_bin();
        let mut root = Map::new();
        root.insert(
            "asset".into(),
            json!({ "version": "2.0", "generator": GENERATOR }),
        );
        root.insert("scene".into(), json!(0));
        root.insert("scenes".into(), json!([{ "nodes": scene_nodes }]));
        if !self.bin.is_empty() {
            root.insert("buffers".into(), json!([{ "byteLength": self.bin.len() }]));
        }
        for (key, list) in [
            ("bufferViews", self.views),
            ("accessors", self.accessors),
            ("materials", self.materials),
            ("meshes", self.meshes),
            ("nodes", self.nodes),
            ("skins", self.skins),
            ("animations", self.animations),
        ] {
            if !list.is_empty() {
                root.insert(key.into(), Value::Array(list));
            }
        }
        let mut json_bytes = serde_json::to_vec(&Value::Object(root)).map_err(|e| e.to_string())?;
        while !json_bytes.len().is_multiple_of(4) {
            json_bytes.push(b' ');
        }
        let bin_chunk = if self.bin.is_empty() {
            0
        } else {
            8 + self.bin.len()
        };
        let total = 12 + 8 + json_bytes.len() + bin_chunk;
        let total32 = u32::try_from(total)
            .map_err(|_| format!("{total} bytes is too large for a .glb (at most 4 GiB)"))?;
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&total32.to_le_bytes());
        out.extend_from_slice(&(json_bytes.len() as u32).to_le_bytes());
        out.extend_from_slice(&CHUNK_JSON.to_le_bytes());
        out.extend_from_slice(&json_bytes);
        if !self.bin.is_empty() {
            out.extend_from_slice(&(self.bin.len() as u32).to_le_bytes());
            out.extend_from_slice(&CHUNK_BIN.to_le_bytes());
            out.extend_from_slice(&self.bin);
        }
        Ok(out)
    }
}

/// Checks a glTF file before the gltf crate (1.4) or Bevy's loader reads it: a GLB's container
/// (header, chunk types, every length) is parsed here, because the crate trusts a header's
/// length (under 12 it underflows; in a release build it asks for 4 GB); and every buffer and
/// image URI of the document must stay inside the model's own folder ([`check_uri`]), so a
/// model reads only what it was opened with (Bevy's loader would follow `../../etc/passwd`
/// through the sandbox's root asset source, and the gltf crate reads any path).
pub fn precheck_file(path: &std::path::Path) -> Result<(), String> {
    let mut head = [0u8; 4];
    let is_glb = std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
        .is_ok()
        && &head == MAGIC;
    let json = if is_glb {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        parse(&bytes)
            .map_err(|e| format!("{}: {e}", path.display()))?
            .0
    } else {
        let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        match serde_json::from_slice::<Value>(&bytes) {
            Ok(v) => v,
            // Not JSON: the reader after this says what is wrong with it.
            Err(_) => return Ok(()),
        }
    };
    check_uris(&json, path)
}

/// Every `uri` of the document's buffers and images: [`check_uri`], then (where the file is
/// there) its real path must be inside the model's real folder, so a link cannot lead out.
pub fn check_uris(json: &Value, path: &std::path::Path) -> Result<(), String> {
    let folder = path.parent().unwrap_or(std::path::Path::new("."));
    for kind in ["buffers", "images"] {
        let Some(items) = json.get(kind).and_then(Value::as_array) else {
            continue;
        };
        for (i, item) in items.iter().enumerate() {
            let Some(uri) = item.get("uri").and_then(Value::as_str) else {
                continue;
            };
            let what = format!("{} {i}", &kind[..kind.len() - 1]);
            let refuse = |why: &str| {
                format!(
                    "{}: {what} names the file \"{uri}\", {why}; a model may read only data: URIs and files in its own folder or below it",
                    path.display()
                )
            };
            let Some(relative) = check_uri(uri).map_err(refuse)? else {
                continue;
            };
            let target = folder.join(&relative);
            if let (Ok(real), Ok(real_folder)) = (target.canonicalize(), folder.canonicalize())
                && !real.starts_with(&real_folder)
            {
                return Err(refuse(
                    "which leads outside the model's folder through a link",
                ));
            }
        }
    }
    Ok(())
}

/// A glTF URI a model may use: `Ok(None)` for a data: URI, `Ok(Some(path))` for a relative
/// path (percent-decoded) that stays inside the model's folder, and an error saying why for
/// anything else: an absolute path, another scheme (`file:`, `http:`), or `..` leaving the
/// folder.
pub fn check_uri(uri: &str) -> Result<Option<std::path::PathBuf>, &'static str> {
    if uri.starts_with("data:") {
        return Ok(None);
    }
    let decoded = percent_decode(uri).ok_or("which is not valid percent-encoded UTF-8")?;
    let scheme = decoded.split_once(':').is_some_and(|(s, _)| {
        !s.is_empty()
            && s.starts_with(|c: char| c.is_ascii_alphabetic())
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
    });
    if scheme {
        return Err(
            "which is an absolute URI (a scheme or a drive) and not a file beside the model",
        );
    }
    if decoded.starts_with(['/', '\\']) {
        return Err("which is an absolute path");
    }
    if decoded.contains('\0') {
        return Err("which holds a NUL character");
    }
    let mut depth = 0usize;
    let mut path = std::path::PathBuf::new();
    for part in decoded.split(['/', '\\']) {
        match part {
            "" | "." => {}
            ".." => {
                depth = depth
                    .checked_sub(1)
                    .ok_or("which leads outside the model's folder (..)")?;
                path.pop();
            }
            name => {
                depth += 1;
                path.push(name);
            }
        }
    }
    if depth == 0 {
        return Err("which names the model's folder, not a file in it");
    }
    Ok(Some(path))
}

/// `%XX` sequences decoded (the glTF spec has URIs percent-encoded); `None` when a sequence is
/// malformed or the result is not UTF-8.
fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while let Some(&b) = bytes.get(i) {
        if b == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let text = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(text, 16).ok()?);
            i += 3;
        } else {
            out.push(b);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Splits a `.glb` file into its JSON and its binary chunk (empty when it has none), checking
/// the header, the chunk types and every length. (No indexing that could panic: the lints
/// below hold it to `get`.)
#[deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]
pub fn parse(bytes: &[u8]) -> Result<(Value, Vec<u8>), String> {
    let word = |at: usize| {
        bytes
            .get(at..at.checked_add(4)?)
            .and_then(|b| <[u8; 4]>::try_from(b).ok())
            .map(u32::from_le_bytes)
    };
    if bytes.len() < 20 || bytes.get(..4) != Some(&MAGIC[..]) {
        return Err("not a .glb file (no glTF header)".into());
    }
    if word(4) != Some(2) {
        return Err(format!("glTF version {} is not 2", word(4).unwrap_or(0)));
    }
    if word(8) != Some(bytes.len() as u32) {
        return Err(format!(
            "the header says {} bytes, the file has {}",
            word(8).unwrap_or(0),
            bytes.len()
        ));
    }
    let json_len = word(12).unwrap_or(0) as usize;
    if word(16) != Some(CHUNK_JSON) || 20 + json_len > bytes.len() {
        return Err("the first chunk is not a whole JSON chunk".into());
    }
    let json: Value = serde_json::from_slice(bytes.get(20..20 + json_len).unwrap_or_default())
        .map_err(|e| format!("the JSON chunk does not parse: {e}"))?;
    let at = 20 + json_len;
    if at == bytes.len() {
        return Ok((json, Vec::new()));
    }
    let bin_len = word(at).unwrap_or(0) as usize;
    if word(at + 4) != Some(CHUNK_BIN) || at + 8 + bin_len > bytes.len() {
        return Err("the second chunk is not a whole BIN chunk".into());
    }
    let bin = bytes
        .get(at + 8..at + 8 + bin_len)
        .ok_or("the second chunk is not a whole BIN chunk")?;
    Ok((json, bin.to_vec()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle() -> GlbBuilder {
        let mut b = GlbBuilder::new();
        let pos = b.vec3s(&[[0.0, 0.0, 0.0], [1.0, 0.0, -2.0], [0.0, 3.0, 0.0]], true);
        let nrm = b.vec3s(&[[0.0, 0.0, 1.0]; 3], false);
        let jnt = b.joints(&[[0, 1, 0, 0]; 3]);
        let idx = b.indices(&[0, 1, 2]);
        let material = b.material(Material {
            base_color: [1.0, 0.5, 0.25, 1.0],
            metallic: 0.0,
            roughness: 0.9,
        });
        let mesh = b.mesh(Mesh {
            name: "tri".into(),
            primitives: vec![Primitive::triangles(
                &[("POSITION", pos), ("NORMAL", nrm), ("JOINTS_0", jnt)],
                idx,
                material,
            )],
            weights: None,
        });
        b.node(Node {
            name: Some("tri".into()),
            mesh: Some(mesh),
            ..Default::default()
        });
        b
    }

    #[test]
    fn the_container_has_its_header_chunks_and_padding() {
        let bytes = triangle().finish(&[0]).unwrap();
        assert_eq!(&bytes[..4], b"glTF");
        assert_eq!(
            u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
            bytes.len()
        );
        assert_eq!(bytes.len() % 4, 0);
        let json_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
        assert_eq!(json_len % 4, 0);
        assert_eq!(&bytes[16..20], b"JSON");
        assert_eq!(&bytes[20 + json_len + 4..20 + json_len + 8], b"BIN\0");
        let (json, bin) = parse(&bytes).unwrap();
        assert_eq!(json["asset"]["version"], "2.0");
        assert_eq!(
            json["buffers"][0]["byteLength"].as_u64().unwrap() as usize,
            bin.len()
        );
        assert_eq!(bin.len() % 4, 0);
    }

    #[test]
    fn views_are_aligned_and_hold_exactly_their_accessors_data() {
        let mut b = triangle();
        // Key times, one more joint set and a matrix after the triangle's data.
        b.scalars(&[0.0, 0.5, 2.0], true);
        b.joints(&[[1, 2, 3, 4]]);
        b.mat4s(&[[
            1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
        ]]);
        let (json, bin) = parse(&b.finish(&[0]).unwrap()).unwrap();
        let sizes = [("SCALAR", 1), ("VEC3", 3), ("VEC4", 4), ("MAT4", 16)];
        for a in json["accessors"].as_array().unwrap() {
            let view = &json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
            let offset = view["byteOffset"].as_u64().unwrap() as usize;
            let length = view["byteLength"].as_u64().unwrap() as usize;
            assert_eq!(offset % 4, 0, "{view}");
            assert!(offset + length <= bin.len());
            let comp = if a["componentType"] == 5123 { 2 } else { 4 };
            let n = sizes.iter().find(|(t, _)| a["type"] == *t).unwrap().1;
            assert_eq!(
                length,
                a["count"].as_u64().unwrap() as usize * n * comp,
                "{a}"
            );
        }
        // Positions read back from the binary chunk, with their bounds.
        let pos = &json["accessors"][0];
        assert_eq!(pos["min"], json!([0.0, 0.0, -2.0]));
        assert_eq!(pos["max"], json!([1.0, 3.0, 0.0]));
        let y1 = f32::from_le_bytes(bin[16..20].try_into().unwrap());
        assert_eq!(y1, 0.0);
        assert_eq!(f32::from_le_bytes(bin[20..24].try_into().unwrap()), -2.0);
        let times = json["accessors"]
            .as_array()
            .unwrap()
            .iter()
            .find(|a| a["type"] == "SCALAR" && a["componentType"] == 5126)
            .unwrap();
        assert_eq!(
            (times["min"].clone(), times["max"].clone()),
            (json!([0.0]), json!([2.0]))
        );
        assert_eq!(json["bufferViews"][2]["target"], 34962);
        assert_eq!(json["bufferViews"][3]["target"], 34963);
        assert!(
            json["bufferViews"][4].get("target").is_none(),
            "animation data feeds no GPU target"
        );
    }

    #[test]
    fn skins_nodes_and_animations_refer_by_index() {
        let mut b = GlbBuilder::new();
        let ibm = b.mat4s(&[[0.0; 16]; 2]);
        let root = b.node(Node {
            name: Some("root".into()),
            children: vec![1],
            rotation: Some([0.0, 0.0, 0.0, 1.0]),
            ..Default::default()
        });
        let child = b.node(Node {
            name: Some("child".into()),
            translation: Some([0.0, 1.0, 0.0]),
            ..Default::default()
        });
        let skin = b.skin(Skin {
            name: Some("s".into()),
            joints: vec![root, child],
            inverse_bind_matrices: Some(ibm),
            skeleton: Some(root),
        });
        let times = b.scalars(&[0.0, 1.0], true);
        let values = b.vec4s(&[[0.0, 0.0, 0.0, 1.0]; 2], None);
        b.animation(
            "turn",
            &[Channel {
                node: child,
                property: Property::Rotation,
                times,
                values,
            }],
        );
        let (json, _) = parse(&b.finish(&[root]).unwrap()).unwrap();
        assert_eq!(json["nodes"][0]["children"], json!([1]));
        assert!(json["nodes"][1].get("children").is_none());
        assert_eq!(json["skins"][skin as usize]["joints"], json!([0, 1]));
        assert_eq!(json["skins"][0]["inverseBindMatrices"], 0);
        let anim = &json["animations"][0];
        assert_eq!(anim["name"], "turn");
        assert_eq!(
            anim["channels"][0]["target"],
            json!({ "node": 1, "path": "rotation" })
        );
        assert_eq!(
            anim["samplers"][0],
            json!({ "input": times, "output": values, "interpolation": "LINEAR" })
        );
        assert_eq!(json["scenes"][0]["nodes"], json!([0]));
    }

    #[test]
    fn broken_containers_are_refused_not_panicked_on() {
        let good = triangle().finish(&[0]).unwrap();
        assert!(parse(&good[..10]).is_err());
        assert!(parse(b"GLTF and then some more bytes").is_err());
        let mut short = good.clone();
        short.truncate(good.len() - 4);
        assert!(parse(&short).unwrap_err().contains("header says"));
        let mut wrong_type = good.clone();
        wrong_type[16] = b'X';
        assert!(parse(&wrong_type).is_err());
        // A file without geometry has no buffer and no BIN chunk.
        let empty = GlbBuilder::new().finish(&[]).unwrap();
        let (json, bin) = parse(&empty).unwrap();
        assert!(bin.is_empty() && json.get("buffers").is_none());
    }

    #[test]
    fn a_uri_may_name_only_data_or_a_file_in_the_models_folder() {
        use std::path::PathBuf;
        assert_eq!(
            check_uri("data:application/octet-stream;base64,AAAA"),
            Ok(None)
        );
        assert_eq!(check_uri("tri.bin"), Ok(Some(PathBuf::from("tri.bin"))));
        assert_eq!(
            check_uri("textures/../maps/a%20b.png"),
            Ok(Some(PathBuf::from("maps/a b.png")))
        );
        for bad in [
            "../../../../../../etc/passwd",
            "%2e%2e/secret.bin",
            "a/../../b.bin",
            "..\\b.bin",
            "/etc/passwd",
            "\\\\server\\share\\x.bin",
            "file:///etc/passwd",
            "http://example.invalid/x.bin",
            "C:/Windows/x.bin",
            "%zz",
            ".",
        ] {
            assert!(check_uri(bad).is_err(), "{bad} was let through");
        }
    }

    #[test]
    fn a_gltf_whose_buffer_leaves_its_folder_is_refused_naming_the_uri() {
        let dir = std::env::temp_dir().join(format!("sandbox-glb-uri-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("escape.gltf");
        let doc = r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"../../../../../../etc/passwd"}]}"#;
        std::fs::write(&file, doc).unwrap();
        let e = precheck_file(&file).unwrap_err();
        assert!(
            e.contains("buffer 0") && e.contains("../../../../../../etc/passwd"),
            "{e}"
        );
        let inside = r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"tri.bin"}],"images":[{"uri":"data:image/png;base64,AAAA"}]}"#;
        std::fs::write(&file, inside).unwrap();
        assert_eq!(precheck_file(&file), Ok(()));
        let image = r#"{"asset":{"version":"2.0"},"images":[{"uri":"/etc/hostname"}]}"#;
        std::fs::write(&file, image).unwrap();
        assert!(precheck_file(&file).unwrap_err().contains("image 0"));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
