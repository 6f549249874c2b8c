// The 3D view: three.js with OrbitControls (orbit, zoom, pan), the mesh shaded flat so quads
// read as quads, an optional wireframe of the polygon edges (not the triangulation), faces
// coloured per chart in random colours as the paper draws them or by a per-vertex colour map
// (the CDF), and irregular vertices as dots.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

/** Creates the view inside `container`; returns null when WebGL is unavailable. */
export function createViewer(container) {
  let renderer;
  try {
    renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  } catch (e) {
    console.warn('WebGL unavailable', e);
    return null;
  }
  renderer.setPixelRatio(window.devicePixelRatio);
  renderer.setClearColor(0xf4f5f7);
  container.appendChild(renderer.domElement);

  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
  camera.position.set(1.2, 0.8, 2.4); // a three-quarter view reads shape better than head-on
  scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 1.6));
  const key = new THREE.DirectionalLight(0xffffff, 1.8);
  key.position.set(1, 2, 3);
  camera.add(key); // the light follows the camera so the side one looks at is always lit
  scene.add(camera);

  const controls = new OrbitControls(camera, renderer.domElement);
  controls.enableDamping = true;

  const group = new THREE.Group();
  scene.add(group);
  let wireframe = null;
  let wireframeVisible = true;

  function resize() {
    const w = Math.max(1, container.clientWidth);
    const h = Math.max(1, container.clientHeight);
    renderer.setSize(w, h, false);
    camera.aspect = w / h;
    camera.updateProjectionMatrix();
  }
  new ResizeObserver(resize).observe(container);
  resize();
  renderer.setAnimationLoop(() => {
    controls.update();
    renderer.render(scene, camera);
  });

  function clear() {
    for (const child of [...group.children]) {
      group.remove(child);
      child.geometry.dispose();
      child.material.dispose();
    }
    wireframe = null;
  }

  /** Frames the camera on a bounding sphere, keeping the current view direction. */
  function frame(sphere) {
    const r = sphere.radius || 1;
    const dir = camera.position.clone().sub(controls.target).normalize();
    if (!Number.isFinite(dir.x) || dir.lengthSq() === 0) dir.set(0, 0, 1);
    const dist = r / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2));
    controls.target.copy(sphere.center);
    camera.position.copy(sphere.center).addScaledVector(dir, dist * 1.1);
    camera.near = dist / 100;
    camera.far = dist * 100;
    camera.updateProjectionMatrix();
    controls.update();
  }

  return {
    /**
     * Shows a mesh from the worker's render buffers; `faceCharts` (per face) colours faces by
     * chart, `irregularVertices` marks vertices; `keepView` keeps the camera where it is.
     */
    show({ positions, triangles, triangleFaces, edges, faceCharts, irregularVertices, vertexColors }, { keepView = false } = {}) {
      clear();
      const base = new THREE.BufferGeometry();
      base.setAttribute('position', new THREE.BufferAttribute(positions, 3));
      base.setIndex(new THREE.BufferAttribute(triangles, 1));
      // Non-indexed so each triangle has its own vertices: flat normals and per-face colours.
      const surface = base.toNonIndexed();
      base.dispose();
      surface.computeVertexNormals();
      const material = new THREE.MeshStandardMaterial({
        color: 0xb8c4d6,
        flatShading: true,
        roughness: 0.8,
        metalness: 0,
        side: THREE.DoubleSide,
        polygonOffset: true, // push faces back so the wireframe is not hidden in them
        polygonOffsetFactor: 1,
        polygonOffsetUnits: 1,
      });
      if (vertexColors?.length) {
        // Per-vertex colours (the CDF colour map), bytes in sRGB.
        const colors = new Float32Array(triangles.length * 3);
        const c = new THREE.Color();
        for (let i = 0; i < triangles.length; i++) {
          const v = 3 * triangles[i];
          c.setRGB(vertexColors[v] / 255, vertexColors[v + 1] / 255, vertexColors[v + 2] / 255, THREE.SRGBColorSpace);
          c.toArray(colors, 3 * i);
        }
        surface.setAttribute('color', new THREE.BufferAttribute(colors, 3));
        material.color.set(0xffffff);
        material.vertexColors = true;
      } else if (faceCharts) {
        const colors = new Float32Array(triangles.length * 3);
        const c = new THREE.Color();
        for (let t = 0; t < triangleFaces.length; t++) {
          chartColor(faceCharts[triangleFaces[t]], c);
          for (let k = 0; k < 3; k++) c.toArray(colors, (3 * t + k) * 3);
        }
        surface.setAttribute('color', new THREE.BufferAttribute(colors, 3));
        material.color.set(0xffffff);
        material.vertexColors = true;
      }
      group.add(new THREE.Mesh(surface, material));

      const lines = new THREE.BufferGeometry();
      lines.setAttribute('position', new THREE.BufferAttribute(positions, 3));
      lines.setIndex(new THREE.BufferAttribute(edges, 1));
      wireframe = new THREE.LineSegments(lines, new THREE.LineBasicMaterial({ color: 0x1d2533, transparent: true, opacity: 0.55 }));
      wireframe.visible = wireframeVisible;
      group.add(wireframe);

      if (irregularVertices?.length) {
        const pts = new THREE.BufferGeometry();
        pts.setAttribute('position', new THREE.BufferAttribute(positions, 3));
        pts.setIndex(new THREE.BufferAttribute(irregularVertices, 1));
        const dots = new THREE.Points(pts, new THREE.PointsMaterial({ color: 0xd62828, size: 7, sizeAttenuation: false, depthTest: true }));
        group.add(dots);
      }

      surface.computeBoundingSphere();
      if (!keepView) frame(surface.boundingSphere);
    },
    /** Shows or hides the polygon edges. */
    setWireframe(visible) {
      wireframeVisible = visible;
      if (wireframe) wireframe.visible = visible;
    },
    clear,
  };
}

/** A stable random colour for chart `id` (a multiplicative hash, so neighbours differ). */
function chartColor(id, out) {
  let h = Math.imul(id + 1, 0x9e3779b1) >>> 0;
  h ^= h >>> 15;
  const hue = (h % 3600) / 3600;
  const sat = 0.55 + ((h >>> 12) % 30) / 100;
  const light = 0.55 + ((h >>> 20) % 20) / 100;
  return out.setHSL(hue, sat, light, THREE.SRGBColorSpace);
}
