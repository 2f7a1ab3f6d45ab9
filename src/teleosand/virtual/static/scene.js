// The 3D scene of a trial, drawn as two orthographic views of one scene on a calm, neutral
// background, so that nothing leans in perspective and the sander never hides more of the
// part than its own pad does:
// - above, the part seen straight down: its top coloured by the depth removed (the layered
//   test article of the thesis), the visible window's frame (view "window", ch. 7), and the
//   pad's outline, which changes when the pad is pressed onto the part and when it is lifted;
// - below, the part and the sander (pad, body, handle, to the pad's real radius) seen from
//   the side at the same scale and x, where the pad's 4 mm lift shows as a gap.
// Units are metres, z up, x along the part. The part's top is unlit (MeshBasicMaterial) so
// that its colours are exactly the protocol's: the operator judges the layers by colour.
// With the protocol's `swarf` on, dust gathers around the pad as material comes off and
// settles away over a few seconds (thesis sec. 8.2.3).
// A part filled with fairing compound (the trial's `surface`) is coloured by what remains of
// the filler instead (thesis ch. 1, "sweep and sand"): filler still there in its own colour,
// darker where it is thicker; the surface reached within the tolerance in the goal colour;
// below the tolerance, the over-sanded colour, always: it is the fault to avoid.

import * as THREE from "three";

const BASE_DEPTH = 0.02; // thickness of the part drawn below its lowest point, m
const HOVER = 0.004; // the pad's height above the part when lifted, m
const TOP = 1, SIDE = 2; // layers seen by one view only (layer 0: both)
const BACKGROUND = "#eef0f3", SIDE_BACKGROUND = "#e2e6eb";
// The sander's parts, m, beside the pad radius R: pad and backing plate, body, palm grip.
const PAD_THICKNESS = 0.008, BODY_HEIGHT = 0.042, GRIP_HEIGHT = 0.02;
const SANDER_HEIGHT = PAD_THICKNESS + BODY_HEIGHT + GRIP_HEIGHT;
// Swarf: how fast the dust clears (s), and how much one removed volume deposits.
const SWARF_CLEARS = 5.0;
const SWARF_PER_VOLUME = 8.0e9; // speckles per m^3 removed: 14 per mm of a 30 um pass of the pad
const SWARF_COLOUR = [176, 164, 142];

