//! Stanford PLY reading (ascii, binary little and big endian) and binary writing.
//!
//! PLY is how the pipeline stores meshes together with per-element fields: later stages write
//! cross-field data and chart colours as vertex and face properties and read them back with
//! [`read_ply_with_attributes`]. The reader accepts every scalar type of the format for any
//! property, skips elements and properties it does not use (lists included), and checks
//! declared counts against the bytes present before allocating anything.

use std::fmt::Write as _;

use super::attributes::MeshAttributes;
use super::error::{Location, MeshIoError};
use super::text::{self, parse_f64, show, Tokens};
use super::{check_faces_for_write, exceeds_element_limit, MAX_ELEMENTS};
use crate::mesh::PolyMesh;
use glam::DVec3;

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &[u8]) -> Option<Self> {
        Some(match name {
            b"char" | b"int8" => Scalar::I8,
            b"uchar" | b"uint8" => Scalar::U8,
            b"short" | b"int16" => Scalar::I16,
            b"ushort" | b"uint16" => Scalar::U16,
            b"int" | b"int32" => Scalar::I32,
            b"uint" | b"uint32" => Scalar::U32,
            b"float" | b"float32" => Scalar::F32,
            b"double" | b"float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_int(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug)]
struct Property {
    name: String,
    kind: Kind,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: u64,
    props: Vec<Property>,
    line: usize,
}

impl Element {
    /// The fewest bytes one instance takes in a binary body (lists may be empty).
    fn min_binary_size(&self) -> usize {
        self.props
            .iter()
            .map(|p| match p.kind {
                Kind::Scalar(s) => s.size(),
                Kind::List { count, .. } => count.size(),
            })
            .sum()
    }

    fn find(&self, name: &str) -> Option<usize> {
        self.props.iter().position(|p| p.name == name)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encoding {
    Ascii,
    BinaryLe,
    BinaryBe,
}

struct Header {
    encoding: Encoding,
    elements: Vec<Element>,
    /// Byte offset of the body.
    data_start: usize,
    /// Line on which the body starts (for ascii bodies).
    data_line: usize,
}

fn parse_header(file: &str, bytes: &[u8]) -> Result<Header, MeshIoError> {
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut offset = 0usize;
    for (line_no, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line_no = line_no + 1;
        let at = Location::Line(line_no);
        let line = raw.strip_suffix(b"\r").unwrap_or(raw);
        offset += raw.len() + 1;
        if line_no == 1 {
            if line.trim_ascii_end() != b"ply" {
                return Err(MeshIoError::header(
                    file,
                    at,
                    "missing \"ply\" magic on the first line",
                ));
            }
            continue;
        }
        let mut words = text::words(line);
        let Some(keyword) = words.next() else { continue };
        match keyword {
            b"format" => {
                let kind = words.next().unwrap_or(b"");
                encoding = Some(match kind {
                    b"ascii" => Encoding::Ascii,
                    b"binary_little_endian" => Encoding::BinaryLe,
                    b"binary_big_endian" => Encoding::BinaryBe,
                    other => {
                        return Err(MeshIoError::unsupported(
                            file,
                            at,
                            format!("PLY format {:?}", show(other)),
                        ));
                    }
                });
            }
            b"comment" | b"obj_info" => {}
            b"element" => {
                let (Some(name), Some(count)) = (words.next(), words.next()) else {
                    return Err(MeshIoError::header(file, at, "element needs a name and a count"));
                };
                let count = text::parse_i64(count).and_then(|c| u64::try_from(c).ok()).ok_or_else(
                    || {
                        MeshIoError::header(
                            file,
                            at,
                            format!("bad element count {:?}", show(count)),
                        )
                    },
                )?;
                elements.push(Element {
                    name: String::from_utf8_lossy(name).into_owned(),
                    count,
                    props: Vec::new(),
                    line: line_no,
                });
            }
            b"property" => {
                let element = elements
                    .last_mut()
                    .ok_or_else(|| MeshIoError::header(file, at, "property before any element"))?;
                let ty_word = words.next().unwrap_or(b"");
                let bad_type = |w: &[u8]| {
                    MeshIoError::header(file, at, format!("unknown property type {:?}", show(w)))
                };
                let kind = if ty_word == b"list" {
                    let c = words.next().unwrap_or(b"");
                    let count = Scalar::parse(c).ok_or_else(|| bad_type(c))?;
                    let i = words.next().unwrap_or(b"");
                    let item = Scalar::parse(i).ok_or_else(|| bad_type(i))?;
                    if !count.is_int() {
                        return Err(MeshIoError::header(
                            file,
                            at,
                            "list count type must be an integer type",
                        ));
                    }
                    Kind::List { count, item }
                } else {
                    Kind::Scalar(Scalar::parse(ty_word).ok_or_else(|| bad_type(ty_word))?)
                };
                let name = words
                    .next()
                    .ok_or_else(|| MeshIoError::header(file, at, "property without a name"))?;
                element
                    .props
                    .push(Property { name: String::from_utf8_lossy(name).into_owned(), kind });
            }
            b"end_header" => {
                let encoding = encoding.ok_or_else(|| {
                    MeshIoError::header(file, at, "no format line before end_header")
                })?;
                return Ok(Header {
                    encoding,
                    elements,
                    data_start: offset.min(bytes.len()),
                    data_line: line_no + 1,
                });
            }
            other => {
                return Err(MeshIoError::header(
                    file,
                    at,
                    format!("unknown header keyword {:?}", show(other)),
                ));
            }
        }
    }
    Err(MeshIoError::truncated(
        file,
        Location::Line(bytes.split(|&b| b == b'\n').count()),
        "PLY header: no end_header",
    ))
}

/// Which value is being read: one property of one row of an element.
#[derive(Clone, Copy)]
struct Slot<'e> {
    element: &'e Element,
    row: u64,
    property: &'e Property,
}

impl Slot<'_> {
    /// The slot in words, for messages.
    fn describe(&self) -> String {
        format!(
            "property {:?} of {} {} of {}",
            self.property.name, self.element.name, self.row, self.element.count
        )
    }

    /// The error of a row that ends before this slot's value.
    fn missing(&self, file: &str, at: Location) -> MeshIoError {
        MeshIoError::MissingValue {
            file: file.to_owned(),
            at,
            element: self.element.name.clone(),
            row: self.row,
            property: self.property.name.clone(),
        }
    }
}

/// The body of a PLY file, read value by value.
enum Body<'a> {
    /// Ascii rows: one element instance per line.
    Ascii {
        tokens: Tokens<'a>,
        /// The line of the current row, once its first value is read.
        row_line: Option<usize>,
        /// The last token read, to quote it in messages.
        last: &'a [u8],
    },
    Binary {
        data: &'a [u8],
        pos: usize,
        base: usize,
        big: bool,
    },
}

impl<'a> Body<'a> {
    /// The body of `data`, the bytes after the header.
    fn new(header: &Header, data: &'a [u8]) -> Self {
        match header.encoding {
            Encoding::Ascii => Body::Ascii {
                tokens: Tokens::new(data, header.data_line, None),
                row_line: None,
                last: b"",
            },
            Encoding::BinaryLe | Encoding::BinaryBe => Body::Binary {
                data,
                pos: 0,
                base: header.data_start,
                big: header.encoding == Encoding::BinaryBe,
            },
        }
    }

    fn location(&self) -> Location {
        match self {
            Body::Ascii { tokens, .. } => Location::Line(tokens.line()),
            Body::Binary { pos, base, .. } => Location::Byte((base + pos) as u64),
        }
    }

    fn remaining(&self) -> usize {
        match self {
            Body::Ascii { tokens, .. } => tokens.remaining(),
            Body::Binary { data, pos, .. } => data.len().saturating_sub(*pos),
        }
    }

    /// Starts a row: in ascii its values must all lie on the line of its first value.
    fn start_row(&mut self) {
        if let Body::Ascii { row_line, .. } = self {
            *row_line = None;
        }
    }

    /// Ends the row `row` of `element`: an ascii line holding more values than the element's
    /// properties is an error, since the extra values cannot belong to any property.
    fn end_row(&self, file: &str, element: &Element, row: u64) -> Result<(), MeshIoError> {
        let Body::Ascii { tokens, row_line: Some(row_line), .. } = self else { return Ok(()) };
        match tokens.clone().next_token() {
            Some((t, line)) if line == *row_line => Err(MeshIoError::syntax(
                file,
                Location::Line(line),
                format!(
                    "{} {row} has more values than its properties (from {:?} on)",
                    element.name,
                    show(t)
                ),
            )),
            _ => Ok(()),
        }
    }

    /// Reads one value of type `ty`; every PLY scalar is exact in an f64.
    fn read(&mut self, file: &str, ty: Scalar, slot: Slot<'_>) -> Result<f64, MeshIoError> {
        self.read_at(file, ty, slot).map(|(value, _)| value)
    }

    /// [`Self::read`], also returning where the value is (its line, or its first byte).
    fn read_at(
        &mut self,
        file: &str,
        ty: Scalar,
        slot: Slot<'_>,
    ) -> Result<(f64, Location), MeshIoError> {
        match self {
            Body::Ascii { tokens, row_line, last } => {
                let mut peek = tokens.clone();
                let next =
                    peek.next_token().filter(|&(_, line)| row_line.is_none_or(|row| row == line));
                let Some((token, line)) = next else {
                    return Err(
                        slot.missing(file, Location::Line(row_line.unwrap_or(tokens.line())))
                    );
                };
                (*tokens, *row_line, *last) = (peek, Some(line), token);
                let at = Location::Line(line);
                let value = parse_f64(token).ok_or_else(|| {
                    MeshIoError::syntax(
                        file,
                        at,
                        format!("bad number {:?} in {}", show(token), slot.describe()),
                    )
                })?;
                Ok((value, at))
            }
            Body::Binary { data, pos, base, big } => {
                let at = Location::Byte((*base + *pos) as u64);
                let size = ty.size();
                let Some(b) = data.get(*pos..*pos + size) else {
                    return Err(slot.missing(file, at));
                };
                *pos += size;
                let mut a = [0u8; 8];
                a[..size].copy_from_slice(b);
                if *big {
                    a[..size].reverse();
                }
                let value = match ty {
                    Scalar::I8 => f64::from(a[0] as i8),
                    Scalar::U8 => f64::from(a[0]),
                    Scalar::I16 => f64::from(i16::from_le_bytes([a[0], a[1]])),
                    Scalar::U16 => f64::from(u16::from_le_bytes([a[0], a[1]])),
                    Scalar::I32 => f64::from(i32::from_le_bytes([a[0], a[1], a[2], a[3]])),
                    Scalar::U32 => f64::from(u32::from_le_bytes([a[0], a[1], a[2], a[3]])),
                    Scalar::F32 => f64::from(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
                    Scalar::F64 => f64::from_le_bytes(a),
                };
                Ok((value, at))
            }
        }
    }

    /// The value just read as the file has it: the token (ascii) or the decoded number.
    fn shown(&self, value: f64) -> String {
        match self {
            Body::Ascii { last, .. } => show(last),
            Body::Binary { .. } => value.to_string(),
        }
    }
}

/// What a vertex property is used for.
#[derive(Clone, Copy)]
enum VertexRole {
    Coord(usize),
    Color(usize),
    Scalar(usize),
    Skip,
}

/// What a face property is used for.
#[derive(Clone, Copy)]
enum FaceRole {
    Indices,
    Color(usize),
    Scalar(usize),
    Int(usize),
    Skip,
}

fn color_byte(ty: Scalar, v: f64) -> u8 {
    // Float colours are conventionally in [0, 1].
    let v = if ty.is_int() { v } else { (v * 255.0).round() };
    v.clamp(0.0, 255.0) as u8
}

/// Indices of `red`, `green`, `blue` scalar properties when all three are present.
fn color_props(e: &Element) -> Option<[usize; 3]> {
    let find = |n: &str| e.find(n).filter(|&i| matches!(e.props[i].kind, Kind::Scalar(_)));
    Some([find("red")?, find("green")?, find("blue")?])
}

/// Reads a PLY file (any encoding) into a polygon mesh; `name` is used in error messages.
pub fn read_ply(name: &str, bytes: &[u8]) -> Result<PolyMesh, MeshIoError> {
    read(name, bytes, false).map(|(mesh, _)| mesh)
}

/// Reads a PLY file and the vertex and face properties beyond positions and indices: float and
/// integer vertex properties as `vertex_scalars`, float face properties as `face_scalars`,
/// integer face properties as `face_ints`, `red`/`green`/`blue` as colours.
pub fn read_ply_with_attributes(
    name: &str,
    bytes: &[u8],
) -> Result<(PolyMesh, MeshAttributes), MeshIoError> {
    read(name, bytes, true)
}

fn read(
    file: &str,
    bytes: &[u8],
    want_attributes: bool,
) -> Result<(PolyMesh, MeshAttributes), MeshIoError> {
    let header = parse_header(file, bytes)?;
    let data = bytes.get(header.data_start..).unwrap_or(&[]);
    let num_vertices = header.elements.iter().find(|e| e.name == "vertex").map_or(0, |e| e.count);
    if num_vertices > MAX_ELEMENTS as u64 {
        return Err(MeshIoError::too_large(
            file,
            Location::Line(1),
            format!("{num_vertices} vertices"),
        ));
    }
    let mut reader = Reader {
        file,
        body: Body::new(&header, data),
        nv: num_vertices as usize,
        want_attributes,
        mesh: PolyMesh::new(),
        attrs: MeshAttributes::default(),
    };
    let mut seen_vertex = false;
    let mut seen_face = false;
    for element in &header.elements {
        if element.count == 0 || element.props.is_empty() {
            continue;
        }
        reader.check_binary_fits(element)?;
        // Ascii tokens take at least two bytes each, so this caps reservations by the input size.
        let min_size = element.min_binary_size();
        let capacity = (element.count as usize)
            .min(data.len() / (2 * element.props.len()).max(min_size).max(1));
        if element.name == "vertex" && !seen_vertex {
            seen_vertex = true;
            reader.vertices(element, capacity)?;
        } else if element.name == "face" && !seen_face {
            seen_face = true;
            reader.faces(element, capacity)?;
        } else {
            reader.skip_element(element)?;
        }
    }
    if !seen_vertex && reader.nv > 0 {
        // A vertex element with a count but no properties was skipped, yet faces were checked
        // against its count.
        return Err(MeshIoError::header(
            file,
            Location::Line(1),
            "vertex element without properties",
        ));
    }
    Ok((reader.mesh, reader.attrs))
}

/// The state of one PLY read: the body being consumed and what it has produced so far.
struct Reader<'a> {
    file: &'a str,
    body: Body<'a>,
    /// Declared vertex count, which face indices must stay below.
    nv: usize,
    want_attributes: bool,
    mesh: PolyMesh,
    attrs: MeshAttributes,
}

impl Reader<'_> {
    /// Refuses, before anything is allocated, a binary element of fixed-size rows whose declared
    /// count cannot fit in what remains of the body, naming the first row and property cut off.
    /// Rows with lists vary in size; reading finds where they end, and each row takes at least
    /// one byte, so that reading stops within the file's length.
    fn check_binary_fits(&self, element: &Element) -> Result<(), MeshIoError> {
        let Body::Binary { pos, base, .. } = self.body else { return Ok(()) };
        if element.props.iter().any(|p| matches!(p.kind, Kind::List { .. })) {
            return Ok(());
        }
        let size = element.min_binary_size() as u64;
        let remaining = self.body.remaining() as u64;
        if size == 0 || element.count.saturating_mul(size) <= remaining {
            return Ok(());
        }
        let row = remaining / size;
        let present = remaining % size;
        let mut start = 0u64;
        let mut cut = &element.props[0];
        for p in &element.props {
            let Kind::Scalar(ty) = p.kind else { continue };
            cut = p;
            if start + ty.size() as u64 > present {
                break;
            }
            start += ty.size() as u64;
        }
        let at = Location::Byte((base + pos) as u64 + row * size + start);
        Err(Slot { element, row, property: cut }.missing(self.file, at))
    }

    /// What each vertex property is used for; registers the attribute arrays it will fill.
    fn vertex_roles(
        &mut self,
        element: &Element,
        capacity: usize,
    ) -> Result<Vec<VertexRole>, MeshIoError> {
        let element_at = Location::Line(element.line);
        let mut roles = vec![VertexRole::Skip; element.props.len()];
        for (axis, n) in ["x", "y", "z"].iter().enumerate() {
            let i = element.find(n).ok_or_else(|| {
                MeshIoError::header(
                    self.file,
                    element_at,
                    format!("vertex element has no property {n}"),
                )
            })?;
            if !matches!(element.props[i].kind, Kind::Scalar(_)) {
                return Err(MeshIoError::header(
                    self.file,
                    element_at,
                    format!("vertex property {n} is a list"),
                ));
            }
            roles[i] = VertexRole::Coord(axis);
        }
        if !self.want_attributes {
            return Ok(roles);
        }
        let rgb = color_props(element);
        for (i, p) in element.props.iter().enumerate() {
            if matches!(roles[i], VertexRole::Coord(_)) || !matches!(p.kind, Kind::Scalar(_)) {
                continue;
            }
            if let Some(c) = rgb.and_then(|rgb| rgb.iter().position(|&j| j == i)) {
                roles[i] = VertexRole::Color(c);
            } else {
                roles[i] = VertexRole::Scalar(self.attrs.vertex_scalars.len());
                self.attrs.vertex_scalars.push((p.name.clone(), Vec::with_capacity(capacity)));
            }
        }
        Ok(roles)
    }

    /// Reads the vertex element: positions, and colours and scalars when attributes are wanted.
    fn vertices(&mut self, element: &Element, capacity: usize) -> Result<(), MeshIoError> {
        let file = self.file;
        let roles = self.vertex_roles(element, capacity)?;
        let has_colors = self.want_attributes && color_props(element).is_some();
        let mut colors: Vec<[u8; 3]> = Vec::new();
        if has_colors {
            colors.reserve(capacity);
        }
        self.mesh.positions.reserve(capacity);
        for v in 0..element.count {
            let mut xyz = [0.0f64; 3];
            let mut rgb = [0u8; 3];
            self.body.start_row();
            for (p, role) in element.props.iter().zip(&roles) {
                let slot = Slot { element, row: v, property: p };
                match (p.kind, *role) {
                    (Kind::Scalar(ty), role) => {
                        let (value, at) = self.body.read_at(file, ty, slot)?;
                        match role {
                            VertexRole::Coord(_) if !value.is_finite() => {
                                return Err(MeshIoError::non_finite(
                                    file,
                                    at,
                                    format!("vertex {v}"),
                                    self.body.shown(value),
                                ));
                            }
                            VertexRole::Coord(axis) => xyz[axis] = value,
                            VertexRole::Color(c) => rgb[c] = color_byte(ty, value),
                            VertexRole::Scalar(s) => {
                                self.attrs.vertex_scalars[s].1.push(value as f32)
                            }
                            VertexRole::Skip => {}
                        }
                    }
                    (Kind::List { count, item }, _) => {
                        skip_list(file, &mut self.body, count, item, slot)?
                    }
                }
            }
            self.body.end_row(file, element, v)?;
            self.mesh.positions.push(DVec3::from_array(xyz));
            if has_colors {
                colors.push(rgb);
            }
        }
        if has_colors {
            self.attrs.vertex_colors = Some(colors);
        }
        Ok(())
    }

    /// What each face property is used for; registers the attribute arrays it will fill.
    fn face_roles(
        &mut self,
        element: &Element,
        capacity: usize,
    ) -> Result<Vec<FaceRole>, MeshIoError> {
        let element_at = Location::Line(element.line);
        let list = ["vertex_indices", "vertex_index"]
            .iter()
            .find_map(|n| {
                element.find(n).filter(|&i| matches!(element.props[i].kind, Kind::List { .. }))
            })
            .ok_or_else(|| {
                MeshIoError::header(
                    self.file,
                    element_at,
                    "face element has no vertex_indices (or vertex_index) list",
                )
            })?;
        if let Kind::List { item, .. } = element.props[list].kind {
            if !item.is_int() {
                return Err(MeshIoError::header(
                    self.file,
                    element_at,
                    "face indices must have an integer type",
                ));
            }
        }
        let mut roles = vec![FaceRole::Skip; element.props.len()];
        roles[list] = FaceRole::Indices;
        if !self.want_attributes {
            return Ok(roles);
        }
        let rgb = color_props(element);
        for (i, p) in element.props.iter().enumerate() {
            let Kind::Scalar(ty) = p.kind else { continue };
            if let Some(c) = rgb.and_then(|rgb| rgb.iter().position(|&j| j == i)) {
                roles[i] = FaceRole::Color(c);
            } else if ty.is_int() {
                roles[i] = FaceRole::Int(self.attrs.face_ints.len());
                self.attrs.face_ints.push((p.name.clone(), Vec::with_capacity(capacity)));
            } else {
                roles[i] = FaceRole::Scalar(self.attrs.face_scalars.len());
                self.attrs.face_scalars.push((p.name.clone(), Vec::with_capacity(capacity)));
            }
        }
        Ok(roles)
    }

    /// Reads the face element: index lists, and colours and scalars when attributes are wanted.
    fn faces(&mut self, element: &Element, capacity: usize) -> Result<(), MeshIoError> {
        let file = self.file;
        let roles = self.face_roles(element, capacity)?;
        let has_colors = self.want_attributes && color_props(element).is_some();
        let mut colors: Vec<[u8; 3]> = Vec::new();
        if has_colors {
            colors.reserve(capacity);
        }
        let mut face: Vec<u32> = Vec::new();
        for f in 0..element.count {
            let mut color = [0u8; 3];
            self.body.start_row();
            for (p, role) in element.props.iter().zip(&roles) {
                let slot = Slot { element, row: f, property: p };
                match (p.kind, *role) {
                    (Kind::List { count, item }, FaceRole::Indices) => {
                        self.face_indices(count, item, slot, &mut face)?;
                        if exceeds_element_limit(self.mesh.num_corners(), face.len()) {
                            return Err(MeshIoError::too_large(
                                file,
                                self.body.location(),
                                "more than 2^32-1 face corners",
                            ));
                        }
                        self.mesh.push_face(&face);
                    }
                    (Kind::List { count, item }, _) => {
                        skip_list(file, &mut self.body, count, item, slot)?
                    }
                    (Kind::Scalar(ty), role) => {
                        let value = self.body.read(file, ty, slot)?;
                        match role {
                            FaceRole::Color(c) => color[c] = color_byte(ty, value),
                            FaceRole::Scalar(s) => self.attrs.face_scalars[s].1.push(value as f32),
                            FaceRole::Int(s) => self.attrs.face_ints[s].1.push(value as i32),
                            FaceRole::Indices | FaceRole::Skip => {}
                        }
                    }
                }
            }
            self.body.end_row(file, element, f)?;
            if has_colors {
                colors.push(color);
            }
        }
        if has_colors {
            self.attrs.face_colors = Some(colors);
        }
        Ok(())
    }

    /// Reads one face's index list into `face`: at least three indices, each checked against
    /// the vertex count.
    fn face_indices(
        &mut self,
        count: Scalar,
        item: Scalar,
        slot: Slot<'_>,
        face: &mut Vec<u32>,
    ) -> Result<(), MeshIoError> {
        let file = self.file;
        let count_at = self.body.location();
        let n = read_count(file, &mut self.body, count, item, slot)?;
        if n < 3 {
            let at = match self.body {
                Body::Ascii { row_line: Some(line), .. } => Location::Line(line),
                _ => count_at,
            };
            return Err(MeshIoError::short_face(file, at, slot.row as usize, n));
        }
        face.clear();
        face.reserve(n.min(self.body.remaining()));
        for _ in 0..n {
            let (value, at) = self.body.read_at(file, item, slot)?;
            if !(value >= 0.0 && value < self.nv as f64) || value.fract() != 0.0 {
                return Err(MeshIoError::index(file, at, value as i64, self.nv));
            }
            face.push(value as u32);
        }
        Ok(())
    }

    /// Reads past an element the mesh does not use.
    fn skip_element(&mut self, element: &Element) -> Result<(), MeshIoError> {
        for i in 0..element.count {
            self.body.start_row();
            for p in &element.props {
                let slot = Slot { element, row: i, property: p };
                match p.kind {
                    Kind::Scalar(ty) => {
                        self.body.read(self.file, ty, slot)?;
                    }
                    Kind::List { count, item } => {
                        skip_list(self.file, &mut self.body, count, item, slot)?
                    }
                }
            }
            self.body.end_row(self.file, element, i)?;
        }
        Ok(())
    }
}

/// Reads a list length and checks the list can fit in what remains of a binary body.
fn read_count(
    file: &str,
    body: &mut Body<'_>,
    count: Scalar,
    item: Scalar,
    slot: Slot<'_>,
) -> Result<usize, MeshIoError> {
    let (n, at) = body.read_at(file, count, slot)?;
    if n.is_nan() || n < 0.0 || n.fract() != 0.0 || n > u32::MAX as f64 {
        return Err(MeshIoError::syntax(
            file,
            at,
            format!("bad list length {n} in {}", slot.describe()),
        ));
    }
    let n = n as usize;
    if let Body::Binary { .. } = body {
        if n.saturating_mul(item.size()) > body.remaining() {
            return Err(slot.missing(file, body.location()));
        }
    }
    Ok(n)
}

/// Reads past a list the mesh does not use.
fn skip_list(
    file: &str,
    body: &mut Body<'_>,
    count: Scalar,
    item: Scalar,
    slot: Slot<'_>,
) -> Result<(), MeshIoError> {
    let n = read_count(file, body, count, item, slot)?;
    if let Body::Binary { pos, .. } = body {
        *pos += n * item.size();
        return Ok(());
    }
    for _ in 0..n {
        body.read(file, item, slot)?;
    }
    Ok(())
}

/// Writes a binary little-endian PLY with the given attributes; positions are `float` when
/// every coordinate is exactly an f32 and `double` otherwise, so the file reads back exactly.
pub fn write_ply(
    name: &str,
    mesh: &PolyMesh,
    attributes: &MeshAttributes,
) -> Result<Vec<u8>, MeshIoError> {
    check_faces_for_write(name, mesh)?;
    attributes.validate(name, mesh)?;
    let single = mesh
        .positions
        .iter()
        .flat_map(|p| p.to_array())
        .all(|c| f64::from(c as f32).to_bits() == c.to_bits());
    let coord_type = if single { "float" } else { "double" };
    let big_faces = mesh.faces().any(|f| f.len() > 255);
    let count_type = if big_faces { "int" } else { "uchar" };
    let index_type = if mesh.num_vertices() > i32::MAX as usize { "uint" } else { "int" };

    let mut h = String::new();
    let _ = writeln!(h, "ply\nformat binary_little_endian 1.0\ncomment written by squadgen");
    let _ = writeln!(h, "element vertex {}", mesh.num_vertices());
    for axis in ["x", "y", "z"] {
        let _ = writeln!(h, "property {coord_type} {axis}");
    }
    for (n, _) in &attributes.vertex_scalars {
        let _ = writeln!(h, "property float {n}");
    }
    if attributes.vertex_colors.is_some() {
        h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    let _ = writeln!(h, "element face {}", mesh.num_faces());
    let _ = writeln!(h, "property list {count_type} {index_type} vertex_indices");
    for (n, _) in &attributes.face_scalars {
        let _ = writeln!(h, "property float {n}");
    }
    for (n, _) in &attributes.face_ints {
        let _ = writeln!(h, "property int {n}");
    }
    if attributes.face_colors.is_some() {
        h.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    h.push_str("end_header\n");

    let mut out = h.into_bytes();
    out.reserve(mesh.num_vertices() * 24 + mesh.num_corners() * 4 + mesh.num_faces() * 4);
    for (v, p) in mesh.positions.iter().enumerate() {
        for c in p.to_array() {
            if single {
                out.extend_from_slice(&(c as f32).to_le_bytes());
            } else {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
        for (_, values) in &attributes.vertex_scalars {
            out.extend_from_slice(&values[v].to_le_bytes());
        }
        if let Some(colors) = &attributes.vertex_colors {
            out.extend_from_slice(&colors[v]);
        }
    }
    for (f, face) in mesh.faces().enumerate() {
        if big_faces {
            out.extend_from_slice(&(face.len() as i32).to_le_bytes());
        } else {
            out.push(face.len() as u8);
        }
        for &i in face {
            out.extend_from_slice(&i.to_le_bytes());
        }
        for (_, values) in &attributes.face_scalars {
            out.extend_from_slice(&values[f].to_le_bytes());
        }
        for (_, values) in &attributes.face_ints {
            out.extend_from_slice(&values[f].to_le_bytes());
        }
        if let Some(colors) = &attributes.face_colors {
            out.extend_from_slice(&colors[f]);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ASCII_CUBE: &str = "ply\r\nformat ascii 1.0\r\ncomment a quad cube with extras\r\n\
        element vertex 8\nproperty float x\nproperty float y\nproperty double z\nproperty uchar red\n\
        property uchar green\nproperty uchar blue\nproperty float quality\n\
        element face 6\nproperty list uchar int vertex_indices\nproperty int chart\nproperty float w\n\
        property list uchar float texcoord\n\
        element edge 1\nproperty int vertex1\nproperty list uchar int more\nend_header\n\
        0 0 0 255 0 0 0.5\n1 0 0 0 255 0 1\n1 1 0 0 0 255 1.5\n0 1 0 1 2 3 2\n\
        0 0 1 0 0 0 0\n1 0 1 0 0 0 0\n1 1 1 0 0 0 0\n0 1 1 0 0 0 -1\n\
        4 0 3 2 1 7 0.25 2 0 0\n4 4 5 6 7 8 0.5 0\n4 0 1 5 4 9 1 0\n4 1 2 6 5 10 1 0\n4 2 3 7 6 11 1 0\n4 3 0 4 7 12 1 0\n\
        0 3 1 2 3\n";

    #[test]
    fn reads_ascii_with_attributes_and_skips_extras() {
        let (m, a) = read_ply_with_attributes("c.ply", ASCII_CUBE.as_bytes()).unwrap();
        assert_eq!(m.num_vertices(), 8);
        assert_eq!(m.num_faces(), 6);
        assert!(m.is_all_quad());
        assert_eq!(m.face(1), &[4, 5, 6, 7]);
        assert_eq!(m.positions[6], DVec3::ONE);
        assert_eq!(a.vertex_colors.as_ref().unwrap()[3], [1, 2, 3]);
        assert_eq!(a.vertex_scalar("quality").unwrap()[2], 1.5);
        assert_eq!(a.face_int("chart").unwrap(), &[7, 8, 9, 10, 11, 12]);
        assert_eq!(a.face_scalar("w").unwrap()[1], 0.5);
        assert!(a.face_colors.is_none());
        assert_eq!(read_ply("c.ply", ASCII_CUBE.as_bytes()).unwrap(), m);
    }

    #[test]
    fn ascii_to_binary_round_trip() {
        let (m, a) = read_ply_with_attributes("c.ply", ASCII_CUBE.as_bytes()).unwrap();
        let bin = write_ply("c.ply", &m, &a).unwrap();
        let (m2, a2) = read_ply_with_attributes("c.ply", &bin).unwrap();
        assert_eq!(m2, m);
        assert_eq!(a2, a);
    }

    #[test]
    fn binary_round_trip_with_doubles_colours_and_big_faces() {
        let n = 300;
        let positions: Vec<DVec3> =
            (0..n).map(|i| DVec3::new(0.1 * i as f64, (i as f64).sin(), 1.0 / 3.0)).collect();
        let big: Vec<u32> = (0..n as u32).collect();
        let m = PolyMesh::from_faces(positions, [big.clone(), vec![0, 1, 2]]);
        let a = MeshAttributes {
            vertex_scalars: vec![("cdf".into(), (0..n).map(|i| i as f32 * 0.5).collect())],
            face_scalars: vec![("area".into(), vec![1.0, 2.0])],
            vertex_colors: Some((0..n).map(|i| [i as u8, 2, 3]).collect()),
            face_colors: Some(vec![[9, 8, 7], [1, 2, 3]]),
            face_ints: vec![("chart".into(), vec![-1, 5])],
        };
        let bin = write_ply("b.ply", &m, &a).unwrap();
        let (m2, a2) = read_ply_with_attributes("b.ply", &bin).unwrap();
        assert_eq!(m2, m);
        assert_eq!(a2, a);
    }

    #[test]
    fn reads_big_endian_with_odd_types() {
        let mut bytes = b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty short x\nproperty uint8 y\n\
            property float64 z\nproperty list uchar int junk\nelement face 1\nproperty list ushort uint vertex_index\nend_header\n"
            .to_vec();
        for (x, y, z) in [(-1i16, 0u8, 0.5f64), (2, 1, 0.0), (0, 255, -2.0)] {
            bytes.extend_from_slice(&x.to_be_bytes());
            bytes.push(y);
            bytes.extend_from_slice(&z.to_be_bytes());
            bytes.push(1);
            bytes.extend_from_slice(&7i32.to_be_bytes());
        }
        bytes.extend_from_slice(&3u16.to_be_bytes());
        for i in [2u32, 1, 0] {
            bytes.extend_from_slice(&i.to_be_bytes());
        }
        let m = read_ply("be.ply", &bytes).unwrap();
        assert_eq!(
            m.positions,
            vec![
                DVec3::new(-1.0, 0.0, 0.5),
                DVec3::new(2.0, 1.0, 0.0),
                DVec3::new(0.0, 255.0, -2.0)
            ]
        );
        assert_eq!(m.face(0), &[2, 1, 0]);
    }

    #[test]
    fn malformed_files_give_typed_errors() {
        let e = read_ply("x.ply", b"plx\nformat ascii 1.0\nend_header\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Header { at: Location::Line(1), .. }), "{e}");
        let e =
            read_ply("x.ply", b"ply\nformat binary_middle_endian 1.0\nend_header\n").unwrap_err();
        assert!(matches!(e, MeshIoError::Unsupported { at: Location::Line(2), .. }), "{e}");
        let e = read_ply("x.ply", b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n")
            .unwrap_err();
        assert!(matches!(e, MeshIoError::Truncated { .. }), "{e}");
        let e = read_ply(
            "x.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty quux x\nend_header\n",
        )
        .unwrap_err();
        assert!(matches!(e, MeshIoError::Header { at: Location::Line(4), .. }), "{e}");
        let e = read_ply(
            "x.ply",
            b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
        )
        .unwrap_err();
        assert!(matches!(e, MeshIoError::Header { at: Location::Line(3), .. }), "{e}");
        // Out-of-range face index, ascii: the line is named.
        let s = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
            element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 12\n";
        let e = read_ply("x.ply", s).unwrap_err();
        assert_eq!(e.to_string(), "x.ply:13: face index 12 out of range (mesh has 3 vertices)");
        // Bad number.
        let s = b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 zz 0\n";
        let e = read_ply("x.ply", s).unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(8), .. }), "{e}");
    }

    /// A header of `vertex` (float x y z, float quality) and `face` (uchar/int list, int chart).
    const ASCII_HEADER: &str = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
        property float quality\nelement face 1\nproperty list uchar int vertex_indices\nproperty int chart\nend_header\n";

    /// Binary little endian: three float vertices, one face whose list is `face`.
    fn binary_triangle(vertices: [[f32; 3]; 3], face: &[u8]) -> (Vec<u8>, usize) {
        let mut s = b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
            property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
            .to_vec();
        let start = s.len();
        for c in vertices.iter().flatten() {
            s.extend_from_slice(&c.to_le_bytes());
        }
        s.extend_from_slice(face);
        (s, start)
    }

    #[test]
    fn non_finite_coordinates_name_the_vertex_and_place() {
        for token in ["nan", "inf", "-inf", "1e400"] {
            let text = format!("{ASCII_HEADER}0 0 0 1\n1 0 {token} 1\n0 1 0 1\n3 0 1 2 0\n");
            let e = read_ply("a.ply", text.as_bytes()).unwrap_err();
            assert!(
                matches!(&e, MeshIoError::NonFiniteCoordinate { at: Location::Line(13), element, value, .. }
                    if element == "vertex 1" && value == token),
                "{token}: {e}"
            );
        }
        // A non-finite value of another property is an attribute, not a coordinate.
        let text = format!("{ASCII_HEADER}0 0 0 nan\n1 0 0 1\n0 1 0 1\n3 0 1 2 0\n");
        let (_, a) = read_ply_with_attributes("a.ply", text.as_bytes()).unwrap();
        assert!(a.vertex_scalar("quality").unwrap()[0].is_nan());
        for value in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let (s, start) = binary_triangle(
                [[0.0; 3], [1.0, 0.0, 0.0], [0.0, value, 0.0]],
                &[3, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0],
            );
            let e = read_ply("b.ply", &s).unwrap_err();
            let at = (start + 24 + 4) as u64;
            assert!(
                matches!(&e, MeshIoError::NonFiniteCoordinate { at: Location::Byte(b), element, value: v, .. }
                    if *b == at && element == "vertex 2" && *v == f64::from(value).to_string()),
                "{value}: {e}"
            );
        }
    }

    #[test]
    fn faces_with_fewer_than_three_vertices_are_refused() {
        for (list, corners) in [("0", 0), ("1 0", 1), ("2 0 1", 2)] {
            let text = format!("{ASCII_HEADER}0 0 0 1\n1 0 0 1\n0 1 0 1\n{list} 0\n");
            let e = read_ply("a.ply", text.as_bytes()).unwrap_err();
            assert!(
                matches!(e, MeshIoError::ShortFace { at: Location::Line(15), face: 0, corners: c, .. } if c == corners),
                "{list}: {e}"
            );
        }
        let (s, start) = binary_triangle(
            [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[2, 0, 0, 0, 0, 1, 0, 0, 0],
        );
        let e = read_ply("b.ply", &s).unwrap_err();
        let at = (start + 36) as u64;
        assert!(
            matches!(e, MeshIoError::ShortFace { at: Location::Byte(b), face: 0, corners: 2, .. } if b == at),
            "{e}"
        );
        assert_eq!(
            e.to_string(),
            format!("b.ply: byte {at}: face 0 has 2 vertices; a face needs at least 3")
        );
    }

    #[test]
    fn rows_with_missing_values_name_element_row_and_property() {
        // An ascii row is one line: a short row does not borrow values from the next one.
        let missing =
            |text: &str| read_ply("a.ply", format!("{ASCII_HEADER}{text}").as_bytes()).unwrap_err();
        let e = missing("0 0 0 1\n1 0 0\n0 1 0 1\n3 0 1 2 0\n");
        assert!(
            matches!(&e, MeshIoError::MissingValue { at: Location::Line(13), element, row: 1, property, .. }
                if element == "vertex" && property == "quality"),
            "{e}"
        );
        assert_eq!(e.to_string(), "a.ply:13: vertex 1: no value for property \"quality\"");
        let e = missing("0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1 2\n");
        assert!(
            matches!(&e, MeshIoError::MissingValue { at: Location::Line(15), element, row: 0, property, .. }
                if element == "face" && property == "chart"),
            "{e}"
        );
        let e = missing("0 0 0 1\n1 0 0 1\n0 1 0 1\n3 0 1\n2 5\n");
        assert!(
            matches!(&e, MeshIoError::MissingValue { at: Location::Line(15), element, row: 0, property, .. }
                if element == "face" && property == "vertex_indices"),
            "{e}"
        );
        // Rows missing at the end of the file.
        let e = missing("0 0 0 1\n1 0 0 1\n");
        assert!(
            matches!(&e, MeshIoError::MissingValue { element, row: 2, property, .. } if element == "vertex" && property == "x"),
            "{e}"
        );
        // Values beyond the declared properties belong to no property.
        let e = missing("0 0 0 1\n1 0 0 1 7\n0 1 0 1\n3 0 1 2 0\n");
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Line(13), .. }), "{e}");
        // Binary: fixed-size rows are checked before reading, naming the row and property cut.
        let (s, start) = binary_triangle(
            [[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &[3, 0, 0, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0],
        );
        let e = read_ply("b.ply", &s[..start + 24 + 6]).unwrap_err();
        let at = (start + 24 + 4) as u64;
        assert!(
            matches!(&e, MeshIoError::MissingValue { at: Location::Byte(b), element, row: 2, property, .. }
                if *b == at && element == "vertex" && property == "y"),
            "{e}"
        );
        let e = read_ply("b.ply", &s[..s.len() - 2]).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::MissingValue { at: Location::Byte(b), element, row: 0, property, .. }
                if *b == (start + 37) as u64 && element == "face" && property == "vertex_indices"),
            "{e}"
        );
    }

    #[test]
    fn absurd_counts_are_rejected_before_allocating() {
        let s = b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\n\
            property float z\nend_header\n\0\0\0\0";
        let e = read_ply("huge.ply", s).unwrap_err();
        assert!(matches!(e, MeshIoError::TooLarge { .. }), "{e}");
        let s = b"ply\nformat binary_little_endian 1.0\nelement vertex 100000000\nproperty float x\nproperty float y\n\
            property float z\nend_header\n\0\0\0\0";
        let e = read_ply("huge.ply", s).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::MissingValue { at: Location::Byte(b), row: 0, property, .. } if *b == s.len() as u64 && property == "y"),
            "{e}"
        );
        assert!(
            e.to_string().starts_with(&format!("huge.ply: byte {}: vertex 0: no value", s.len())),
            "{e}"
        );
        let mut s = b"ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nproperty float y\n\
            property float z\nelement face 1\nproperty list int int vertex_indices\nend_header\n"
            .to_vec();
        s.extend_from_slice(&i32::MAX.to_le_bytes());
        let e = read_ply("huge.ply", &s).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::MissingValue { at: Location::Byte(b), row: 0, .. } if *b == s.len() as u64),
            "{e}"
        );
        let mut s = b"ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list int int vertex_indices\nend_header\n"
            .to_vec();
        s.extend_from_slice(&(-5i32).to_le_bytes());
        let e = read_ply("neg.ply", &s).unwrap_err();
        assert!(matches!(e, MeshIoError::Syntax { at: Location::Byte(_), .. }), "{e}");
        // An ascii list length is only bounded by the text that follows it.
        let s = b"ply\nformat ascii 1.0\nelement face 1\nproperty list uint int vertex_indices\nend_header\n4000000000 1 2\n";
        let e = read_ply("big.ply", s).unwrap_err();
        assert!(matches!(e, MeshIoError::IndexOutOfRange { .. }), "{e}");
        let s = b"ply\nformat ascii 1.0\nelement face 1\nproperty list uint int junk\nproperty list uint int vertex_indices\nend_header\n4000000000 1 2\n";
        let e = read_ply("big.ply", s).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::MissingValue { at: Location::Line(7), property, .. } if property == "junk"),
            "{e}"
        );
    }

    #[test]
    fn binary_out_of_range_index_names_its_offset() {
        let mut s = b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\n\
            property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
            .to_vec();
        let start = s.len();
        s.extend_from_slice(&[0u8; 12]);
        s.push(3);
        for i in [0i32, 0, 5] {
            s.extend_from_slice(&i.to_le_bytes());
        }
        let e = read_ply("b.ply", &s).unwrap_err();
        let at = (start + 12 + 1 + 8) as u64;
        assert!(
            matches!(e, MeshIoError::IndexOutOfRange { index: 5, vertices: 1, at: Location::Byte(b), .. } if b == at),
            "{e}"
        );
    }

    #[test]
    fn writer_validates_attributes() {
        let m = PolyMesh::from_faces(vec![DVec3::ZERO, DVec3::X, DVec3::Y], [[0u32, 1, 2]]);
        let a = MeshAttributes { face_colors: Some(vec![]), ..Default::default() };
        assert!(matches!(
            write_ply("o.ply", &m, &a),
            Err(MeshIoError::Attribute { element: "face", .. })
        ));
    }

    #[test]
    fn fuzz_regressions() {
        // fuzz_ply crash-9f94291d: big-endian doubles with a NaN and a face with an empty index
        // list (the harness compared NaN with `==`). Both are now refused, each by name.
        let data = include_bytes!("../../../tests/data/io/fuzz/ply-nan-empty-face.ply");
        let e = read_ply_with_attributes("f.ply", data).unwrap_err();
        assert!(
            matches!(&e, MeshIoError::NonFiniteCoordinate { at: Location::Byte(178), element, value, .. }
                if element == "vertex 0" && value == "NaN"),
            "{e}"
        );
        let mut finite = data.to_vec();
        finite[178..186].copy_from_slice(&1.0f64.to_be_bytes());
        let e = read_ply("f.ply", &finite).unwrap_err();
        assert!(
            matches!(
                e,
                MeshIoError::ShortFace { at: Location::Byte(266), face: 0, corners: 0, .. }
            ),
            "{e}"
        );
    }
}
