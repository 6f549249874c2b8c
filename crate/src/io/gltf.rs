//! glTF 2.0 and GLB reading, GLB (and embedded glTF) writing.
//!
//! glTF brings artist and CAD assets into the pipeline and GLB carries results to web viewers.
//! The `gltf` crate parses the JSON and the GLB container; buffers are resolved here (GLB `BIN`
//! chunk, `data:` URIs, external files through a caller-supplied resolver so the browser can
//! hand over dropped `.bin` files) and accessors are decoded here with checked arithmetic, so a
//! malformed asset gives an error instead of a panic. Every triangle primitive of the default
//! scene is taken with its node's world transform, once per node that instances its mesh.
//! Vertices are kept as stored (no welding): the mesh module welds with a tolerance on request.

use std::collections::HashMap;

use ::gltf::json;
use base64::Engine as _;
use glam::{DMat4, DQuat, DVec3};
use json::accessor::{ComponentType, Type};
use json::mesh::{Mode, Semantic};
use json::validation::Checked;

use super::attributes::MeshAttributes;
use super::error::{Location, MeshIoError};
use super::{check_faces_for_write, MAX_ELEMENTS};
use crate::mesh::PolyMesh;

/// How meshes referenced by several nodes are taken.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum GltfInstancing {
    /// Once per node that references the mesh, each with its node's transform (the scene as
    /// rendered).
    #[default]
    PerNode,
    /// Once per mesh, with the transform of the first node (depth-first) that references it:
    /// the geometry as stored, which is how `shared/meshes/MANIFEST.tsv` counts glTF assets.
    Once,
}

/// Options of the glTF reader.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GltfOptions {
    /// How instanced meshes are taken.
    pub instancing: GltfInstancing,
}

/// Supplies an external glTF buffer: given its path relative to the glTF file's folder (the
/// reader has percent-decoded and normalised the URI and refused any that leaves the folder) and
/// the byte length the document declares, the bytes (at most that many are used), or `None`.
pub type ResourceResolver<'a> = dyn Fn(&str, u64) -> Option<Vec<u8>> + 'a;

/// Reads a glTF or GLB whose buffers are all embedded (GLB `BIN` chunk or `data:` URIs).
pub fn read_gltf(name: &str, bytes: &[u8]) -> Result<PolyMesh, MeshIoError> {
    read_gltf_with_resources(name, bytes, &|_, _| None)
}

/// Reads a glTF or GLB; `resolve` supplies external buffers (see [`ResourceResolver`]; the
/// percent-decoded URI is tried first, then the URI as written).
pub fn read_gltf_with_resources(
    name: &str,
    bytes: &[u8],
    resolve: &ResourceResolver<'_>,
) -> Result<PolyMesh, MeshIoError> {
    read_gltf_with_options(name, bytes, resolve, GltfOptions::default())
}

/// Reads a glTF or GLB with explicit [`GltfOptions`]; `resolve` as for
/// [`read_gltf_with_resources`].
pub fn read_gltf_with_options(
    name: &str,
    bytes: &[u8],
    resolve: &ResourceResolver<'_>,
    options: GltfOptions,
) -> Result<PolyMesh, MeshIoError> {
    let (json_bytes, blob) = if bytes.starts_with(b"glTF") {
        split_glb(name, bytes)?
    } else {
        (bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes), None)
    };
    // The document is used as deserialised, without the crate's validation pass: every index
    // and range is checked where it is used, and slightly off-spec files still load.
    let root: json::Root = json::deserialize::from_slice(json_bytes)
        .map_err(|e| MeshIoError::gltf(name, format!("JSON: {e}")))?;
    check_required_extensions(name, &root)?;
    let mut reader = Reader {
        file: name,
        root: &root,
        blob,
        resolve,
        buffers: HashMap::new(),
        input_bytes: bytes.len(),
        emitted: 0,
        decoded: 0,
        options,
    };
    reader.read_scene()
}

/// Splits a GLB container into its JSON chunk and its BIN chunk (if any), checking every
/// length against the file (the `gltf` crate's own GLB parser can overflow on a short header).
fn split_glb<'b>(file: &str, bytes: &'b [u8]) -> Result<(&'b [u8], Option<&'b [u8]>), MeshIoError> {
    let u32_at = |at: usize| -> Option<usize> {
        let b = bytes.get(at..at + 4)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    let (Some(version), Some(length)) = (u32_at(4), u32_at(8)) else {
        return Err(MeshIoError::truncated(
            file,
            Location::Byte(bytes.len() as u64),
            "GLB header: 12 bytes needed",
        ));
    };
    if version != 2 {
        return Err(MeshIoError::unsupported(
            file,
            Location::Byte(4),
            format!("GLB version {version} (only 2)"),
        ));
    }
    if length < 12 {
        return Err(MeshIoError::header(
            file,
            Location::Byte(8),
            format!("GLB length {length} is below the header size"),
        ));
    }
    if length > bytes.len() {
        return Err(MeshIoError::truncated(
            file,
            Location::Byte(bytes.len() as u64),
            format!("GLB: header declares {length} bytes, the file has {}", bytes.len()),
        ));
    }
    let data = &bytes[..length];
    let mut at = 12usize;
    let mut json = None;
    let mut bin = None;
    while at < data.len() {
        let (Some(len), Some(ty)) =
            (u32_at(at).filter(|_| at + 8 <= data.len()), data.get(at + 4..at + 8))
        else {
            return Err(MeshIoError::truncated(
                file,
                Location::Byte(at as u64),
                "GLB chunk header: 8 bytes needed",
            ));
        };
        let start = at + 8;
        let chunk =
            start.checked_add(len).and_then(|end| data.get(start..end)).ok_or_else(|| {
                MeshIoError::truncated(
                    file,
                    Location::Byte(start as u64),
                    format!("GLB chunk of {len} bytes"),
                )
            })?;
        match ty {
            b"JSON" if json.is_none() && at == 12 => json = Some(chunk),
            _ if at == 12 => {
                return Err(MeshIoError::header(
                    file,
                    Location::Byte(16),
                    "the first GLB chunk must be JSON",
                ));
            }
            b"BIN\0" if bin.is_none() => bin = Some(chunk),
            // Unknown chunk types are skipped, as the specification asks.
            _ => {}
        }
        at = (start + len + 3) & !3;
    }
    let json =
        json.ok_or_else(|| MeshIoError::truncated(file, Location::Byte(12), "GLB: no JSON chunk"))?;
    Ok((json, bin))
}

/// Extensions the reader implements: quantized attributes decode like any integer accessor.
const IMPLEMENTED_EXTENSIONS: [&str; 1] = ["KHR_mesh_quantization"];

/// Prefixes of extensions that change only how an asset looks (materials, textures, lights,
/// metadata): the geometry reads the same without them, so requiring one is no reason to refuse.
const APPEARANCE_EXTENSION_PREFIXES: [&str; 5] =
    ["KHR_materials_", "KHR_texture_", "EXT_texture_", "KHR_lights_", "KHR_xmp"];

/// Extensions that compress a primitive or a buffer view: their data cannot be read as plain
/// accessors.
const COMPRESSION_EXTENSIONS: [&str; 3] =
    ["KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_meshopt_compression"];

/// Whether geometry can be read correctly from an asset that requires `extension`.
fn extension_supported(extension: &str) -> bool {
    IMPLEMENTED_EXTENSIONS.contains(&extension)
        || APPEARANCE_EXTENSION_PREFIXES.iter().any(|p| extension.starts_with(p))
}

/// Refuses an asset whose `extensionsRequired` lists an extension the reader cannot honour: read
/// without it, the geometry would be wrong (compressed bytes taken as coordinates, zeros).
fn check_required_extensions(file: &str, root: &json::Root) -> Result<(), MeshIoError> {
    match root.extensions_required.iter().find(|e| !extension_supported(e)) {
        Some(extension) => Err(MeshIoError::UnsupportedExtension {
            file: file.to_owned(),
            extension: extension.clone(),
            user: "the asset (extensionsRequired)".to_owned(),
        }),
        None => Ok(()),
    }
}

/// One primitive's triangles in its mesh's local frame.
struct Primitive {
    /// Mesh and primitive index, for messages.
    mesh: usize,
    index: usize,
    positions: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
}

/// How an accessor's elements lie: their count, components each, component type, whether
/// integers are normalised, and bytes per element.
#[derive(Clone, Copy)]
struct AccessorLayout {
    count: usize,
    dims: usize,
    component: ComponentType,
    normalized: bool,
    elem: usize,
}

struct Reader<'a> {
    file: &'a str,
    root: &'a json::Root,
    blob: Option<&'a [u8]>,
    resolve: &'a ResourceResolver<'a>,
    /// External and `data:` buffers, loaded when first used.
    buffers: HashMap<usize, Vec<u8>>,
    input_bytes: usize,
    /// Vertices plus corners emitted so far, against [`Reader::limit`].
    emitted: usize,
    /// Accessor components decoded so far, against the same limit.
    decoded: usize,
    options: GltfOptions,
}

