// The 3D scene: each case's robot from its visuals, posed from frames.link_poses; the support
// sole, the CoP trace on it, the free feet's paths with their positions at the constraint
// instants, and the position targets. World = the support frame, z up (src/viewer/README.md).
import {
  WebGLRenderer, Scene, PerspectiveCamera, Group, Mesh, Color, Vector3, Quaternion,
  MeshStandardMaterial, MeshBasicMaterial, LineBasicMaterial, LineDashedMaterial,
  BoxGeometry, CylinderGeometry, SphereGeometry, CapsuleGeometry, OctahedronGeometry, CircleGeometry,
  BufferGeometry, Float32BufferAttribute, Line, LineLoop, LineSegments,
  HemisphereLight, DirectionalLight, GridHelper, Box3,
} from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { caseColor, locate, sampleRow, caseTime } from './data.js';

const BACKGROUND = 0xeef0f3;
const ROBOT_GREY = 0x8a94a6;
const TARGET_COLOR = 0xff8c00;
const UP = new Vector3(0, 1, 0);

function poseOf(p) {   // [px, py, pz, qx, qy, qz, qw]
  return [new Vector3(p[0], p[1], p[2]), new Quaternion(p[3], p[4], p[5], p[6]).normalize()];
}

/// One visual as a mesh in its link's frame (URDF conventions: cylinders along z, centred).
function visualMesh(v, material) {
  let geom, extra = null;
  switch (v.type) {
    case 'box': geom = new BoxGeometry(v.size[0], v.size[1], v.size[2]); break;
    case 'sphere': geom = new SphereGeometry(v.radius, 20, 12); break;
    case 'cylinder':
      geom = new CylinderGeometry(v.radius, v.radius, v.length, 20);
      extra = new Quaternion().setFromAxisAngle(new Vector3(1, 0, 0), Math.PI / 2);  // three's y → z
      break;
    case 'capsule': {
      const a = new Vector3(...v.from), b = new Vector3(...v.to);
      const d = b.clone().sub(a), len = d.length();
      geom = len > 1e-9 ? new CapsuleGeometry(v.radius, len, 6, 14) : new SphereGeometry(v.radius, 16, 10);
      const m = new Mesh(geom, material);
      m.position.copy(a.add(b).multiplyScalar(0.5));
      if (len > 1e-9) m.quaternion.setFromUnitVectors(UP, d.normalize());
      const g = new Group(); g.add(m);
      return placed(g, v.origin);
    }
    default: throw new Error(`MOTOPT_VIEW: visual type "${v.type}" unknown (box, cylinder, sphere, capsule)`);
  }
  const m = new Mesh(geom, material);
  if (extra) m.quaternion.copy(extra);
  const g = new Group(); g.add(m);
  return placed(g, v.origin);
}

function placed(obj, origin) {
  if (origin) { const [p, q] = poseOf(origin); obj.position.copy(p); obj.quaternion.copy(q); }
  return obj;
}

function polyline(points, material, loop = false) {
  const g = new BufferGeometry();
  g.setAttribute('position', new Float32BufferAttribute(points.flat(), 3));
  const l = loop ? new LineLoop(g, material) : new Line(g, material);
  if (material.isLineDashedMaterial) l.computeLineDistances();
  return l;
}

