//! Errors of mesh reading and writing.
//!
//! Every reader and writer of [`super`] reports failures as a [`MeshIoError`] that names the file,
//! where in it the problem sits (a line for text formats, a byte offset for binary ones) and what
//! is wrong, so the CLI can print it as is and the browser tool can show it to the user.

use std::fmt;

/// Where in a file an error applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    /// The whole file, or no better place is known.
    File,
    /// A 1-based line of a text file.
    Line(usize),
    /// A 0-based byte offset into a binary file.
    Byte(u64),
}

impl fmt::Display for Location {
    /// Renders as the suffix that follows the file name: `:12` or `: byte 84`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File => Ok(()),
            Location::Line(line) => write!(f, ":{line}"),
            Location::Byte(offset) => write!(f, ": byte {offset}"),
        }
    }
}

/// A failure to read or write a mesh file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshIoError {
    /// The operating system failed to read or write the file.
    #[error("{file}: {source}")]
    Io {
        /// The file (path or name).
        file: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The path names a FIFO, a device, a socket or a folder: only regular files are read, so
    /// `/dev/zero` or a pipe never hangs a command or fills memory.
    #[error("{file}: not a regular file ({kind}); only regular files are read")]
    NotRegularFile {
        /// The path.
        file: String,
        /// What it is instead: `folder`, `FIFO`, `device`, `socket` or `special file`.
        kind: &'static str,
    },
    /// Neither the file name nor the contents identify a supported format.
    #[error("{file}: unknown mesh format (supported: .obj, .ply, .stl, .off, .gltf, .glb)")]
    UnknownFormat {
        /// The file (path or name).
        file: String,
    },
    /// The format, or a variant or feature of it, is recognised but not supported.
    #[error("{file}{at}: unsupported: {what}")]
    Unsupported {
        /// The file (path or name).
        file: String,
        /// Where the unsupported feature is declared.
        at: Location,
        /// What is not supported.
        what: String,
    },
    /// A header (PLY header, OFF counts, GLB header) is malformed.
    #[error("{file}{at}: bad header: {message}")]
    Header {
        /// The file (path or name).
        file: String,
        /// Where the problem is.
        at: Location,
        /// What is wrong.
        message: String,
    },
    /// A statement or value does not parse.
    #[error("{file}{at}: {message}")]
    Syntax {
        /// The file (path or name).
        file: String,
        /// Where the problem is.
        at: Location,
        /// What is wrong.
        message: String,
    },
    /// A face refers to a vertex that does not exist (OBJ index 0 included).
    #[error("{file}{at}: face index {index} out of range (mesh has {vertices} vertices)")]
    IndexOutOfRange {
        /// The file (path or name).
        file: String,
        /// Where the face is.
        at: Location,
        /// The index as written in the file.
        index: i64,
        /// The number of vertices it must refer into.
        vertices: usize,
    },
    /// A vertex coordinate is NaN or infinite, or a decimal literal beyond the f64 range (`1e400`):
    /// no later stage can place such a vertex, so the reader refuses it.
    #[error("{file}{at}: {element}: coordinate {value} is not a finite number")]
    NonFiniteCoordinate {
        /// The file (path or name).
        file: String,
        /// Where the coordinate is.
        at: Location,
        /// The element it belongs to, with 0-based indices: `vertex 3`, `facet 2 vertex 1` (STL),
        /// `mesh 0 primitive 1 POSITION 7` (glTF).
        element: String,
        /// The coordinate as written (text formats) or decoded (binary formats).
        value: String,
    },
    /// A face has fewer than three vertices, so it bounds no surface.
    #[error("{file}{at}: face {face} has {corners} vertices; a face needs at least 3")]
    ShortFace {
        /// The file (path or name).
        file: String,
        /// Where the face is.
        at: Location,
        /// The 0-based index of the face in the file.
        face: usize,
        /// How many vertices it lists.
        corners: usize,
    },
    /// A PLY element row ends before every declared property has a value: an ascii line with too
    /// few values, or binary data that ends inside the row.
    #[error("{file}{at}: {element} {row}: no value for property {property:?}")]
    MissingValue {
        /// The file (path or name).
        file: String,
        /// The row's line (ascii) or where the missing value should start (binary).
        at: Location,
        /// The element name (`vertex`, `face`, ...).
        element: String,
        /// The 0-based row within the element.
        row: u64,
        /// The first property without a value.
        property: String,
    },
    /// A glTF asset needs an extension this reader does not implement (listed in
    /// `extensionsRequired`, or used by a primitive or buffer view without uncompressed data).
    #[error("{file}: {user} needs glTF extension {extension}, which is not supported")]
    UnsupportedExtension {
        /// The file (path or name).
        file: String,
        /// The extension name, e.g. `KHR_draco_mesh_compression`.
        extension: String,
        /// What needs it: `the asset (extensionsRequired)`, `mesh 0 primitive 1`, `buffer view 3`.
        user: String,
    },
    /// The data ends before what the file declares or the format requires.
    #[error("{file}{at}: truncated {what}")]
    Truncated {
        /// The file (path or name).
        file: String,
        /// Where the missing data should start.
        at: Location,
        /// What is missing.
        what: String,
    },
    /// The file is well formed but would produce a mesh beyond the supported size.
    #[error("{file}{at}: too large: {what}")]
    TooLarge {
        /// The file (path or name).
        file: String,
        /// Where the size is declared.
        at: Location,
        /// What exceeds which limit.
        what: String,
    },
    /// A glTF document is not valid JSON or not valid glTF 2.0, or its data are inconsistent.
    #[error("{file}: invalid glTF: {message}")]
    Gltf {
        /// The file (path or name).
        file: String,
        /// What is wrong, with the JSON path or accessor where known.
        message: String,
    },
    /// A glTF buffer refers to an external file that could not be supplied.
    #[error("{file}: missing resource {uri:?} (external glTF buffer: no regular file of that name in the glTF's folder)")]
    MissingResource {
        /// The glTF file.
        file: String,
        /// The URI as written in the document.
        uri: String,
    },
    /// A glTF buffer URI leads outside the glTF file's folder (absolute, or `..` past it, after
    /// percent-decoding): never read.
    #[error("{file}: resource {uri:?} is outside the folder of the glTF file; only files beside it or below it are read")]
    ResourceOutsideFolder {
        /// The glTF file.
        file: String,
        /// The URI as written in the document.
        uri: String,
    },
    /// An attribute array passed to a writer does not match the mesh, or has a bad name.
    #[error("{file}: attribute {name:?} on {element}: {message}")]
    Attribute {
        /// The file being written.
        file: String,
        /// `vertex` or `face`.
        element: &'static str,
        /// The attribute name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// The mesh handed to a writer cannot be written (index out of range, non-finite position).
    #[error("{file}: cannot write mesh: {message}")]
    InvalidMesh {
        /// The file being written.
        file: String,
        /// What is wrong.
        message: String,
    },
}

impl MeshIoError {
    /// The file (path or name) the error refers to.
    pub fn file(&self) -> &str {
        match self {
            MeshIoError::Io { file, .. }
            | MeshIoError::NotRegularFile { file, .. }
            | MeshIoError::UnknownFormat { file }
            | MeshIoError::Unsupported { file, .. }
            | MeshIoError::Header { file, .. }
            | MeshIoError::Syntax { file, .. }
            | MeshIoError::IndexOutOfRange { file, .. }
            | MeshIoError::Truncated { file, .. }
            | MeshIoError::TooLarge { file, .. }
            | MeshIoError::NonFiniteCoordinate { file, .. }
            | MeshIoError::ShortFace { file, .. }
            | MeshIoError::MissingValue { file, .. }
            | MeshIoError::UnsupportedExtension { file, .. }
            | MeshIoError::Gltf { file, .. }
            | MeshIoError::MissingResource { file, .. }
            | MeshIoError::ResourceOutsideFolder { file, .. }
            | MeshIoError::Attribute { file, .. }
            | MeshIoError::InvalidMesh { file, .. } => file,
        }
    }

    /// Where in the file the error applies, if the variant carries a location.
    pub fn location(&self) -> Location {
        match self {
            MeshIoError::Unsupported { at, .. }
            | MeshIoError::Header { at, .. }
            | MeshIoError::Syntax { at, .. }
            | MeshIoError::IndexOutOfRange { at, .. }
            | MeshIoError::Truncated { at, .. }
            | MeshIoError::TooLarge { at, .. }
            | MeshIoError::NonFiniteCoordinate { at, .. }
            | MeshIoError::ShortFace { at, .. }
            | MeshIoError::MissingValue { at, .. } => *at,
            _ => Location::File,
        }
    }

    /// The 1-based line of a text-format error, if any.
    pub fn line(&self) -> Option<usize> {
        match self.location() {
            Location::Line(line) => Some(line),
            _ => None,
        }
    }

    /// The byte offset of a binary-format error, if any.
    pub fn byte_offset(&self) -> Option<u64> {
        match self.location() {
            Location::Byte(offset) => Some(offset),
            _ => None,
        }
    }

    pub(crate) fn syntax(file: &str, at: Location, message: impl Into<String>) -> Self {
        MeshIoError::Syntax { file: file.to_owned(), at, message: message.into() }
    }

    pub(crate) fn header(file: &str, at: Location, message: impl Into<String>) -> Self {
        MeshIoError::Header { file: file.to_owned(), at, message: message.into() }
    }

    pub(crate) fn truncated(file: &str, at: Location, what: impl Into<String>) -> Self {
        MeshIoError::Truncated { file: file.to_owned(), at, what: what.into() }
    }

    pub(crate) fn too_large(file: &str, at: Location, what: impl Into<String>) -> Self {
        MeshIoError::TooLarge { file: file.to_owned(), at, what: what.into() }
    }

    pub(crate) fn unsupported(file: &str, at: Location, what: impl Into<String>) -> Self {
        MeshIoError::Unsupported { file: file.to_owned(), at, what: what.into() }
    }

    pub(crate) fn index(file: &str, at: Location, index: i64, vertices: usize) -> Self {
        MeshIoError::IndexOutOfRange { file: file.to_owned(), at, index, vertices }
    }

    pub(crate) fn non_finite(
        file: &str,
        at: Location,
        element: impl Into<String>,
        value: impl Into<String>,
    ) -> Self {
        MeshIoError::NonFiniteCoordinate {
            file: file.to_owned(),
            at,
            element: element.into(),
            value: value.into(),
        }
    }

    pub(crate) fn short_face(file: &str, at: Location, face: usize, corners: usize) -> Self {
        MeshIoError::ShortFace { file: file.to_owned(), at, face, corners }
    }

    pub(crate) fn gltf(file: &str, message: impl Into<String>) -> Self {
        MeshIoError::Gltf { file: file.to_owned(), message: message.into() }
    }

    pub(crate) fn invalid_mesh(file: &str, message: impl Into<String>) -> Self {
        MeshIoError::InvalidMesh { file: file.to_owned(), message: message.into() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_file_and_place() {
        let e = MeshIoError::index("cube.obj", Location::Line(12), 12, 8);
        assert_eq!(e.to_string(), "cube.obj:12: face index 12 out of range (mesh has 8 vertices)");
        let e = MeshIoError::truncated(
            "part.stl",
            Location::Byte(84),
            "binary STL: expected 50 bytes per triangle",
        );
        assert_eq!(
            e.to_string(),
            "part.stl: byte 84: truncated binary STL: expected 50 bytes per triangle"
        );
        assert_eq!(e.byte_offset(), Some(84));
        assert_eq!(e.file(), "part.stl");
    }
}
