// Type declarations of the embeddable module (squadgen.js).

/** `squadgen info --json` of a mesh. */
export interface MeshInfo {
  file: string;
  vertices: number;
  unreferenced_vertices: number;
  faces: number;
  triangles: number;
  quads: number;
  polygons: number;
  edges: number;
  boundary_edges: number;
  boundary_loops: number;
  components: number;
  non_manifold_edges: number;
  /** One genus for all components, one per component, or null where undefined. */
  genus: number | null | (number | null)[];
  bbox: [[number, number, number], [number, number, number]] | null;
  /** Why the mesh has no surface to process (all faces degenerate, all vertices on one point), or null. */
  degenerate: string | null;
  component_topology: {
    vertices: number;
    edges: number;
    faces: number;
    boundary_loops: number;
    euler_characteristic: number;
    genus: number | null;
  }[];
}

/** Section 8 metrics of one component or pooled (`squadgen metrics --json` keys). */
export interface ComponentMetrics {
  faces: number;
  quads: number;
  non_quads: number;
  irregular_vertices: number;
  charts: number;
  s_fl: number;
  s_el: number;
  s_l: number;
  s_fl_si: number;
  s_el_si: number;
  f_spiral: number;
  e_spiral: number;
  sj_mean: number;
  sj_min: number;
}

export interface LayoutMetrics extends ComponentMetrics {
  hausdorff: number | null;
  components: ComponentMetrics[];
  /** What was repaired in the mesh before it was measured, one line each (empty: as read). */
  repairs: string[];
}

/** Buffers for drawing: positions (xyz), fan triangles, their source faces, polygon edges. */
export interface RenderBuffers {
  positions: Float32Array;
  triangles: Uint32Array;
  triangleFaces: Uint32Array;
  edges: Uint32Array;
}

export interface ChartBuffers extends RenderBuffers {
  /** Per face, its chart id. */
  faceCharts: Uint32Array;
  /** Vertex indices of the irregular vertices. */
  irregularVertices: Uint32Array;
}

export interface Progress {
  stage: string;
  fraction: number;
  /** While a checkpoint downloads (stage `download vae` / `download sit`). */
  download?: DownloadProgress;
}

/** A checkpoint download under way: bytes so far, the file's length (null: unknown), the rate. */
export interface DownloadProgress {
  file: string;
  bytes: number;
  total: number | null;
  bytesPerSecond: number;
}

export interface MeshSource {
  name: string;
  bytes: ArrayBuffer | Uint8Array;
  /** Other files (a glTF's buffers) by name or relative path. */
  extraFiles?: Record<string, ArrayBuffer | Uint8Array> | null;
}

export interface LoadResult {
  meshId: number;
  info: MeshInfo;
  render: RenderBuffers;
  timings: Record<string, number>;
}

export interface MetricsResult {
  meshId: number;
  metrics: LayoutMetrics;
  numCharts: number;
  charts: ChartBuffers;
  timings: Record<string, number>;
}

/** `squadgen recover --json` keys, plus the dropped submeshes. */
export interface RecoverReport {
  triangles_in: number;
  quads_out: number;
  triangles_left: number;
  components: number;
  components_all_quad: number;
  all_quad: boolean;
  dropped_components: number;
  invalid_faces: number;
  welded_vertices: number;
  dropped: { faces: number; reason: string }[];
  /** What was repaired in the input before recovery, one line each (empty: as read). */
  repairs: string[];
}

export interface RecoverResult extends LoadResult {
  sourceMeshId: number;
  report: RecoverReport;
}

export interface CdfReport {
  charts: number;
  vertices: number;
  faces: number;
  /** Repairs made with `repair: true`, one line each. */
  repairs: string[];
}

export interface CdfResult extends LoadResult {
  sourceMeshId: number;
  report: CdfReport;
  render: RenderBuffers & { vertexColors: Uint8Array };
}

/** `squadgen extract --json` of an extraction. */
export interface ExtractReport {
  triangles: number;
  clusters: number;
  layout_faces: number;
  levels: number;
  /** Charts whose interior refinement re-placed because projection had folded them. */
  unfolded_charts: number;
  output: {
    charts: number;
    irregular_vertices: number;
    s_l: number;
    faces: number;
    quads: number;
    non_quads: number;
    hausdorff: number;
  };
  /** The refinement target asked for (default: a deviation of 0.005 diagonals); an edge length in mesh units. */
  target: { kind: 'max_deviation' | 'faces' | 'edge_length' | 'levels'; value: number };
  /** What the refinement reached, whether it met the target, whether the 20k cap stopped it. */
  /** `below_layout`: the layout alone has more faces than the face target allows (never merged). */
  reached: { faces: number; edge_length: number; hausdorff: number; met: boolean; capped: boolean; below_layout: boolean };
  seconds: { remesh: number; fields: number; cluster: number; layout: number; refine: number };
}

