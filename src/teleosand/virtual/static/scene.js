// The 3-D scene: a table, the part (its top coloured by the depth removed, like the layered
// test article of the thesis), the visible window's frame, and the sander. Units are metres,
// z up, x along the part. The part's top is unlit (MeshBasicMaterial) so that its colours are
// exactly the protocol's: the operator judges the layers by colour.

import * as THREE from "three";

const BASE_DEPTH = 0.02; // thickness of the part drawn below its lowest point, m
const HOVER = 0.004; // the pad's height above the part when lifted, m

export class SandingScene {
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color("#e8ebef");
    this.camera = new THREE.PerspectiveCamera(38, 1, 0.01, 10);
    this.camera.up.set(0, 0, 1);
    this.scene.add(new THREE.AmbientLight(0xffffff, 1.2));
    const sun = new THREE.DirectionalLight(0xffffff, 2.0);
    sun.position.set(-0.3, -0.6, 1.0);
    this.scene.add(sun);
    this.raycaster = new THREE.Raycaster();
    this.setupDone = false;
    this.frames = 0;
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
    this.renderer.setAnimationLoop(() => this.render());
  }

  resize() {
    const w = Math.max(this.container.clientWidth, 1);
    const h = Math.max(this.container.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = "100%";
    this.renderer.domElement.style.height = "100%";
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
  }

  clear() {
    if (this.group) this.scene.remove(this.group);
    this.group = new THREE.Group();
    this.scene.add(this.group);
  }

  // setup: the server's "trial" message.
  setup(setup) {
    this.clear();
    this.setupData = setup;
    const part = setup.part;
    const L = part.length, W = part.width;
    const hz = part.heights;
    this.heights = { nx: hz.nx, ny: hz.ny, z: Float32Array.from(hz.z), L, W };
    let zmin = Infinity;
    for (const v of this.heights.z) zmin = Math.min(zmin, v);
    const base = zmin - BASE_DEPTH;

    // The coloured top, a texture over the whole part at the window's display spacing.
    const win = setup.window;
    this.win = win;
    this.texW = Math.round(L / win.spacing) + 1;
    this.texH = Math.round(W / win.spacing) + 1;
    this.texData = new Uint8Array(this.texW * this.texH * 4);
    this.colours = {
      start: rgb(setup.colours.start), goal: rgb(setup.colours.goal),
      over: rgb(setup.colours.oversanded), outside: rgb(setup.colours.outside),
    };
    this.goal = setup.goal_depth;
    this.over = setup.oversanded_depth;
    this.showOver = setup.show_oversanded;
    this.depthScale = setup.depth_scale;
    this.colOffset = Math.round((win.x0 + L / 2) / win.spacing);
    this.rowOffset = Math.round((win.y0 + W / 2) / win.spacing);
    for (let r = 0; r < this.texH; r++) {
      for (let c = 0; c < this.texW; c++) this.#paint(r, c, this.colours.outside);
    }
    for (let r = 0; r < win.ny; r++) {
      for (let c = 0; c < win.nx; c++) this.#paint(r + this.rowOffset, c + this.colOffset, this.colours.start);
    }
    this.texture = new THREE.DataTexture(this.texData, this.texW, this.texH, THREE.RGBAFormat);
    this.texture.colorSpace = THREE.SRGBColorSpace;
    this.texture.magFilter = THREE.LinearFilter;
    this.texture.needsUpdate = true;
    this.top = new THREE.Mesh(this.#topGeometry(), new THREE.MeshBasicMaterial({ map: this.texture }));
    this.group.add(this.top);
    this.group.add(new THREE.Mesh(this.#wallGeometry(base),
      new THREE.MeshLambertMaterial({ color: "#9aa3ad", side: THREE.DoubleSide })));
    const table = new THREE.Mesh(new THREE.BoxGeometry(L * 3, W * 8, 0.02),
      new THREE.MeshLambertMaterial({ color: "#8a6a4a" }));
    table.position.set(0, W * 1.5, base - 0.01);
    this.group.add(table);
    this.group.add(this.#windowFrame(win));

    // The sander: pad, body and handle, its origin at the centre of the pad's face.
    const R = setup.pad_radius;
    this.sander = new THREE.Group();
    const pad = new THREE.Mesh(new THREE.CylinderGeometry(R, R, 0.012, 48),
      new THREE.MeshLambertMaterial({ color: "#202020" }));
    pad.rotation.x = Math.PI / 2;
    pad.position.z = 0.006;
    const body = new THREE.Mesh(new THREE.CylinderGeometry(0.72 * R, 0.85 * R, 0.05, 48),
      new THREE.MeshLambertMaterial({ color: "#2e9e44" }));
    body.rotation.x = Math.PI / 2;
    body.position.z = 0.012 + 0.025;
    const handle = new THREE.Mesh(new THREE.BoxGeometry(0.025, 0.025, 0.03),
      new THREE.MeshLambertMaterial({ color: "#333333" }));
    handle.position.z = 0.012 + 0.05 + 0.015;
    this.sander.add(pad, body, handle);
    this.group.add(this.sander);
    this.placeSander(0, false);

    const s = L / 0.25;
    // From the operator's side and above, so that the sander hides little of the window.
    this.camera.position.set(0, -0.2 * s, 0.25 * s);
    this.camera.lookAt(0, 0.012 * s, zmin * 0.5);
    this.setupDone = true;
  }

  #paint(r, c, col) {
    if (r < 0 || c < 0 || r >= this.texH || c >= this.texW) return;
    const i = 4 * (r * this.texW + c);
    this.texData[i] = col[0]; this.texData[i + 1] = col[1]; this.texData[i + 2] = col[2]; this.texData[i + 3] = 255;
  }

  heightAt(x, y) {
    const h = this.heights;
    const fx = ((x + h.L / 2) / h.L) * (h.nx - 1), fy = ((y + h.W / 2) / h.W) * (h.ny - 1);
    const j = Math.max(0, Math.min(h.nx - 2, Math.floor(fx))), i = Math.max(0, Math.min(h.ny - 2, Math.floor(fy)));
    const u = Math.max(0, Math.min(1, fx - j)), v = Math.max(0, Math.min(1, fy - i));
    const z = (ii, jj) => h.z[ii * h.nx + jj];
    return (1 - v) * ((1 - u) * z(i, j) + u * z(i, j + 1)) + v * ((1 - u) * z(i + 1, j) + u * z(i + 1, j + 1));
  }

  #topGeometry() {
    const h = this.heights;
    const pos = [], uv = [], idx = [];
    for (let i = 0; i < h.ny; i++) {
      for (let j = 0; j < h.nx; j++) {
        const x = -h.L / 2 + (h.L * j) / (h.nx - 1), y = -h.W / 2 + (h.W * i) / (h.ny - 1);
        pos.push(x, y, h.z[i * h.nx + j]);
        uv.push(j / (h.nx - 1), i / (h.ny - 1));
      }
    }
    for (let i = 0; i < h.ny - 1; i++) {
      for (let j = 0; j < h.nx - 1; j++) {
        const a = i * h.nx + j, b = a + 1, c = a + h.nx, d = c + 1;
        idx.push(a, b, d, a, d, c);
      }
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.Float32BufferAttribute(pos, 3));
    g.setAttribute("uv", new THREE.Float32BufferAttribute(uv, 2));
    g.setIndex(idx);
    g.computeVertexNormals();
    return g;
  }

  #wallGeometry(base) {
    const h = this.heights;
    const edges = [];
    const xs = (j) => -h.L / 2 + (h.L * j) / (h.nx - 1), ys = (i) => -h.W / 2 + (h.W * i) / (h.ny - 1);
    for (const i of [0, h.ny - 1]) edges.push([...Array(h.nx).keys()].map((j) => [xs(j), ys(i), h.z[i * h.nx + j]]));
    for (const j of [0, h.nx - 1]) edges.push([...Array(h.ny).keys()].map((i) => [xs(j), ys(i), h.z[i * h.nx + j]]));
    const pos = [], idx = [];
    for (const edge of edges) {
      const start = pos.length / 3;
      for (const [x, y, z] of edge) pos.push(x, y, z, x, y, base);
      for (let k = 0; k < edge.length - 1; k++) {
        const a = start + 2 * k;
        idx.push(a, a + 1, a + 3, a, a + 3, a + 2);
      }
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute("position", new THREE.Float32BufferAttribute(pos, 3));
    g.setIndex(idx);
    g.computeVertexNormals();
    return g;
  }

  #windowFrame(win) {
    const pts = [];
    const n = 40;
    const push = (x, y) => pts.push(new THREE.Vector3(x, y, this.heightAt(x, y) + 0.0004));
    for (let k = 0; k <= n; k++) push(win.x_min + ((win.x_max - win.x_min) * k) / n, win.y_min);
    for (let k = 0; k <= n; k++) push(win.x_max - ((win.x_max - win.x_min) * k) / n, win.y_max);
    push(win.x_min, win.y_min);
    return new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: "#111111" }));
  }

  placeSander(x, contact) {
    const dx = 0.002;
    const slope = (this.heightAt(x + dx, 0) - this.heightAt(x - dx, 0)) / (2 * dx);
    this.sander.position.set(x, 0, this.heightAt(x, 0) + (contact ? 0 : HOVER));
    this.sander.rotation.set(0, -Math.atan(slope), 0);
  }

  // frame: the server's "frame" message.
  update(frame) {
    if (!this.setupDone) return;
    this.placeSander(frame.x, frame.contact);
    if (frame.depth) this.#paintDepth(frame.depth);
    this.frames++;
  }

  #paintDepth(b64) {
    const bytes = Uint8Array.from(atob(b64), (ch) => ch.charCodeAt(0));
    const view = new DataView(bytes.buffer);
    const win = this.win, c = this.colours;
    const band = 0.1 * this.goal; // the layers' edges blend over a tenth of the goal depth
    for (let r = 0; r < win.ny; r++) {
      for (let k = 0; k < win.nx; k++) {
        const h = view.getUint16(2 * (r * win.nx + k), true) * this.depthScale;
        let col = mix(c.start, c.goal, smooth(this.goal - band, this.goal, h));
        if (this.showOver) col = mix(col, c.over, smooth(this.over - band, this.over, h));
        this.#paint(r + this.rowOffset, k + this.colOffset, col);
      }
    }
    this.texture.needsUpdate = true;
  }

  // The x on the part (m) under the pointer, or null.
  pointerToPartX(clientX, clientY) {
    if (!this.setupDone) return null;
    const rect = this.renderer.domElement.getBoundingClientRect();
    const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1, -((clientY - rect.top) / rect.height) * 2 + 1);
    this.raycaster.setFromCamera(ndc, this.camera);
    const hit = this.raycaster.intersectObject(this.top, false)[0];
    if (hit) return hit.point.x;
    const p = new THREE.Vector3();
    return this.raycaster.ray.intersectPlane(new THREE.Plane(new THREE.Vector3(0, 0, 1), 0), p) ? p.x : null;
  }

  render() {
    this.renderer.render(this.scene, this.camera);
  }
}

function rgb(hex) {
  const v = parseInt(hex.slice(1), 16);
  return [(v >> 16) & 255, (v >> 8) & 255, v & 255];
}
function smooth(a, b, x) { const t = Math.min(1, Math.max(0, (x - a) / (b - a))); return t * t * (3 - 2 * t); }
function mix(a, b, t) { return [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]; }