/// Everything drawn for one case, in one group the side-by-side layout shifts along y.
class CaseView {
  constructor(c, index) {
    this.c = c; this.index = index;
    this.root = new Group();
    this.color = new Color(caseColor(index));
    const ghost = index > 0;
    const materials = new Map();
    this.materials = materials;
    const material = (rgba) => {   // case 0 in its own colours; later cases tinted and see-through
      const key = ghost ? 'ghost' : (rgba ? rgba.join(',') : 'grey');
      if (!materials.has(key)) {
        materials.set(key, ghost
          ? new MeshStandardMaterial({ color: this.color, transparent: true, opacity: 0.38, depthWrite: false, roughness: 0.7,
              polygonOffset: true, polygonOffsetFactor: 2, polygonOffsetUnits: 2 })   // behind case 0 where they coincide
          : new MeshStandardMaterial({ color: rgba ? new Color(rgba[0], rgba[1], rgba[2]) : ROBOT_GREY,
              transparent: !!rgba && rgba[3] < 1, opacity: rgba ? rgba[3] : 1, roughness: 0.6, metalness: 0.1 }));
      }
      return materials.get(key);
    };
    this.links = c.links.map((l) => {
      const g = new Group();
      for (const v of l.visuals) g.add(visualMesh(v, material(v.color)));
      if (ghost) g.renderOrder = 1;
      this.root.add(g);
      return g;
    });
    this.linkIndex = new Map(c.links.map((l, i) => [l.name, i]));

    if (c.sole) {   // the support sole, its CoP trace and a dot at the current CoP, drawn through the foot
      const s = c.sole, z = s.z;
      const onTop = (o) => { o.material.depthTest = false; o.renderOrder = 3; return o; };
      this.root.add(onTop(polyline([[s.x[0], s.y[0], z], [s.x[1], s.y[0], z], [s.x[1], s.y[1], z], [s.x[0], s.y[1], z]],
        new LineBasicMaterial({ color: 0x39424e }), true)));
      const sole = new Mesh(new BoxGeometry(s.x[1] - s.x[0], s.y[1] - s.y[0], 0.001),
        new MeshBasicMaterial({ color: 0xc9ced6, transparent: true, opacity: 0.5, depthWrite: false }));
      sole.position.set((s.x[0] + s.x[1]) / 2, (s.y[0] + s.y[1]) / 2, z - 0.001);
      this.root.add(sole);
      const cop = c.series.cop.filter((r) => r[0] !== null).map((r) => [r[0], r[1], z]);
      if (cop.length > 1) this.root.add(onTop(polyline(cop, new LineBasicMaterial({ color: this.color }))));
      this.copDot = onTop(new Mesh(new CircleGeometry(0.007, 16), new MeshBasicMaterial({ color: this.color })));
      this.copDot.position.z = z;
      this.root.add(this.copDot);
    }
    for (const f of c.feet || []) {   // the free foot's path, its position at each constraint instant
      this.root.add(polyline(f.path, new LineDashedMaterial({ color: this.color, dashSize: 0.02, gapSize: 0.012 })));
      const dot = new SphereGeometry(0.012, 12, 8), dotMat = new MeshBasicMaterial({ color: this.color });
      for (const ti of c.instants || []) {
        const m = new Mesh(dot, dotMat);
        m.position.fromArray(sampleRow(c.frames.t, f.path, ti));
        this.root.add(m);
      }
    }
    const tgt = new OctahedronGeometry(0.025);
    const tgtMat = new MeshBasicMaterial({ color: TARGET_COLOR, wireframe: true });
    for (const t of c.targets || []) {
      const m = new Mesh(tgt, tgtMat);
      m.position.fromArray(t.position);
      this.root.add(m);
    }
  }

  setTime(t) {
    const c = this.c, tc = caseTime(c, t), ts = c.frames.t;
    const [i, w] = locate(ts, tc);
    const a = c.frames.link_poses[i], b = c.frames.link_poses[Math.min(i + 1, ts.length - 1)];
    const qa = new Quaternion(), qb = new Quaternion();
    this.links.forEach((g, l) => {
      const k = 7 * l;
      g.position.set(a[k] + w * (b[k] - a[k]), a[k + 1] + w * (b[k + 1] - a[k + 1]), a[k + 2] + w * (b[k + 2] - a[k + 2]));
      qa.set(a[k + 3], a[k + 4], a[k + 5], a[k + 6]).normalize();
      qb.set(b[k + 3], b[k + 4], b[k + 5], b[k + 6]).normalize();
      g.quaternion.slerpQuaternions(qa, qb, w);
    });
    if (this.copDot) {
      const cop = sampleRow(ts, c.series.cop, tc);
      this.copDot.visible = cop[0] !== null;
      if (cop[0] !== null) this.copDot.position.set(cop[0], cop[1], this.copDot.position.z);
    }
  }

  /// World position of a link origin as drawn (layout offset included).
  linkWorld(name) {
    const i = this.linkIndex.get(name);
    if (i === undefined) return null;
    return this.links[i].getWorldPosition(new Vector3());
  }