impl<'a> Reader<'a> {
    fn err(&self, message: impl Into<String>) -> MeshIoError {
        MeshIoError::gltf(self.file, message)
    }

    /// The most vertices plus corners one file may produce. Instancing lets a small file
    /// describe a huge mesh; scaling the cap with the input keeps real assemblies readable
    /// while a few kilobytes cannot ask for gigabytes.
    fn limit(&self) -> usize {
        let loaded: usize = self.buffers.values().map(Vec::len).sum();
        (1usize << 22)
            .saturating_add(self.input_bytes.saturating_add(loaded).saturating_mul(256))
            .min(MAX_ELEMENTS)
    }

    fn charge(&mut self, n: usize, what: &str) -> Result<(), MeshIoError> {
        let total = self.emitted.saturating_add(n);
        if total > self.limit() {
            return Err(MeshIoError::too_large(
                self.file,
                Location::File,
                format!("{what} would take the mesh past {} vertices and corners", self.limit()),
            ));
        }
        self.emitted = total;
        Ok(())
    }

    fn read_scene(&mut self) -> Result<PolyMesh, MeshIoError> {
        let root = self.root;
        let scene =
            match root.scene {
                Some(i) => Some(root.scenes.get(i.value()).ok_or_else(|| {
                    self.err(format!("default scene {} does not exist", i.value()))
                })?),
                None => root.scenes.first(),
            };
        let roots: Vec<usize> = match scene {
            Some(scene) => scene.nodes.iter().map(|n| n.value()).collect(),
            None => {
                let mut is_child = vec![false; root.nodes.len()];
                for node in &root.nodes {
                    for c in node.children.iter().flatten() {
                        if let Some(flag) = is_child.get_mut(c.value()) {
                            *flag = true;
                        }
                    }
                }
                (0..root.nodes.len()).filter(|&i| !is_child[i]).collect()
            }
        };
        let mut out = PolyMesh::new();
        let mut cache: HashMap<usize, std::rc::Rc<Vec<Primitive>>> = HashMap::new();
        if scene.is_none() && root.nodes.is_empty() {
            // A document of meshes without nodes: take each mesh once, untransformed.
            for m in 0..root.meshes.len() {
                let prims = self.mesh_primitives(m)?;
                self.emit(&mut out, &prims, DMat4::IDENTITY, None)?;
            }
            return Ok(out);
        }
        // Depth-first in document order; a node is visited once even if the (invalid) hierarchy
        // has cycles or shared children.
        let mut visited = vec![false; root.nodes.len()];
        let mut stack: Vec<(usize, DMat4)> =
            roots.iter().rev().map(|&n| (n, DMat4::IDENTITY)).collect();
        while let Some((n, parent)) = stack.pop() {
            let node =
                root.nodes.get(n).ok_or_else(|| self.err(format!("node {n} does not exist")))?;
            if std::mem::replace(&mut visited[n], true) {
                continue;
            }
            let world = parent * local_transform(node);
            if let Some(m) = node.mesh {
                let m = m.value();
                let prims = match cache.get(&m) {
                    Some(_) if self.options.instancing == GltfInstancing::Once => {
                        std::rc::Rc::new(Vec::new())
                    }
                    Some(p) => p.clone(),
                    None => {
                        let p = std::rc::Rc::new(self.mesh_primitives(m)?);
                        cache.insert(m, p.clone());
                        p
                    }
                };
                self.emit(&mut out, &prims, world, Some(n))?;
            }
            for c in node.children.iter().flatten().rev() {
                stack.push((c.value(), world));
            }
        }
        Ok(out)
    }

    /// Appends `prims` transformed by `world`, the transform of `node` (none: a mesh without
    /// nodes).
    fn emit(
        &mut self,
        out: &mut PolyMesh,
        prims: &[Primitive],
        world: DMat4,
        node: Option<usize>,
    ) -> Result<(), MeshIoError> {
        // A mirroring transform turns counter-clockwise triangles clockwise (glTF 2.0 §3.7.4).
        let flip = world.determinant() < 0.0;
        for p in prims {
            self.charge(p.positions.len() + 3 * p.triangles.len(), "instancing")?;
            let base = out.positions.len() as u32;
            out.positions.extend(p.positions.iter().map(|&q| world.transform_point3(q)));
            // Finite positions stay finite only under a finite, moderate transform.
            if let Some(i) = out.positions[base as usize..].iter().position(|q| !q.is_finite()) {
                let q = out.positions[base as usize + i];
                let value = q.to_array().into_iter().find(|c| !c.is_finite()).unwrap_or(f64::NAN);
                let under = node.map_or(String::new(), |n| format!(" under node {n}"));
                let element = format!("mesh {} primitive {} POSITION {i}{under}", p.mesh, p.index);
                return Err(MeshIoError::non_finite(
                    self.file,
                    Location::File,
                    element,
                    value.to_string(),
                ));
            }
            for t in &p.triangles {
                let [a, b, c] = t.map(|i| base + i);
                out.push_face(&if flip { [a, c, b] } else { [a, b, c] });
            }
        }
        Ok(())
    }