/**
 * A refinement target, as the CLI's flags (one key): about this many quads (±10 %), a mean edge
 * length in mesh units or as a percentage of the diagonal (`'1%'`), a Hausdorff bound in
 * diagonals, or a number of midpoint levels (0: the layout itself). Every target stays under the
 * 20k-face cap; the report's `reached.capped` says when the cap stopped it.
 */
export type RefineTarget = { faces: number } | { edge: number | string } | { maxDeviation: number } | { levels: number };

export interface ExtractResult {
  meshId: number;
  sourceMeshId: number;
  report: ExtractReport;
  info: MeshInfo;
  render: RenderBuffers;
  timings: { extract_ms: number; info_ms: number };
}

/** Per generated field (network frame): the numbers `squadgen remesh --json` prints. */
export interface FieldSummary {
  count: number;
  mean: number;
  mean_abs: number;
  min: number;
  max: number;
  weighted: number;
}

/** A checkpoint: a picked file, or a URL fetched once, SHA-256 checked, and kept in the browser's store (OPFS). */
export type Checkpoint = File | Blob | { url: string };

/** How URL checkpoints are fetched: give up after `stallSeconds` (default 30) without a byte, on each of `tries` requests (default 5). */
export interface DownloadOptions {
  stallSeconds?: number;
  tries?: number;
}

/** Where a checkpoint came from and what it is. */
export interface CheckpointReport {
  /** `file`: picked; `network`: downloaded now; `cache`: the browser's store, no request; `session`: already loaded. */
  from: 'file' | 'network' | 'cache' | 'session';
  bytes: number;
  /** The SHA-256 of a URL's bytes (null for a picked file). */
  sha256: string | null;
  /** True when the SHA-256 was checked against the hub's; false where none is published (a URL outside a hub). */
  verified: boolean;
  url?: string;
  /** For `network`: the requests made, the byte offsets the resumed ones started at, and the time taken. */
  download?: { requests: number; resumedAt: number[]; seconds: number } | null;
}

export type CheckpointsResult = Record<'vae' | 'sit', CheckpointReport>;

export interface RemeshOptions {
  vae: Checkpoint;
  sit: Checkpoint;
  /** `auto` (default): WebGPU when the browser gives an adapter, else the CPU (ndarray). */
  backend?: 'auto' | 'wgpu' | 'ndarray';
  /** `released` (default) or the text of a reduced_config.json. */
  config?: string;
  prepare?: { samples?: number; targetFraction?: number };
  options?: { numLatents?: number; seed?: number; sampler?: 'euler' | 'heun' | 'dopri5'; steps?: number; taubin?: boolean; queryChunk?: number };
  /** The extraction's refinement target (default: a Hausdorff distance of 0.5 % of the diagonal). */
  target?: RefineTarget;
  /** Seeds to generate and extract (1 to 16, default 1; the paper keeps the best of 4): the highest S_l is kept, ties to fewer charts. */
  candidates?: number;
  download?: DownloadOptions;
  onProgress?: (p: Progress) => void;
}

/** One candidate of a Remesh: its seed and its layout's figures, or why no layout came out. */
export interface RemeshCandidate {
  seed: number;
  s_l: number | null;
  charts: number | null;
  irregular_vertices: number | null;
  faces: number | null;
  error: string | null;
  meshId: number | null;
}

export interface RemeshResult {
  meshId: number;
  sourceMeshId: number;
  report: {
    backend: 'wgpu' | 'ndarray';
    /** Set when WebGPU was wanted but is unavailable (the CPU is slower). */
    notice: string | null;
    /**
     * The ODE sampler that ran: the published dopri5 (`steps` null), or a fixed-step one;
     * `published` false and `notice` set when the backend could not run dopri5 (WebGPU) and none
     * was asked for.
     */
    sampler: { name: 'dopri5' | 'heun' | 'euler'; steps: number | null; published: boolean; notice: string | null };
    /**
     * The networks' float types: `f16-weights` (weight matrices in f16, activations f32) on a
     * WebGPU adapter with shader-f16, else `f32`.
     */
    precision: 'f32' | 'f16-weights';
    checkpoints: Record<'vae' | 'sit', CheckpointReport & { tensors: number | null }>;
    queries: number;
    stats: { evaluations: number; accepted: number; rejected: number };
    frame: { centre: number[]; scale: number };
    fields: Record<string, FieldSummary>;
    /** The extraction's report, or null when no layout came out of the fields. */
    extraction: ExtractReport | null;
    extract_error: { name: string; kind: string | null; message: string } | null;
    /** Every candidate in seed order, as `squadgen remesh --json` lists them; `meshId` views its layout (null: none came out). */
    candidates: RemeshCandidate[];
    /** Index in `candidates` of the kept one (this result's mesh). */
    chosen: number;
  };
  info: MeshInfo;
  render: RenderBuffers;
  timings: { prepare_ms: number; nets_ms: number; extract_ms: number };
  /** The fields as extract_mesh.safetensors (cdf, dcdf, offset, offsetc, invT). */
  fields: Uint8Array<ArrayBuffer>;
}