export class SandingScene {
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: false });
    this.renderer.setPixelRatio(1);
    this.renderer.outputColorSpace = THREE.SRGBColorSpace;
    this.renderer.setScissorTest(true);
    container.appendChild(this.renderer.domElement);
    this.sideLabel = document.createElement("span");
    this.sideLabel.className = "view-label";
    this.sideLabel.textContent = "Side view";
    container.appendChild(this.sideLabel);
    this.scene = new THREE.Scene();
    this.topCamera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0.01, 10);
    this.topCamera.position.set(0, 0, 2);
    this.topCamera.up.set(0, 1, 0);
    this.topCamera.lookAt(0, 0, 0);
    this.topCamera.layers.enable(TOP);
    this.sideCamera = new THREE.OrthographicCamera(-1, 1, 1, -1, 0.01, 10);
    this.sideCamera.position.set(0, -2, 0);
    this.sideCamera.up.set(0, 0, 1);
    this.sideCamera.lookAt(0, 0, 0);
    this.sideCamera.layers.enable(SIDE);
    const ambient = new THREE.AmbientLight(0xffffff, 1.4);
    const sun = new THREE.DirectionalLight(0xffffff, 1.8);
    sun.position.set(-0.4, -1.0, 0.8);
    for (const light of [ambient, sun]) { light.layers.enableAll(); this.scene.add(light); }
    this.setupDone = false;
    this.frames = 0;
    this.contact = null;
    this.layoutRect = null;
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
    this.last = performance.now();
    this.renderer.setAnimationLoop(() => this.render());
  }

  resize() {
    const w = Math.max(this.container.clientWidth, 1);
    const h = Math.max(this.container.clientHeight, 1);
    this.renderer.setSize(w, h, false);
    this.renderer.domElement.style.width = "100%";
    this.renderer.domElement.style.height = "100%";
    this.size = { w, h };
    if (this.setupDone) this.#layout();
  }

  // The two views' rectangles and scale: the part fills the width, the top view its width
  // with a margin, the side view the sander's height and the part's relief, at one scale.
  #layout() {
    const { w, h } = this.size;
    const L = this.heights.L, W = this.heights.W;
    const relief = this.zmax - this.zmin;
    const topSpan = 1.5 * W, sideSpan = relief + SANDER_HEIGHT + HOVER + 0.03;
    const s = Math.min((0.94 * w) / L, h / (topSpan + sideSpan)); // px per m
    const spare = h - s * (topSpan + sideSpan);
    const topH = Math.round(s * topSpan + 0.6 * spare), sideH = h - topH;
    this.layoutRect = { s, topH, sideH };
    const cam = this.topCamera;
    cam.left = -w / 2 / s; cam.right = w / 2 / s;
    cam.top = topH / 2 / s; cam.bottom = -topH / 2 / s;
    cam.updateProjectionMatrix();
    const side = this.sideCamera;
    const zc = 0.5 * (this.zmin - 0.012 + this.zmax + SANDER_HEIGHT + HOVER + 0.012);
    side.left = -w / 2 / s; side.right = w / 2 / s;
    side.top = sideH / 2 / s; side.bottom = -sideH / 2 / s;
    this.zc = zc;
    side.position.set(0, -2, zc);
    side.lookAt(0, 0, zc);
    side.updateProjectionMatrix();
    this.sideLabel.style.top = `${topH + 6}px`;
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
    this.zmin = Infinity; this.zmax = -Infinity;
    for (const v of this.heights.z) { this.zmin = Math.min(this.zmin, v); this.zmax = Math.max(this.zmax, v); }
    const base = this.zmin - BASE_DEPTH;

    // The coloured top, a texture over the whole part at the display spacing.
    const win = setup.window;
    this.win = win;
    this.wholePart = setup.view === "whole-part";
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
    this.surface = setup.surface || null;
    this.pendingRemaining = null;
    if (this.surface) {
      const sc = this.surface.colours;
      Object.assign(this.colours, {
        fillerThin: rgb(sc.filler_thin), fillerThick: rgb(sc.filler_thick), unknown: rgb(sc.unknown),
      });
    }
    for (let r = 0; r < this.texH; r++) {
      for (let c = 0; c < this.texW; c++) this.#paint(this.texData, r, c, this.colours.outside, 255);
    }
    if (this.surface) {
      this.#paintRemaining(this.surface.remaining_excess);
    } else {
      for (let r = 0; r < win.ny; r++) {
        for (let c = 0; c < win.nx; c++) this.#paint(this.texData, r + this.rowOffset, c + this.colOffset, this.colours.start, 255);
      }
    }
    this.texture = dataTexture(this.texData, this.texW, this.texH);
    const top = new THREE.Mesh(this.#topGeometry(), new THREE.MeshBasicMaterial({ map: this.texture }));
    this.top = top;
    this.group.add(top);
    const walls = new THREE.Mesh(this.#wallGeometry(base),
      new THREE.MeshLambertMaterial({ color: "#a7afb8", side: THREE.DoubleSide }));
    walls.layers.set(SIDE);
    this.group.add(walls);
    this.group.add(onLayer(this.#outline(), TOP));
    if (!this.wholePart) this.group.add(onLayer(this.#windowFrame(win), TOP));

    // Swarf: a dust layer just above the top, as transparent as no dust at all.
    this.swarf = setup.swarf ? { data: new Uint8Array(this.texW * this.texH * 4), last: null, amount: 0 } : null;
    if (this.swarf) {
      for (let i = 0; i < this.texW * this.texH; i++) this.swarf.data.set(SWARF_COLOUR, 4 * i);
      this.swarf.texture = dataTexture(this.swarf.data, this.texW, this.texH);
      const dust = new THREE.Mesh(this.#topGeometry(0.0006), new THREE.MeshBasicMaterial({
        map: this.swarf.texture, transparent: true, depthWrite: false }));
      this.group.add(onLayer(dust, TOP));
    }

    const R = setup.pad_radius;
    this.R = R;
    this.marker = this.#padMarker(R);
    this.group.add(this.marker);
    this.sander = this.#sander(R);
    this.group.add(this.sander);
    this.contact = null;
    this.placeSander(0, false);
    this.setupDone = true;
    this.#layout();
  }

  // The sander from the side: pad and backing plate, the round body, a palm grip on top.
  #sander(R) {
    const g = new THREE.Group();
    const dark = new THREE.MeshLambertMaterial({ color: "#2b2f33" });
    const pad = new THREE.Mesh(new THREE.CylinderGeometry(R, R, PAD_THICKNESS, 48), dark);
    pad.rotation.x = Math.PI / 2;
    pad.position.z = PAD_THICKNESS / 2;
    const body = new THREE.Mesh(new THREE.CylinderGeometry(0.62 * R, 0.9 * R, BODY_HEIGHT, 48),
      new THREE.MeshLambertMaterial({ color: "#2e9e44" }));
    body.rotation.x = Math.PI / 2;
    body.position.z = PAD_THICKNESS + BODY_HEIGHT / 2;
    const grip = new THREE.Mesh(new THREE.SphereGeometry(0.62 * R, 32, 12, 0, 2 * Math.PI, 0, Math.PI / 2), dark);
    grip.rotation.x = Math.PI / 2;
    grip.scale.set(1, GRIP_HEIGHT / (0.62 * R), 1);
    grip.position.z = PAD_THICKNESS + BODY_HEIGHT;
    // the abrasive disc under the pad, and the dust port out of the body's side
    const disc = new THREE.Mesh(new THREE.CylinderGeometry(R, R, 0.0015, 48),
      new THREE.MeshLambertMaterial({ color: "#c9b48a" }));
    disc.rotation.x = Math.PI / 2;
    disc.position.z = 0.00075;
    const port = new THREE.Mesh(new THREE.CylinderGeometry(0.16 * R, 0.16 * R, 0.9 * R, 24), dark);
    port.rotation.z = Math.PI / 2;
    port.position.set(-0.95 * R, 0, PAD_THICKNESS + 0.3 * BODY_HEIGHT);
    const grey = new THREE.MeshLambertMaterial({ color: "#6c737a" });
    const band = new THREE.Mesh(new THREE.CylinderGeometry(0.86 * R, 0.86 * R, 0.004, 48), grey);
    band.rotation.x = Math.PI / 2;
    band.position.z = PAD_THICKNESS + 0.2 * BODY_HEIGHT;
    for (const m of [pad, disc, body, band, grip, port]) { m.layers.set(SIDE); g.add(m); }
    return g;
  }

  // The pad from above: its outline and a light veil over what it covers, and a shadow
  // that stands off when the pad is lifted.
  #padMarker(R) {
    const g = new THREE.Group();
    const ring = (r0, r1, colour, opacity) => new THREE.Mesh(new THREE.RingGeometry(r0, r1, 64),
      new THREE.MeshBasicMaterial({ color: colour, transparent: opacity < 1, opacity, depthTest: false }));
    this.veil = new THREE.Mesh(new THREE.CircleGeometry(R, 64),
      new THREE.MeshBasicMaterial({ color: "#1c1f22", transparent: true, opacity: 0.18, depthTest: false }));
    this.shadow = ring(0.9 * R, R + 0.0012, "#000000", 0.25);
    this.rim = ring(R - 0.0016, R, "#1c1f22", 1);
    this.grip = ring(0.0, 0.1 * R, "#1c1f22", 0.6);
    for (const m of [this.shadow, this.veil, this.rim, this.grip]) { m.renderOrder = 5; m.layers.set(TOP); g.add(m); }
    return g;
  }

  #paint(data, r, c, col, alpha) {
    if (r < 0 || c < 0 || r >= this.texH || c >= this.texW) return;
    const i = 4 * (r * this.texW + c);
    data[i] = col[0]; data[i + 1] = col[1]; data[i + 2] = col[2]; data[i + 3] = alpha;
  }

  heightAt(x, y) {
    const h = this.heights;
    const fx = ((x + h.L / 2) / h.L) * (h.nx - 1), fy = ((y + h.W / 2) / h.W) * (h.ny - 1);
    const j = Math.max(0, Math.min(h.nx - 2, Math.floor(fx))), i = Math.max(0, Math.min(h.ny - 2, Math.floor(fy)));
    const u = Math.max(0, Math.min(1, fx - j)), v = Math.max(0, Math.min(1, fy - i));
    const z = (ii, jj) => h.z[ii * h.nx + jj];
    return (1 - v) * ((1 - u) * z(i, j) + u * z(i, j + 1)) + v * ((1 - u) * z(i + 1, j) + u * z(i + 1, j + 1));
  }

  #topGeometry(lift = 0) {
    const h = this.heights;
    const pos = [], uv = [], idx = [];
    for (let i = 0; i < h.ny; i++) {
      for (let j = 0; j < h.nx; j++) {
        const x = -h.L / 2 + (h.L * j) / (h.nx - 1), y = -h.W / 2 + (h.W * i) / (h.ny - 1);
        pos.push(x, y, h.z[i * h.nx + j] + lift);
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

  #loop(x0, x1, y0, y1, colour) {
    const pts = [];
    const n = 40;
    const push = (x, y) => pts.push(new THREE.Vector3(x, y, this.heightAt(x, y) + 0.0004));
    for (let k = 0; k <= n; k++) push(x0 + ((x1 - x0) * k) / n, y0);
    for (let k = 0; k <= n; k++) push(x1 - ((x1 - x0) * k) / n, y1);
    push(x0, y0);
    return new THREE.Line(new THREE.BufferGeometry().setFromPoints(pts), new THREE.LineBasicMaterial({ color: colour }));
  }

  #outline() {
    const h = this.heights;
    return this.#loop(-h.L / 2, h.L / 2, -h.W / 2, h.W / 2, "#59626c");
  }

  #windowFrame(win) {
    return this.#loop(win.x_min, win.x_max, win.y_min, win.y_max, "#111111");
  }

  placeSander(x, contact) {
    const dx = 0.002;
    const slope = (this.heightAt(x + dx, 0) - this.heightAt(x - dx, 0)) / (2 * dx);
    const z = this.heightAt(x, 0);
    this.sander.position.set(x, 0, z + (contact ? 0 : HOVER));
    this.sander.rotation.set(0, -Math.atan(slope), 0);
    this.marker.position.set(x, 0, this.zmax + 0.002);
    if (contact !== this.contact) {
      this.contact = contact;
      // Pressed: a solid rim and a close shadow; lifted: a light rim, its shadow off to one side.
      this.rim.material.color.set(contact ? "#1c1f22" : "#ffffff");
      this.veil.material.opacity = contact ? 0.22 : 0.08;
      this.shadow.position.set(contact ? 0 : 0.003, contact ? 0 : -0.003, 0);
      this.shadow.material.opacity = contact ? 0.35 : 0.2;
    }
  }

  // frame: the server's "frame" message.
  update(frame) {
    if (!this.setupDone) return;
    this.placeSander(frame.x, frame.contact);
    this.x = frame.x;
    if (frame.depth || frame.remaining_excess) this.#paintDepth(frame.depth, frame.remaining_excess);
    this.frames++;
  }

  #paintDepth(b64, remaining) {
    const win = this.win, c = this.colours;
    const band = 0.1 * this.goal; // the layers' edges blend over a tenth of the goal depth
    if (this.surface) {
      // A filled part is coloured by the remaining excess, the newest map painted once per
      // drawn frame (maps may come faster than the page draws); the depth only raises dust.
      if (remaining) this.pendingRemaining = remaining;
      if (this.swarf && b64) this.#addSwarf(decodeCounts(b64, win.nx * win.ny));
      return;
    }
    const counts = decodeCounts(b64, win.nx * win.ny);
    for (let r = 0; r < win.ny; r++) {
      for (let k = 0; k < win.nx; k++) {
        const h = counts[r * win.nx + k] * this.depthScale;
        let col = mix(c.start, c.goal, smooth(this.goal - band, this.goal, h));
        if (this.showOver) col = mix(col, c.over, smooth(this.over - band, this.over, h));
        this.#paint(this.texData, r + this.rowOffset, k + this.colOffset, col, 255);
      }
    }
    this.texture.needsUpdate = true;
    if (this.swarf) this.#addSwarf(counts);
  }

  // The shown region by its remaining excess (the frame's `remaining_excess`, m above the
  // surface: low + count * scale; the unknown count where the map has a hole).
  #paintRemaining(b64) {
    const win = this.win, s = this.surface;
    const counts = decodeCounts(b64, win.nx * win.ny);
    for (let r = 0; r < win.ny; r++) {
      for (let k = 0; k < win.nx; k++) {
        const n = counts[r * win.nx + k];
        const col = n === s.unknown ? this.colours.unknown : this.#surfaceColour(s.remaining_low + n * s.remaining_scale);
        this.#paint(this.texData, r + this.rowOffset, k + this.colOffset, col, 255);
      }
    }
  }

  // The colour of a point with `h` m of filler left (negative: below the nominal surface).
  #surfaceColour(h) {
    const s = this.surface, c = this.colours, tol = s.tolerance;
    // the classes' edges blend over a quarter of the tolerance (two counts at least)
    const band = Math.max(0.25 * tol, 2 * s.remaining_scale);
    const t = Math.min(1, Math.max(0, (h - tol) / Math.max(s.thickest - tol, band)));
    let col = mix(c.goal, mix(c.fillerThin, c.fillerThick, t), smooth(tol, tol + band, h));
    col = mix(col, c.over, smooth(-tol, -tol - band, h));
    return col;
  }

  // Dust in proportion to the volume removed since the last map, around the pad.
  #addSwarf(counts) {
    const s = this.swarf;
    if (s.last) {
      let removed = 0;
      for (let i = 0; i < counts.length; i++) removed += Math.max(0, counts[i] - s.last[i]);
      const volume = removed * this.depthScale * this.win.spacing * this.win.spacing;
      s.amount += volume * SWARF_PER_VOLUME;
      const R = this.R, sp = this.win.spacing, L = this.heights.L, W = this.heights.W;
      while (s.amount >= 1) {
        s.amount -= 1;
        const a = 2 * Math.PI * Math.random(), r = R * (0.4 + 1.1 * Math.sqrt(Math.random()));
        const x = this.x + r * Math.cos(a), y = r * Math.sin(a);
        const c0 = Math.round((x + L / 2) / sp), r0 = Math.round((y + W / 2) / sp);
        const size = 1 + Math.floor(2 * Math.random());
        for (let dr = 0; dr < size; dr++) {
          for (let dc = 0; dc < size; dc++) {
            const rr = r0 + dr, cc = c0 + dc;
            if (rr < 0 || cc < 0 || rr >= this.texH || cc >= this.texW) continue;
            const i = 4 * (rr * this.texW + cc) + 3;
            s.data[i] = Math.min(235, s.data[i] + 150);
          }
        }
      }
    }
    s.last = counts;
  }

  #settleSwarf(dt) {
    const s = this.swarf;
    const keep = Math.exp(-dt / SWARF_CLEARS);
    let any = false;
    for (let i = 3; i < s.data.length; i += 4) {
      if (s.data[i]) { s.data[i] = Math.floor(s.data[i] * keep); any = true; }
    }
    if (any) s.texture.needsUpdate = true;
  }

  // How much of the part's top the dust covers now, 0..1 (for tests and the experimenter).
  swarfCover() {
    if (!this.swarf) return 0;
    let sum = 0;
    for (let i = 3; i < this.swarf.data.length; i += 4) sum += this.swarf.data[i];
    return sum / (255 * this.texW * this.texH);
  }

  // The x on the part (m) under the pointer, or null: both views share one x scale.
  pointerToPartX(clientX, clientY) {
    if (!this.setupDone) return null;
    const rect = this.renderer.domElement.getBoundingClientRect();
    return (clientX - rect.left - rect.width / 2) / this.layoutRect.s;
  }

  // Where a point of the part's top (m) is drawn in the page (CSS px), for tests.
  partToPage(x, y) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const { s, topH } = this.layoutRect;
    return [rect.left + rect.width / 2 + x * s, rect.top + topH / 2 - y * s];
  }

  // Where a point (x, z, m) of the side view is drawn in the page (CSS px), for tests.
  sideToPage(x, z) {
    const rect = this.renderer.domElement.getBoundingClientRect();
    const { s, topH, sideH } = this.layoutRect;
    return [rect.left + rect.width / 2 + x * s, rect.top + topH + sideH / 2 - (z - this.zc) * s];
  }

  // The pad's height above the part under its centre, m (0 in contact; the lift if not).
  padLift() {
    return this.sander.position.z - this.heightAt(this.sander.position.x, 0);
  }

  render() {
    const now = performance.now();
    const dt = Math.min(0.5, (now - this.last) / 1000);
    this.last = now;
    if (this.swarf) this.#settleSwarf(dt);
    if (this.pendingRemaining && this.setupDone) {
      this.#paintRemaining(this.pendingRemaining);
      this.pendingRemaining = null;
      this.texture.needsUpdate = true;
    }
    const { w, h } = this.size;
    const r = this.renderer;
    if (!this.setupDone) {
      r.setViewport(0, 0, w, h); r.setScissor(0, 0, w, h);
      r.setClearColor(BACKGROUND);
      r.clear();
      return;
    }
    const { topH, sideH } = this.layoutRect;
    // WebGL's viewport counts from the bottom: the side view first, then the top view.
    r.setViewport(0, 0, w, sideH); r.setScissor(0, 0, w, sideH);
    r.setClearColor(SIDE_BACKGROUND);
    r.render(this.scene, this.sideCamera);
    r.setViewport(0, sideH, w, topH); r.setScissor(0, sideH, w, topH);
    r.setClearColor(BACKGROUND);
    r.render(this.scene, this.topCamera);
  }
}

function onLayer(obj, layer) { obj.layers.set(layer); return obj; }
function dataTexture(data, w, h) {
  const t = new THREE.DataTexture(data, w, h, THREE.RGBAFormat);
  t.colorSpace = THREE.SRGBColorSpace;
  t.magFilter = THREE.LinearFilter;
  t.needsUpdate = true;
  return t;
}
function rgb(hex) {
  const v = parseInt(hex.slice(1), 16);
  return [(v >> 16) & 255, (v >> 8) & 255, v & 255];
}
// The counts of a streamed map: base64 of little-endian uint16, row by row.
function decodeCounts(b64, n) {
  const bytes = Uint8Array.from(atob(b64), (ch) => ch.charCodeAt(0));
  const view = new DataView(bytes.buffer);
  const counts = new Uint16Array(n);
  for (let i = 0; i < n; i++) counts[i] = view.getUint16(2 * i, true);
  return counts;
}
function smooth(a, b, x) { const t = Math.min(1, Math.max(0, (x - a) / (b - a))); return t * t * (3 - 2 * t); }
function mix(a, b, t) { return [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t, a[2] + (b[2] - a[2]) * t]; }