    fn mesh_primitives(&mut self, m: usize) -> Result<Vec<Primitive>, MeshIoError> {
        let mesh =
            self.root.meshes.get(m).ok_or_else(|| self.err(format!("mesh {m} does not exist")))?;
        let mut prims = Vec::new();
        for (k, prim) in mesh.primitives.iter().enumerate() {
            let mode = match prim.mode {
                Checked::Valid(mode) => mode,
                Checked::Invalid => {
                    return Err(self.err(format!("mesh {m} primitive {k}: invalid mode")))
                }
            };
            if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
                continue;
            }
            let Some(pos) = prim.attributes.get(&Checked::Valid(Semantic::Positions)) else {
                continue;
            };
            self.check_compression(m, k, prim, pos.value())?;
            let what = format!("mesh {m} primitive {k} POSITION");
            let (flat, dims) = self.read_accessor(pos.value(), &what)?;
            if dims != 3 {
                return Err(self.err(format!("{what}: accessor {} is not VEC3", pos.value())));
            }
            if let Some(i) = flat.iter().position(|c| !c.is_finite()) {
                return Err(MeshIoError::non_finite(
                    self.file,
                    Location::File,
                    format!("{what} {}", i / 3),
                    flat[i].to_string(),
                ));
            }
            let positions: Vec<DVec3> =
                flat.chunks_exact(3).map(|c| DVec3::new(c[0], c[1], c[2])).collect();
            let nv = positions.len();
            let indices: Vec<u32> = match prim.indices {
                Some(acc) => {
                    let what = format!("mesh {m} primitive {k} indices");
                    let (flat, dims) = self.read_accessor(acc.value(), &what)?;
                    if dims != 1 {
                        return Err(
                            self.err(format!("{what}: accessor {} is not SCALAR", acc.value()))
                        );
                    }
                    let mut v = Vec::with_capacity(flat.len());
                    for x in flat {
                        if !(x >= 0.0 && x < nv as f64) || x.fract() != 0.0 {
                            return Err(MeshIoError::index(
                                self.file,
                                Location::File,
                                x as i64,
                                nv,
                            ));
                        }
                        v.push(x as u32);
                    }
                    v
                }
                None => (0..nv as u32).collect(),
            };
            let triangles: Vec<[u32; 3]> = match mode {
                Mode::Triangles => indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
                Mode::TriangleStrip => indices
                    .windows(3)
                    .enumerate()
                    .map(|(i, w)| if i % 2 == 0 { [w[0], w[1], w[2]] } else { [w[0], w[2], w[1]] })
                    .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
                    .collect(),
                _ => match indices.split_first() {
                    Some((&hub, rest)) => rest
                        .windows(2)
                        .map(|w| [w[0], w[1], hub])
                        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
                        .collect(),
                    None => Vec::new(),
                },
            };
            prims.push(Primitive { mesh: m, index: k, positions, triangles });
        }
        Ok(prims)
    }

    /// Refuses primitive `k` of mesh `m` when it is compressed (Draco) and its POSITION accessor
    /// (`position`) has no uncompressed fallback: such an accessor has no buffer view, and would
    /// read as zeros.
    fn check_compression(
        &self,
        m: usize,
        k: usize,
        prim: &json::mesh::Primitive,
        position: usize,
    ) -> Result<(), MeshIoError> {
        let Some(extensions) = &prim.extensions else { return Ok(()) };
        let Some(extension) =
            COMPRESSION_EXTENSIONS.iter().find(|e| extensions.others.contains_key(**e))
        else {
            return Ok(());
        };
        let fallback = self
            .root
            .accessors
            .get(position)
            .is_some_and(|a| a.buffer_view.is_some() || a.sparse.is_some());
        if fallback {
            return Ok(());
        }
        Err(MeshIoError::UnsupportedExtension {
            file: self.file.to_owned(),
            extension: (*extension).to_owned(),
            user: format!("mesh {m} primitive {k}"),
        })
    }

    /// Refuses buffer view `v` when it is meshopt-compressed and its buffer is only a placeholder
    /// (`"fallback": true`): the bytes there are not the data.
    fn check_view_compression(
        &self,
        v: usize,
        view: &json::buffer::View,
    ) -> Result<(), MeshIoError> {
        let Some(extensions) = &view.extensions else { return Ok(()) };
        let Some(extension) =
            COMPRESSION_EXTENSIONS.iter().find(|e| extensions.others.contains_key(**e))
        else {
            return Ok(());
        };
        let buffer_extensions =
            self.root.buffers.get(view.buffer.value()).and_then(|b| b.extensions.as_ref());
        let placeholder = buffer_extensions.is_some_and(|e| {
            let fallback = |x: &&str| {
                e.others
                    .get(*x)
                    .and_then(|o| o.get("fallback"))
                    .and_then(serde_json::Value::as_bool)
            };
            COMPRESSION_EXTENSIONS.iter().any(|x| fallback(x) == Some(true))
        });
        if !placeholder {
            return Ok(());
        }
        Err(MeshIoError::UnsupportedExtension {
            file: self.file.to_owned(),
            extension: (*extension).to_owned(),
            user: format!("buffer view {v}"),
        })
    }

    /// The bytes of buffer `b`, loading it on first use.
    fn load_buffer(&mut self, b: usize) -> Result<(), MeshIoError> {
        if self.buffers.contains_key(&b) {
            return Ok(());
        }
        let buffer = self
            .root
            .buffers
            .get(b)
            .ok_or_else(|| self.err(format!("buffer {b} does not exist")))?;
        let declared = buffer.byte_length.0;
        let data = match buffer.uri.as_deref() {
            None => self
                .blob
                .ok_or_else(|| {
                    self.err(format!("buffer {b} has no URI and the file has no GLB BIN chunk"))
                })?
                .to_vec(),
            Some(uri) => match uri.strip_prefix("data:") {
                Some(rest) => decode_data_uri(rest).ok_or_else(|| {
                    MeshIoError::unsupported(
                        self.file,
                        Location::File,
                        format!("buffer {b}: data URI that is not base64"),
                    )
                })?,
                None if uri.contains("://") => {
                    return Err(MeshIoError::unsupported(
                        self.file,
                        Location::File,
                        format!("buffer {b}: URI {uri:?}"),
                    ));
                }
                None => self.external_buffer(uri, declared)?,
            },
        };
        if (data.len() as u64) < declared {
            return Err(self
                .err(format!("buffer {b} declares {declared} bytes, {} are present", data.len())));
        }
        self.buffers.insert(b, data);
        Ok(())
    }

    /// An external buffer from the resolver: the URI percent-decoded, then as written, each
    /// normalised inside the glTF's folder; one that leaves the folder is never asked for.
    fn external_buffer(&self, uri: &str, declared: u64) -> Result<Vec<u8>, MeshIoError> {
        let decoded = folder_relative(&percent_decode(uri)).ok_or_else(|| {
            MeshIoError::ResourceOutsideFolder { file: self.file.to_owned(), uri: uri.to_owned() }
        })?;
        (self.resolve)(&decoded, declared)
            .or_else(|| {
                folder_relative(uri)
                    .filter(|raw| *raw != decoded)
                    .and_then(|raw| (self.resolve)(&raw, declared))
            })
            .ok_or_else(|| MeshIoError::MissingResource {
                file: self.file.to_owned(),
                uri: uri.to_owned(),
            })
    }

    /// The bytes of buffer view `v`, bounds-checked against its buffer.
    fn view(&mut self, v: usize, what: &str) -> Result<(&[u8], Option<usize>), MeshIoError> {
        let view = self
            .root
            .buffer_views
            .get(v)
            .ok_or_else(|| self.err(format!("{what}: buffer view {v} does not exist")))?;
        self.check_view_compression(v, view)?;
        let b = view.buffer.value();
        self.load_buffer(b)?;
        let data = self.buffers.get(&b).map(Vec::as_slice).unwrap_or(&[]);
        let declared = self.root.buffers.get(b).map_or(0, |buf| buf.byte_length.0);
        let start = view.byte_offset.map_or(0, |o| o.0);
        let end = start.checked_add(view.byte_length.0);
        match end {
            Some(end) if end <= declared && end <= data.len() as u64 => {
                Ok((&data[start as usize..end as usize], view.byte_stride.map(|s| s.0).filter(|&s| s > 0)))
            }
            _ => Err(MeshIoError::gltf(
                self.file,
                format!("{what}: buffer view {v} (bytes {start}+{}) reaches past buffer {b} ({declared} bytes)", view.byte_length.0),
            )),
        }
    }

    /// Decodes accessor `a` into f64 components (normalised integers mapped to [0, 1] or
    /// [-1, 1]); returns the flat values and the number of components per element.
    fn read_accessor(&mut self, a: usize, what: &str) -> Result<(Vec<f64>, usize), MeshIoError> {
        let file = self.file;
        let acc = self
            .root
            .accessors
            .get(a)
            .ok_or_else(|| self.err(format!("{what}: accessor {a} does not exist")))?;
        let (Checked::Valid(ty), Checked::Valid(ct)) = (acc.type_, acc.component_type) else {
            return Err(
                self.err(format!("{what}: accessor {a} has an invalid type or component type"))
            );
        };
        let dims = match ty {
            Type::Scalar => 1,
            Type::Vec2 => 2,
            Type::Vec3 => 3,
            Type::Vec4 => 4,
            Type::Mat2 | Type::Mat3 | Type::Mat4 => {
                return Err(self.err(format!("{what}: accessor {a} is a matrix")));
            }
        };
        let ct = ct.0;
        let normalized = acc.normalized;
        let elem = ct.size() * dims;
        let count = usize::try_from(acc.count.0).unwrap_or(usize::MAX);
        let total = count
            .checked_mul(dims)
            .filter(|&n| self.decoded.saturating_add(n) <= self.limit())
            .ok_or_else(|| {
                MeshIoError::too_large(
                    file,
                    Location::File,
                    format!("{what}: accessor {a} has {count} elements"),
                )
            })?;
        self.decoded += total;
        let mut out = Vec::new();
        match acc.buffer_view {
            Some(v) => {
                let offset = acc.byte_offset.map_or(0, |o| o.0);
                let (data, stride) = self.view(v.value(), what)?;
                let stride = stride.unwrap_or(elem) as u64;
                if stride < elem as u64 {
                    return Err(MeshIoError::gltf(
                        file,
                        format!("{what}: stride {stride} is below the element size {elem}"),
                    ));
                }
                if count > 0 {
                    let end = (count as u64 - 1)
                        .checked_mul(stride)
                        .and_then(|x| x.checked_add(offset))
                        .and_then(|x| x.checked_add(elem as u64));
                    if end.is_none_or(|end| end > data.len() as u64) {
                        return Err(MeshIoError::gltf(
                            file,
                            format!("{what}: accessor {a} ({count} elements from byte {offset}) reaches past its buffer view ({} bytes)", data.len()),
                        ));
                    }
                }
                out.reserve(total);
                for k in 0..count as u64 {
                    let at = (offset + k * stride) as usize;
                    let item = data.get(at..at + elem).unwrap_or(&[]);
                    for c in item.chunks_exact(ct.size()) {
                        out.push(decode(ct, normalized, c));
                    }
                }
            }
            None => out.resize(total, 0.0),
        }
        if out.len() != total {
            return Err(self.err(format!("{what}: accessor {a} could not be read")));
        }
        if let Some(sparse) = &acc.sparse {
            let layout = AccessorLayout { count, dims, component: ct, normalized, elem };
            self.apply_sparse(sparse, &layout, what, &mut out)?;
        }
        Ok((out, dims))
    }

    /// Writes the sparse substitutions of an accessor (indices and values in their own buffer
    /// views) over its dense values `out`.
    fn apply_sparse(
        &mut self,
        sparse: &json::accessor::sparse::Sparse,
        layout: &AccessorLayout,
        what: &str,
        out: &mut [f64],
    ) -> Result<(), MeshIoError> {
        let file = self.file;
        let AccessorLayout { count, dims, component: ct, normalized, elem } = *layout;
        let n = usize::try_from(sparse.count.0).unwrap_or(usize::MAX);
        let index_type = match sparse.indices.component_type {
            Checked::Valid(t) => t.0,
            Checked::Invalid => {
                return Err(self.err(format!("{what}: sparse indices have an invalid type")))
            }
        };
        let isize_ = index_type.size();
        let (idata, _) = self.view(sparse.indices.buffer_view.value(), what)?;
        let ioff = sparse.indices.byte_offset.0;
        let ibytes = idata
            .get(ioff as usize..)
            .and_then(|d| d.get(..n.checked_mul(isize_)?))
            .ok_or_else(|| {
                MeshIoError::gltf(
                    file,
                    format!("{what}: sparse indices reach past their buffer view"),
                )
            })?
            .to_vec();
        let (vdata, _) = self.view(sparse.values.buffer_view.value(), what)?;
        let voff = sparse.values.byte_offset.0;
        let vbytes = vdata
            .get(voff as usize..)
            .and_then(|d| d.get(..n.checked_mul(elem)?))
            .ok_or_else(|| {
                MeshIoError::gltf(
                    file,
                    format!("{what}: sparse values reach past their buffer view"),
                )
            })?;
        for (i, value) in ibytes.chunks_exact(isize_).zip(vbytes.chunks_exact(elem)) {
            let target = decode(index_type, false, i);
            if !(target >= 0.0 && target < count as f64) {
                return Err(self.err(format!(
                    "{what}: sparse index {target} out of range ({count} elements)"
                )));
            }
            let base = target as usize * dims;
            for (c, bytes) in value.chunks_exact(ct.size()).enumerate() {
                if let Some(slot) = out.get_mut(base + c) {
                    *slot = decode(ct, normalized, bytes);
                }
            }
        }
        Ok(())
    }
}