export type ExportFormat = 'obj' | 'ply' | 'stl' | 'off' | 'gltf' | 'glb';

/** Thrown by every call: `name` is the Rust error type (MeshIoError, LayoutError, RecoverError, ...) or CancelledError. */
export class SquadGenError extends Error {
  constructor(info: { name?: string; kind?: string | null; message: string });
  kind: string | null;
}

/** What `ready` resolves with. */
export interface ReadyInfo {
  version: string;
  formats: string[];
  /** `threads`: the threaded wasm build (rayon on a pool of workers); `single`: the plain one. */
  build: 'threads' | 'single';
  /** rayon's pool size (1 in the plain build). */
  threads: number;
  /** Whether the worker is cross-origin isolated (the threaded build needs it). */
  crossOriginIsolated: boolean;
  /** Why a build tried first did not start, or null. */
  fallback: string | null;
}

export interface SquadGenClient {
  readonly supported: boolean;
  readonly ready: Promise<ReadyInfo>;
  /** What `ready` resolved with, once ready; else null. */
  readonly info: ReadyInfo | null;
  loadMesh(input: FileList | File[] | File | MeshSource, options?: { onProgress?: (p: Progress) => void }): Promise<LoadResult>;
  metrics(meshId: number, options?: { mode?: 'evaluation' | 'layout'; onProgress?: (p: Progress) => void }): Promise<MetricsResult>;
  recover(meshId: number, options?: { onProgress?: (p: Progress) => void }): Promise<RecoverResult>;
  cdf(
    meshId: number,
    options?: { repair?: boolean; densify?: number; color?: 'cdf' | 'dcdf'; onProgress?: (p: Progress) => void },
  ): Promise<CdfResult>;
  /** Quad extraction from per-triangle fields (.npz or .safetensors: cdf, dcdf, offset, offsetc). */
  extract(
    meshId: number,
    fields: File | { name: string; bytes: ArrayBuffer | Uint8Array },
    options?: { target?: RefineTarget; onProgress?: (p: Progress) => void },
  ): Promise<ExtractResult>;
  /** Remeshing with the networks (geometry module + nets module, WebGPU or CPU). */
  remesh(meshId: number, options: RemeshOptions): Promise<RemeshResult>;
  fetchCheckpoints(options: { vae: Checkpoint; sit: Checkpoint; download?: DownloadOptions; onProgress?: (p: Progress) => void }): Promise<CheckpointsResult>;
  /** A loaded mesh's info and render buffers again (to show a Remesh candidate). */
  view(meshId: number): Promise<LoadResult>;
  exportMesh(meshId: number, format: ExportFormat): Promise<Uint8Array<ArrayBuffer>>;
  freeMesh(meshId: number): Promise<{ meshId: number }>;
  cancel(): void;
}

export const supported: boolean;
export function createSquadGen(options?: { workerUrl?: string | URL }): SquadGenClient;
export function readFiles(files: FileList | File[]): Promise<Required<MeshSource>>;
export const SquadGen: Omit<SquadGenClient, 'info'>;
export function init(): Promise<ReadyInfo>;
export const loadMesh: SquadGenClient['loadMesh'];
export const metrics: SquadGenClient['metrics'];
export const recover: SquadGenClient['recover'];
export const cdf: SquadGenClient['cdf'];
export const extract: SquadGenClient['extract'];
export const remesh: SquadGenClient['remesh'];
export const fetchCheckpoints: SquadGenClient['fetchCheckpoints'];
/** The authors' released checkpoints under a hub endpoint (default https://huggingface.co; a mirror, or a fake hub in tests). */
export function releasedCheckpoints(endpoint?: string): { vae: { url: string }; sit: { url: string } };
export const view: SquadGenClient['view'];
export const exportMesh: SquadGenClient['exportMesh'];
export const freeMesh: SquadGenClient['freeMesh'];
export const cancel: SquadGenClient['cancel'];
export default SquadGen;