  /// y extent of the robot over the motion, for the side-by-side offset.
  extentY() {
    const box = new Box3();
    const keep = this.root.position.clone();
    this.root.position.set(0, 0, 0);
    for (const tt of [0, this.c.tf / 2, this.c.tf]) {
      this.setTime(tt); this.root.updateMatrixWorld(true);
      for (const g of this.links) box.expandByObject(g);
    }
    this.root.position.copy(keep);
    return box;
  }
}

export class SceneView {
  constructor(container, view) {
    this.container = container;
    this.renderer = new WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(window.devicePixelRatio || 1);
    this.renderer.setClearColor(BACKGROUND);
    this.canvas = this.renderer.domElement;
    this.canvas.id = 'motopt-scene';
    this.canvas.tabIndex = 0;
    container.appendChild(this.canvas);

    this.scene = new Scene();
    this.scene.add(new HemisphereLight(0xffffff, 0x8d8778, 1.6));
    const sun = new DirectionalLight(0xffffff, 1.8);
    sun.position.set(2, -3, 4);
    this.scene.add(sun);

    this.cases = view.cases.map((c, i) => new CaseView(c, i));
    for (const cv of this.cases) this.scene.add(cv.root);
    const boxes = this.cases.map((cv) => cv.extentY());
    this.width = Math.max(...boxes.map((b) => b.max.y - b.min.y)) + 0.15;
    this.bounds = boxes.reduce((acc, b) => acc.union(b), new Box3());

    const floorZ = view.cases[0].sole ? view.cases[0].sole.z : this.bounds.min.z;
    const grid = new GridHelper(4, 40, 0xc8cdd5, 0xdadee4);
    grid.rotation.x = Math.PI / 2;   // three's grid lies in xz; the world floor is xy
    grid.position.z = floorZ - 0.002;
    this.scene.add(grid);

    this.camera = new PerspectiveCamera(35, 1, 0.01, 50);
    this.camera.up.set(0, 0, 1);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.addEventListener('change', () => this.render());
    this.layout('overlay');
    this.resize();
    new ResizeObserver(() => { this.resize(); this.render(); }).observe(container);
  }

  /// 'overlay': all cases in one place (later ones ghosted); 'side': case k shifted by k·width in y.
  layout(mode) {
    this.mode = mode;
    this.cases.forEach((cv, k) => {
      cv.root.position.set(0, mode === 'side' ? -k * this.width : 0, 0);
      const ghost = cv.materials.get('ghost');   // see-through only where it overlays case 0
      if (ghost) { ghost.opacity = mode === 'side' ? 0.85 : 0.38; ghost.depthWrite = mode === 'side'; }
    });
    const n = mode === 'side' ? this.cases.length : 1;
    const b = this.bounds;
    const center = new Vector3((b.min.x + b.max.x) / 2, (b.min.y + b.max.y) / 2 - (n - 1) * this.width / 2,
      (b.min.z + b.max.z) / 2);
    const size = Math.max(b.max.z - b.min.z, (b.max.y - b.min.y) + (n - 1) * this.width, 0.5);
    const dist = 0.62 * size / Math.tan((35 / 2) * Math.PI / 180);
    const dir = new Vector3(0.42, -0.85, 0.38).normalize();   // from the robot's right, in front, above
    this.camera.position.copy(center).addScaledVector(dir, dist);
    this.controls.target.copy(center);
    this.controls.update();
  }

  resize() {
    const w = this.container.clientWidth, h = this.container.clientHeight;
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / Math.max(h, 1);
    this.camera.updateProjectionMatrix();
  }

  setTime(t) { for (const cv of this.cases) cv.setTime(t); }

  render() { this.renderer.render(this.scene, this.camera); }

  /// The link origin in CSS pixels of the canvas, {x, y}; null for an unknown case or link.
  project(caseIndex, linkName) {
    const cv = this.cases[caseIndex];
    if (!cv) return null;
    cv.root.updateMatrixWorld(true);
    const p = cv.linkWorld(linkName);
    if (!p) return null;
    this.camera.updateMatrixWorld();
    p.project(this.camera);
    return { x: (p.x + 1) / 2 * this.canvas.clientWidth, y: (1 - p.y) / 2 * this.canvas.clientHeight };
  }
}