fn decode(ct: ComponentType, normalized: bool, b: &[u8]) -> f64 {
    let byte = |i: usize| b.get(i).copied().unwrap_or(0);
    match ct {
        ComponentType::I8 => {
            let v = f64::from(byte(0) as i8);
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U8 => {
            let v = f64::from(byte(0));
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        ComponentType::I16 => {
            let v = f64::from(i16::from_le_bytes([byte(0), byte(1)]));
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        ComponentType::U16 => {
            let v = f64::from(u16::from_le_bytes([byte(0), byte(1)]));
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
        ComponentType::U32 => f64::from(u32::from_le_bytes([byte(0), byte(1), byte(2), byte(3)])),
        ComponentType::F32 => f64::from(f32::from_le_bytes([byte(0), byte(1), byte(2), byte(3)])),
    }
}

fn local_transform(node: &json::Node) -> DMat4 {
    if let Some(m) = node.matrix {
        return DMat4::from_cols_array(&m.map(f64::from));
    }
    let t = node.translation.map_or(DVec3::ZERO, |t| DVec3::from_array(t.map(f64::from)));
    let s = node.scale.map_or(DVec3::ONE, |s| DVec3::from_array(s.map(f64::from)));
    let r = node.rotation.map_or(DQuat::IDENTITY, |q| {
        let q = DQuat::from_array(q.0.map(f64::from));
        // Exporters round quaternions; a zero or broken one means "no rotation".
        let len = q.length();
        if len.is_finite() && len > 0.0 {
            q / len
        } else {
            DQuat::IDENTITY
        }
    });
    DMat4::from_scale_rotation_translation(s, r, t)
}

/// Decodes the part of a `data:` URI after the scheme; `None` when it is not base64.
fn decode_data_uri(rest: &str) -> Option<Vec<u8>> {
    let (header, payload) = rest.split_once(',')?;
    if !header.ends_with(";base64") {
        return None;
    }
    let engine = base64::engine::GeneralPurpose::new(
        &base64::alphabet::STANDARD,
        base64::engine::GeneralPurposeConfig::new()
            .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
    );
    let compact: Vec<u8> = payload.bytes().filter(|b| !b.is_ascii_whitespace()).collect();
    engine.decode(compact).ok()
}

/// The path a relative URI names inside the glTF file's folder, `/`-separated with `.` and `..`
/// resolved; `None` when it leaves the folder: absolute (`/x`, `C:x`, `\\host`), `..` past the
/// folder, the folder itself, or a NUL byte. Backslashes count as separators, as Windows reads them.
fn folder_relative(uri: &str) -> Option<String> {
    let uri = uri.replace('\\', "/");
    if uri.starts_with('/') || uri.contains('\0') {
        return None;
    }
    let mut parts: Vec<&str> = Vec::new();
    for part in uri.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                parts.pop()?;
            }
            name => parts.push(name),
        }
    }
    // A drive prefix is refused where it ends up, not only where it was written: `.//z:/x`
    // normalises to `z:/x`, which Windows joins as an absolute path (found by fuzzing).
    let drive = |part: &str| {
        let b = part.as_bytes();
        b.len() >= 2 && b[0].is_ascii_alphabetic() && b[1] == b':'
    };
    match parts.first() {
        None => None,
        Some(&first) if drive(first) => None,
        Some(_) => Some(parts.join("/")),
    }
}

/// `%XX` decoding of a relative URI (`my%20part.bin`); malformed escapes stay as written.
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%' {
            if let (Some(h), Some(l)) =
                (b.get(i + 1).and_then(|&c| hex(c)), b.get(i + 2).and_then(|&c| hex(c)))
            {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8(out).unwrap_or_else(|_| uri.to_owned())
}

/// Geometry laid out for a glTF buffer: positions, optional colours, triangle indices.
struct Payload {
    bin: Vec<u8>,
    json: serde_json::Value,
}

const ARRAY_BUFFER: u32 = 34962;
const ELEMENT_ARRAY_BUFFER: u32 = 34963;

/// Turns the binary buffer into a `data:` URI for embedded `.gltf` output.
type UriEncoder<'f> = &'f dyn Fn(&[u8]) -> String;

fn build(
    name: &str,
    mesh: &PolyMesh,
    attributes: &MeshAttributes,
    uri: Option<UriEncoder<'_>>,
) -> Result<Payload, MeshIoError> {
    check_faces_for_write(name, mesh)?;
    attributes.validate(name, mesh)?;
    let corners = Corners::of(name, mesh, attributes)?;
    let mut doc = serde_json::json!({
        "asset": { "version": "2.0", "generator": "squadgen" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [{}],
    });
    if corners.positions.is_empty() || corners.indices.is_empty() {
        // Nothing to draw: a valid document with an empty node.
        return Ok(Payload { bin: Vec::new(), json: doc });
    }
    let packed = corners.pack();
    let mut buffer = serde_json::json!({ "byteLength": packed.bin.len() });
    if let Some(uri) = uri {
        buffer["uri"] = serde_json::json!(uri(&packed.bin));
    }
    doc["nodes"] = serde_json::json!([{ "mesh": 0 }]);
    doc["meshes"] = serde_json::json!([{ "primitives": [{ "attributes": packed.attributes, "indices": 1, "mode": 4 }] }]);
    doc["buffers"] = serde_json::json!([buffer]);
    doc["bufferViews"] = serde_json::Value::Array(packed.views);
    doc["accessors"] = serde_json::Value::Array(packed.accessors);
    Ok(Payload { bin: packed.bin, json: doc })
}

/// The triangles to write: f32 positions, optional colours, fan-triangulated indices.
struct Corners {
    positions: Vec<[f32; 3]>,
    colors: Vec<[u8; 3]>,
    indices: Vec<u32>,
}

/// The binary buffer and the JSON that describes it.
struct Packed {
    bin: Vec<u8>,
    views: Vec<serde_json::Value>,
    accessors: Vec<serde_json::Value>,
    /// The primitive's `attributes` object.
    attributes: serde_json::Value,
}

impl Corners {
    /// Face colours need their own corners; vertex colours (if given) take precedence.
    fn of(name: &str, mesh: &PolyMesh, attributes: &MeshAttributes) -> Result<Self, MeshIoError> {
        let to_f32 = |v: usize| -> Result<[f32; 3], MeshIoError> {
            let p = mesh.positions[v];
            let q = p.as_vec3().to_array();
            if q.iter().all(|c| c.is_finite()) {
                Ok(q)
            } else {
                Err(MeshIoError::invalid_mesh(
                    name,
                    format!("vertex {v} at {p} is not finite as f32"),
                ))
            }
        };
        let mut out = Corners { positions: Vec::new(), colors: Vec::new(), indices: Vec::new() };
        match (&attributes.vertex_colors, &attributes.face_colors) {
            (None, Some(face_colors)) => {
                for (f, face) in mesh.faces().enumerate() {
                    if face.len() < 3 {
                        continue;
                    }
                    let base = out.positions.len() as u32;
                    for &v in face {
                        out.positions.push(to_f32(v as usize)?);
                        out.colors.push(face_colors.get(f).copied().unwrap_or([255; 3]));
                    }
                    for i in 1..face.len() as u32 - 1 {
                        out.indices.extend_from_slice(&[base, base + i, base + i + 1]);
                    }
                }
            }
            (vertex_colors, _) => {
                for v in 0..mesh.num_vertices() {
                    out.positions.push(to_f32(v)?);
                }
                if let Some(c) = vertex_colors {
                    out.colors.clone_from(c);
                }
                for face in mesh.faces() {
                    for i in 1..face.len().saturating_sub(1) {
                        out.indices.extend_from_slice(&[face[0], face[i], face[i + 1]]);
                    }
                }
            }
        }
        Ok(out)
    }

    /// Lays the corners out in one buffer: positions (with their bounds, which glTF requires),
    /// indices, then colours.
    fn pack(&self) -> Packed {
        let mut bin: Vec<u8> =
            Vec::with_capacity(self.positions.len() * 16 + self.indices.len() * 4);
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in &self.positions {
            for i in 0..3 {
                lo[i] = lo[i].min(p[i]);
                hi[i] = hi[i].max(p[i]);
                bin.extend_from_slice(&p[i].to_le_bytes());
            }
        }
        let pos_len = bin.len();
        let idx_off = bin.len();
        for i in &self.indices {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        let idx_len = bin.len() - idx_off;
        let mut views = vec![
            serde_json::json!({ "buffer": 0, "byteOffset": 0, "byteLength": pos_len, "target": ARRAY_BUFFER }),
            serde_json::json!({ "buffer": 0, "byteOffset": idx_off, "byteLength": idx_len, "target": ELEMENT_ARRAY_BUFFER }),
        ];
        let mut accessors = vec![
            serde_json::json!({ "bufferView": 0, "componentType": 5126, "count": self.positions.len(), "type": "VEC3",
                                "min": lo, "max": hi }),
            serde_json::json!({ "bufferView": 1, "componentType": 5125, "count": self.indices.len(), "type": "SCALAR" }),
        ];
        let mut attributes = serde_json::json!({ "POSITION": 0 });
        if !self.colors.is_empty() {
            // Vertex attribute elements must be 4-byte aligned: RGB bytes with a stride of 4.
            let col_off = bin.len();
            for c in &self.colors {
                bin.extend_from_slice(c);
                bin.push(0);
            }
            views.push(serde_json::json!({ "buffer": 0, "byteOffset": col_off, "byteLength": bin.len() - col_off,
                                           "byteStride": 4, "target": ARRAY_BUFFER }));
            accessors.push(
                serde_json::json!({ "bufferView": 2, "componentType": 5121, "normalized": true,
                                               "count": self.colors.len(), "type": "VEC3" }),
            );
            attributes["COLOR_0"] = serde_json::json!(2);
        }
        Packed { bin, views, accessors, attributes }
    }
}

/// Writes a GLB: faces fan-triangulated, positions as f32, `COLOR_0` (normalised u8) from the
/// vertex colours, or from the face colours with corners split per face.
pub fn write_glb(
    name: &str,
    mesh: &PolyMesh,
    attributes: &MeshAttributes,
) -> Result<Vec<u8>, MeshIoError> {
    let payload = build(name, mesh, attributes, None)?;
    let mut json = serde_json::to_vec(&payload.json)
        .map_err(|e| MeshIoError::invalid_mesh(name, e.to_string()))?;
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let mut bin = payload.bin;
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let total = u32::try_from(total)
        .map_err(|_| MeshIoError::invalid_mesh(name, "GLB larger than 4 GiB"))?;
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total.to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    Ok(out)
}

/// Writes a self-contained `.gltf` (JSON with the buffer as a base64 `data:` URI); same
/// content as [`write_glb`].
pub fn write_gltf_embedded(
    name: &str,
    mesh: &PolyMesh,
    attributes: &MeshAttributes,
) -> Result<Vec<u8>, MeshIoError> {
    let to_uri = |bin: &[u8]| {
        format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(bin)
        )
    };
    let payload = build(name, mesh, attributes, Some(&to_uri))?;
    serde_json::to_vec_pretty(&payload.json)
        .map_err(|e| MeshIoError::invalid_mesh(name, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn quad_mesh() -> PolyMesh {
        let p = vec![
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::Y,
            DVec3::new(0.5, 2.0, 0.0),
        ];
        PolyMesh::from_faces(p, [vec![0u32, 1, 2, 3], vec![3, 2, 4]])
    }

    #[test]
    fn glb_round_trip_and_validates_with_gltf_crate() {
        let m = quad_mesh();
        let a = MeshAttributes {
            vertex_colors: Some(vec![[255, 0, 0], [0, 255, 0], [0, 0, 255], [1, 2, 3], [9, 9, 9]]),
            ..Default::default()
        };
        let glb = write_glb("q.glb", &m, &a).unwrap();
        // The gltf crate validates the document and decodes it with its own reader.
        let g = ::gltf::Gltf::from_slice(&glb).unwrap();
        let blob = g.blob.clone().unwrap();
        let prim = g.document.meshes().next().unwrap().primitives().next().unwrap();
        let reader = prim.reader(|_| Some(&blob));
        let pos: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        assert_eq!(pos.len(), 5);
        let idx: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        assert_eq!(idx, vec![0, 1, 2, 0, 2, 3, 3, 2, 4]);
        let col: Vec<[u8; 4]> = reader.read_colors(0).unwrap().into_rgba_u8().collect();
        assert_eq!(col[2], [0, 0, 255, 255]);
        let acc = g.document.accessors().next().unwrap();
        assert_eq!(acc.min().unwrap(), serde_json::json!([0.0, 0.0, 0.0]));
        assert_eq!(acc.max().unwrap(), serde_json::json!([1.0, 2.0, 0.0]));
        // Read back with our reader: same vertices, triangulated faces.
        let back = read_gltf("q.glb", &glb).unwrap();
        assert_eq!(back.positions, m.positions);
        assert_eq!(back, m.triangulated().0.to_poly());
        // Triangle meshes round-trip exactly.
        let tri = back.clone();
        assert_eq!(
            read_gltf("t.glb", &write_glb("t.glb", &tri, &MeshAttributes::default()).unwrap())
                .unwrap(),
            tri
        );
    }

    #[test]
    fn face_colours_split_corners_and_embedded_gltf_reads_back() {
        let m = quad_mesh();
        let a = MeshAttributes {
            face_colors: Some(vec![[10, 20, 30], [40, 50, 60]]),
            ..Default::default()
        };
        let glb = write_glb("f.glb", &m, &a).unwrap();
        let back = read_gltf("f.glb", &glb).unwrap();
        assert_eq!(back.num_vertices(), 7);
        assert_eq!(back.num_faces(), 3);
        let text = write_gltf_embedded("f.gltf", &m, &a).unwrap();
        ::gltf::Gltf::from_slice(&text).unwrap();
        assert_eq!(read_gltf("f.gltf", &text).unwrap(), back);
    }

    #[test]
    fn empty_mesh_writes_a_valid_document() {
        let glb = write_glb("e.glb", &PolyMesh::new(), &MeshAttributes::default()).unwrap();
        ::gltf::Gltf::from_slice(&glb).unwrap();
        assert_eq!(read_gltf("e.glb", &glb).unwrap().num_vertices(), 0);
    }

    fn doc_with(nodes: &str, scene: &str, buffer_uri: &str) -> String {
        // One triangle: 3 positions (36 bytes) + 3 u16 indices (6 bytes, padded to 8).
        format!(
            r#"{{"asset":{{"version":"2.0"}},{scene}"nodes":{nodes},
            "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
            "buffers":[{{"byteLength":44,"uri":"{buffer_uri}"}}],
            "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
            "accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}},
                         {{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}]}}"#
        )
    }

    fn triangle_bin() -> Vec<u8> {
        let mut b = Vec::new();
        for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for i in [0u16, 1, 2, 0] {
            b.extend_from_slice(&i.to_le_bytes());
        }
        b
    }

    #[test]
    fn resource_uris_stay_inside_the_folder() {
        assert_eq!(folder_relative("a/./b/../c.bin").as_deref(), Some("a/c.bin"));
        assert_eq!(folder_relative("sub\\x.bin").as_deref(), Some("sub/x.bin"));
        for uri in [
            "../x.bin",
            "a/../../x.bin",
            "/etc/passwd",
            "C:x.bin",
            "\\\\host\\x",
            ".",
            "a/..",
            "x\0.bin",
            ".//z:/j//",
            "a/../C:x.bin",
        ] {
            assert_eq!(folder_relative(uri), None, "{uri}");
        }
        // The reader refuses before asking the resolver, also when the escape is percent-encoded.
        let bin = triangle_bin();
        let asked = std::cell::Cell::new(0);
        let resolve = |_: &str, _: u64| {
            asked.set(asked.get() + 1);
            Some(bin.clone())
        };
        for uri in
            ["../x.bin", "%2e%2e/x.bin", "%2E%2E%2Fx.bin", "/dev/zero", "sub/%2e%2e/%2e%2e/x.bin"]
        {
            let doc = doc_with(r#"[{"mesh":0}]"#, "", uri);
            let e = read_gltf_with_resources("s.gltf", doc.as_bytes(), &resolve).unwrap_err();
            assert!(
                matches!(&e, MeshIoError::ResourceOutsideFolder { uri: u, .. } if u == uri),
                "{uri}: {e}"
            );
            assert!(e.to_string().contains("outside the folder"), "{e}");
        }
        assert_eq!(asked.get(), 0);
        // The resolver is told the declared length.
        let doc = doc_with(r#"[{"mesh":0}]"#, "", "sub/../t.bin");
        let resolve = |uri: &str, max: u64| (uri == "t.bin" && max == 44).then(|| bin.clone());
        assert_eq!(
            read_gltf_with_resources("s.gltf", doc.as_bytes(), &resolve).unwrap().num_faces(),
            1
        );
    }

    #[test]
    fn node_transforms_instancing_and_resources() {
        let nodes = r#"[{"children":[1,2],"translation":[10,0,0]},{"mesh":0,"scale":[2,2,2]},
                        {"mesh":0,"matrix":[-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1]}]"#;
        let doc = doc_with(nodes, r#""scene":0,"scenes":[{"nodes":[0]}],"#, "tri%20angle.bin");
        let bin = triangle_bin();
        let resolve = |uri: &str, _: u64| (uri == "tri angle.bin").then(|| bin.clone());
        let once = GltfOptions { instancing: GltfInstancing::Once };
        let m = read_gltf_with_options("s.gltf", doc.as_bytes(), &resolve, once).unwrap();
        assert_eq!(m.num_vertices(), 3);
        assert_eq!(m.positions[1], DVec3::new(12.0, 0.0, 0.0));
        let m = read_gltf_with_resources("s.gltf", doc.as_bytes(), &resolve).unwrap();
        assert_eq!(m.num_vertices(), 6);
        assert_eq!(m.num_faces(), 2);
        assert_eq!(m.positions[1], DVec3::new(12.0, 0.0, 0.0));
        assert_eq!(m.positions[4], DVec3::new(9.0, 0.0, 5.0));
        // The mirrored instance has its winding flipped.
        assert_eq!(m.face(1), &[3, 5, 4]);
        let e = read_gltf("s.gltf", doc.as_bytes()).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::MissingResource { uri, .. } if uri == "tri%20angle.bin"),
            "{e}"
        );
        // Data URI, no scene: root nodes are taken.
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin)
        );
        let doc = doc_with(r#"[{"mesh":0}]"#, "", &uri);
        assert_eq!(read_gltf("d.gltf", doc.as_bytes()).unwrap().num_faces(), 1);
    }

    #[test]
    fn strips_fans_and_non_indexed() {
        let mut b = Vec::new();
        for v in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        let uri = format!(
            "data:application/gltf-buffer;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&b)
        );
        for (mode, faces) in [
            (5, vec![[0u32, 1, 2], [1, 3, 2]]),
            (6, vec![[1, 2, 0], [2, 3, 0]]),
            (4, vec![[0, 1, 2]]),
        ] {
            let doc = format!(
                r#"{{"asset":{{"version":"2.0"}},"nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"mode":{mode}}}]}}],
                "buffers":[{{"byteLength":48,"uri":"{uri}"}}],"bufferViews":[{{"buffer":0,"byteLength":48}}],
                "accessors":[{{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3"}}]}}"#
            );
            let m = read_gltf("m.gltf", doc.as_bytes()).unwrap();
            assert_eq!(
                m.faces().map(|f| [f[0], f[1], f[2]]).collect::<Vec<_>>(),
                faces,
                "mode {mode}"
            );
        }
    }

    #[test]
    fn malformed_assets_give_typed_errors() {
        let e = read_gltf("x.glb", b"glTF\x02\0\0\0\x10\0\0\0").unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { at: Location::Byte(12), .. }), "{e}");
        assert!(
            e.to_string().starts_with("x.glb: byte 12: truncated GLB: header declares 16 bytes"),
            "{e}"
        );
        // Declared length below the header size (overflows the gltf crate's own parser).
        let e = read_gltf("x.glb", b"glTF\x02\0\0\0\x04\0\0\0").unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { .. } | MeshIoError::Header { .. }), "{e}");
        let e = read_gltf("x.glb", b"glTF\x01\0\0\0\x0c\0\0\0").unwrap_err();
        assert!(matches!(e, MeshIoError::Unsupported { at: Location::Byte(4), .. }), "{e}");
        let e = read_gltf("x.glb", b"glTF\x02\0\0\0\x20\0\0\0\x0c\0\0\0JSON{}").unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { .. }), "{e}");
        let e = read_gltf("x.glb", b"glTF\x02\0\0\0\x1c\0\0\0\x08\0\0\0BIN\0abcdefgh").unwrap_err();
        assert!(matches!(e, MeshIoError::Header { at: Location::Byte(16), .. }), "{e}");
        let e = read_gltf("x.glb", b"glTF\x02\0\0\0\x1c\0\0\0\x08\0\0\0JSON{}      ").unwrap_err();
        assert!(matches!(e, MeshIoError::Gltf { .. }), "{e}");
        assert!(e.to_string().starts_with("x.glb: invalid glTF: JSON"), "{e}");
        let e = read_gltf("x.gltf", b"{ not json").unwrap_err();
        assert!(matches!(e, MeshIoError::Gltf { .. }), "{e}");
        let bin = triangle_bin();
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin[..20])
        );
        let doc = doc_with(r#"[{"mesh":0}]"#, "", &uri);
        let e = read_gltf("x.gltf", doc.as_bytes()).unwrap_err();
        assert!(matches!(e, MeshIoError::Gltf { .. }), "{e}");
        // Index past the positions.
        let mut bad = bin.clone();
        bad[38..40].copy_from_slice(&7u16.to_le_bytes());
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bad)
        );
        let doc = doc_with(r#"[{"mesh":0}]"#, "", &uri);
        let e = read_gltf("x.gltf", doc.as_bytes()).unwrap_err();
        assert!(matches!(e, MeshIoError::IndexOutOfRange { index: 7, vertices: 3, .. }), "{e}");
        let doc = doc_with(r#"[{"mesh":0}]"#, "", "http://example.invalid/a.bin");
        let e = read_gltf("x.gltf", doc.as_bytes()).unwrap_err();
        assert!(matches!(e, MeshIoError::Unsupported { .. }), "{e}");
        // A cyclic hierarchy terminates.
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin)
        );
        let doc = doc_with(
            r#"[{"mesh":0,"children":[1]},{"children":[0]}]"#,
            r#""scene":0,"scenes":[{"nodes":[0]}],"#,
            &uri,
        );
        assert_eq!(read_gltf("c.gltf", doc.as_bytes()).unwrap().num_faces(), 1);
    }

    /// [`doc_with`] for one node and an embedded buffer of `bin`, edited by `edit`.
    fn edited_doc(bin: &[u8], edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(bin)
        );
        let mut doc: serde_json::Value =
            serde_json::from_str(&doc_with(r#"[{"mesh":0}]"#, "", &uri)).unwrap();
        edit(&mut doc);
        serde_json::to_vec(&doc).unwrap()
    }

    #[test]
    fn non_finite_positions_name_the_accessor_element() {
        for value in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut bin = triangle_bin();
            // The z of the third position.
            bin[32..36].copy_from_slice(&value.to_le_bytes());
            let e = read_gltf("n.gltf", &edited_doc(&bin, |_| {})).unwrap_err();
            assert!(
                matches!(&e, MeshIoError::NonFiniteCoordinate { at: Location::File, element, value: v, .. }
                    if element == "mesh 0 primitive 0 POSITION 2" && *v == f64::from(value).to_string()),
                "{value}: {e}"
            );
        }
        // A translation beyond the f32 range (1e39 reads as infinity) moves finite positions to
        // infinity.
        let doc = edited_doc(&triangle_bin(), |d| {
            d["nodes"][0]["translation"] = serde_json::json!([1e39, 0, 0])
        });
        let e = read_gltf("t.gltf", &doc).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::NonFiniteCoordinate { element, .. } if element == "mesh 0 primitive 0 POSITION 0 under node 0"),
            "{e}"
        );
    }

    #[test]
    fn unsupported_required_extensions_are_named() {
        let bin = triangle_bin();
        let required = |names: &[&str]| {
            let names = names.to_vec();
            read_gltf(
                "r.gltf",
                &edited_doc(&bin, |d| d["extensionsRequired"] = serde_json::json!(names)),
            )
        };
        for ext in
            ["KHR_draco_mesh_compression", "EXT_meshopt_compression", "EXT_mesh_gpu_instancing"]
        {
            let e = required(&["KHR_materials_unlit", ext]).unwrap_err();
            assert!(
                matches!(&e, MeshIoError::UnsupportedExtension { extension, user, .. }
                    if extension == ext && user == "the asset (extensionsRequired)"),
                "{ext}: {e}"
            );
            assert!(e.to_string().contains(ext), "{e}");
        }
        // Quantized attributes are implemented; materials and textures do not change geometry.
        assert_eq!(
            required(&["KHR_mesh_quantization", "KHR_materials_unlit", "KHR_texture_transform"])
                .unwrap()
                .num_faces(),
            1
        );
    }

    #[test]
    fn compressed_primitives_without_fallback_are_refused() {
        let bin = triangle_bin();
        let draco = serde_json::json!({ "KHR_draco_mesh_compression": { "bufferView": 0, "attributes": { "POSITION": 0 } } });
        // Used but not required, POSITION without a buffer view: it would read as three zeros.
        let doc = edited_doc(&bin, |d| {
            d["extensionsUsed"] = serde_json::json!(["KHR_draco_mesh_compression"]);
            d["meshes"][0]["primitives"][0]["extensions"] = draco.clone();
            d["accessors"][0].as_object_mut().unwrap().remove("bufferView");
        });
        let e = read_gltf("d.gltf", &doc).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::UnsupportedExtension { extension, user, .. }
                if extension == "KHR_draco_mesh_compression" && user == "mesh 0 primitive 0"),
            "{e}"
        );
        // With an uncompressed fallback the plain accessors are read.
        let doc =
            edited_doc(&bin, |d| d["meshes"][0]["primitives"][0]["extensions"] = draco.clone());
        assert_eq!(read_gltf("d.gltf", &doc).unwrap().positions[1], DVec3::X);
        // A meshopt view over a placeholder buffer holds no plain data.
        let doc = edited_doc(&bin, |d| {
            d["bufferViews"][0]["extensions"] =
                serde_json::json!({ "EXT_meshopt_compression": { "buffer": 0, "byteLength": 36 } });
            d["buffers"][0]["extensions"] =
                serde_json::json!({ "EXT_meshopt_compression": { "fallback": true } });
        });
        let e = read_gltf("m.gltf", &doc).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::UnsupportedExtension { extension, user, .. }
                if extension == "EXT_meshopt_compression" && user == "buffer view 0"),
            "{e}"
        );
    }

    #[test]
    fn writer_rejects_non_finite_positions() {
        let m = PolyMesh::from_faces(
            vec![DVec3::ZERO, DVec3::X, DVec3::new(1e300, 0.0, 0.0)],
            [[0u32, 1, 2]],
        );
        assert!(matches!(
            write_glb("o.glb", &m, &MeshAttributes::default()),
            Err(MeshIoError::InvalidMesh { .. })
        ));
    }
}
