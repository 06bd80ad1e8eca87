// dexl replay viewer: draws the scene `dexl` computed (bodies, finger links from
// forward kinematics, contact points, force vectors coloured by their cone margin)
// with three.js, embedded in this page, and plays it with a time slider.
// `#selftest` steps the slider itself and writes its verdict into the title.
const text = (id) => document.getElementById(id).textContent;
const el = (id) => document.getElementById(id);
const selftest = location.hash === '#selftest';

function verdict(result) {
  const out = el('selftest');
  out.textContent = JSON.stringify(result);
  out.hidden = !selftest;
  document.title = 'dexl-selftest: ' + (result.ok ? 'ok' : 'fail');
}

try {
  // three.js from the page itself: the core as a blob URL, the module importing it.
  const blobUrl = (src) => URL.createObjectURL(new Blob([src], { type: 'text/javascript' }));
  const coreUrl = blobUrl(text('three-core'));
  const THREE = await import(blobUrl(text('three-module').replaceAll('./three.core.min.js', coreUrl)));
  main(THREE, JSON.parse(text('dexl-scene')));
} catch (e) {
  window.dexlErrors.push(String(e && e.stack ? e.stack : e));
  if (selftest) verdict({ ok: false, errors: window.dexlErrors });
}

function main(THREE, S) {
  const frames = S.frames;
  const last = frames.length - 1;
  const size = S.size;
  document.title = 'dexl replay: ' + S.title;
  el('title').textContent = S.title;
  el('source').textContent = S.source;
  el('scale').textContent = S.force_m_per_n > 0
    ? 'arrows: 1 N = ' + (S.force_m_per_n * 1000).toPrecision(3) + ' mm (largest force ' + S.max_force.toPrecision(4) + ' N)'
    : 'no contact force in this run';

  const view = el('view');
  const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
  renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
  renderer.setClearColor(0xf4f5f7, 1);
  view.appendChild(renderer.domElement);
  const scene = new THREE.Scene();
  const camera = new THREE.PerspectiveCamera(35, 1, size * 0.01, size * 400);
  camera.up.set(0, 0, 1);
  const sky = new THREE.HemisphereLight(0xffffff, 0x707a88, 2.2);
  sky.position.set(0, 0, 1);
  scene.add(sky);
  const sun = new THREE.DirectionalLight(0xffffff, 1.8);
  sun.position.set(1, -1.5, 2.5);
  scene.add(sun);

  // Bodies: the objects move with the frames, the fixtures stay.
  function geometry(s) {
    switch (s.kind) {
      case 'sphere': return new THREE.SphereGeometry(s.radius, 48, 24);
      case 'cylinder':
        return new THREE.CylinderGeometry(s.radius, s.radius, s.height, 48).rotateX(Math.PI / 2);
      case 'ellipsoid': return new THREE.SphereGeometry(1, 48, 24).scale(s.axes[0], s.axes[1], s.axes[2]);
      case 'box': return new THREE.BoxGeometry(s.size[0], s.size[1], s.size[2]);
      case 'plane': return new THREE.PlaneGeometry(size * 12, size * 12);
      case 'cone':
        return new THREE.ConeGeometry(s.radius, s.height, 48).rotateX(Math.PI / 2).translate(0, 0, s.height / 2);
      case 'torus': return new THREE.TorusGeometry(s.major, s.minor, 24, 64);
      case 'plate_with_hole': {
        const [x, y, z] = s.size;
        const outline = new THREE.Shape();
        outline.moveTo(-x / 2, -y / 2);
        outline.lineTo(x / 2, -y / 2);
        outline.lineTo(x / 2, y / 2);
        outline.lineTo(-x / 2, y / 2);
        outline.lineTo(-x / 2, -y / 2);
        const hole = new THREE.Path();
        hole.absarc(0, 0, s.hole_radius, 0, Math.PI * 2, true);
        outline.holes.push(hole);
        return new THREE.ExtrudeGeometry(outline, { depth: z, bevelEnabled: false, curveSegments: 48 })
          .translate(0, 0, -z / 2);
      }
      default: return null;
    }
  }
  const setPose = (o, p) => {
    o.position.set(p[0], p[1], p[2]);
    o.quaternion.set(p[4], p[5], p[6], p[3]);
  };
  const objects = [];
  for (const b of S.bodies) {
    const g = geometry(b.shape);
    const object = b.kind === 'object';
    const plane = b.shape.kind === 'plane';
    const material = new THREE.MeshStandardMaterial({
      color: object ? 0xd9822b : plane ? 0xc9ced6 : 0x8a94a6,
      roughness: 0.6,
      metalness: 0.05,
      transparent: !object,
      opacity: object ? 1 : plane ? 0.5 : 0.42,
      depthWrite: object,
      side: plane ? THREE.DoubleSide : THREE.FrontSide,
    });
    const mesh = g ? new THREE.Mesh(g, material) : new THREE.Group();
    if (g && !plane) {
      const edges = new THREE.LineSegments(new THREE.EdgesGeometry(g, 25),
        new THREE.LineBasicMaterial({ color: object ? 0x7a4310 : 0x4a5260 }));
      mesh.add(edges);
    }
    mesh.name = b.name;
    setPose(mesh, b.pose);
    scene.add(mesh);
    if (object) objects.push({ mesh, pose: b.pose });
  }
  // The pose of every object at every frame: the frame's own for the moved object,
  // the last one it had for the others.
  const poses = [];
  let now = objects.map((o) => o.pose);
  for (const f of frames) {
    now = now.slice();
    if (f.o < now.length) now[f.o] = [...f.p, ...f.q];
    poses.push(now);
  }

  // Fingers: links between the link-frame origins, joints, the fingertip, the
  // contact point and the force on the object.
  const palette = [0x3b6fd8, 0x8e44ad, 0x16a085, 0xb03a2e, 0x2c3e50, 0x7d6608];
  const Y = new THREE.Vector3(0, 1, 0);
  const unitCylinder = new THREE.CylinderGeometry(1, 1, 1, 20);
  const unitSphere = new THREE.SphereGeometry(1, 24, 12);
  // A cone of height 1 with its base at y = 0 and its apex at y = 1.
  const unitCone = new THREE.ConeGeometry(1, 1, 20).translate(0, 0.5, 0);
  const fingers = S.fingers.map((info, i) => {
    const color = palette[i % palette.length];
    const material = new THREE.MeshStandardMaterial({ color, roughness: 0.5, metalness: 0.1 });
    const group = new THREE.Group();
    scene.add(group);
    const radius = info.radius > 0 ? info.radius : size * 0.06;
    const link = Math.max(size * 0.05, radius * 0.45);
    const links = [];
    const joints = [];
    const tip = new THREE.Mesh(unitSphere, material);
    tip.scale.setScalar(radius);
    group.add(tip);
    // Contact points and forces are drawn over everything: they sit inside the
    // fingertips and often along a link.
    const onTop = (m) => { m.renderOrder = 10; return m; };
    const contact = onTop(new THREE.Mesh(unitSphere,
      new THREE.MeshBasicMaterial({ color: 0x111111, depthTest: false, transparent: true })));
    contact.scale.setScalar(size * 0.05);
    scene.add(contact);
    const arrowMaterial = new THREE.MeshBasicMaterial({ color: 0xff0000, depthTest: false, transparent: true });
    const arrow = new THREE.Group();
    const shaft = onTop(new THREE.Mesh(unitCylinder, arrowMaterial));
    const head = onTop(new THREE.Mesh(unitCone, arrowMaterial));
    arrow.add(shaft, head);
    scene.add(arrow);
    return { info, material, group, link, links, joints, tip, contact, arrow, shaft, head, arrowMaterial };
  });
  function placeSegment(mesh, a, b, r) {
    const d = b.clone().sub(a);
    const len = d.length();
    mesh.visible = len > 1e-9;
    if (!mesh.visible) return;
    mesh.position.copy(a).addScaledVector(d, 0.5);
    mesh.quaternion.setFromUnitVectors(Y, d.divideScalar(len));
    mesh.scale.set(r, len, r);
  }
  const marginColor = (r, slipping) =>
    new THREE.Color().setHSL(slipping || r <= 0 ? 0 : (120 * r) / 360, 0.9, r > 0.5 ? 0.35 : 0.45);

  function showFinger(F, e) {
    const pts = (e.l || []).map((p) => new THREE.Vector3(p[0], p[1], p[2]));
    F.group.visible = pts.length > 0;
    if (pts.length > 0) {
      while (F.links.length < pts.length - 1) {
        const m = new THREE.Mesh(unitCylinder, F.material);
        F.group.add(m);
        F.links.push(m);
        const j = new THREE.Mesh(unitSphere, F.material);
        j.scale.setScalar(F.link * 1.35);
        F.group.add(j);
        F.joints.push(j);
      }
      for (let s = 0; s < F.links.length; s++) {
        const on = s < pts.length - 1;
        F.links[s].visible = on;
        F.joints[s].visible = on;
        if (!on) continue;
        placeSegment(F.links[s], pts[s], pts[s + 1], F.link);
        F.joints[s].position.copy(pts[s]);
      }
      F.tip.position.copy(pts[pts.length - 1]);
    }
    const c = new THREE.Vector3(e.c[0], e.c[1], e.c[2]);
    F.contact.visible = true;
    F.contact.position.copy(c);
    const f = new THREE.Vector3(e.f[0], e.f[1], e.f[2]);
    const len = f.length() * S.force_m_per_n;
    F.arrow.visible = len > 1e-9;
    if (F.arrow.visible) {
      const dir = f.normalize();
      // The arrow ends at the contact: the finger pushes the object there.
      F.arrow.position.copy(c).addScaledVector(dir, -len);
      F.arrow.quaternion.setFromUnitVectors(Y, dir);
      const head = Math.min(len * 0.35, size * 0.35);
      const r = size * 0.035;
      F.shaft.scale.set(r, len - head, r);
      F.shaft.position.set(0, (len - head) / 2, 0);
      F.head.scale.set(r * 2.6, head, r * 2.6);
      F.head.position.set(0, len - head, 0);
      F.arrowMaterial.color.copy(marginColor(e.r, e.s));
    }
  }

  // Camera: around the middle of everything, dragged to turn, wheel to zoom.
  const box = new THREE.Box3();
  for (const b of S.bodies) if (b.shape.kind !== 'plane') box.expandByPoint(new THREE.Vector3(b.pose[0], b.pose[1], b.pose[2]));
  for (const k of [0, last]) {
    const f = frames[k];
    if (!f) continue;
    box.expandByPoint(new THREE.Vector3(f.p[0], f.p[1], f.p[2]));
    for (const e of f.f) for (const p of e.l || []) box.expandByPoint(new THREE.Vector3(p[0], p[1], p[2]));
  }
  if (box.isEmpty()) box.expandByPoint(new THREE.Vector3());
  const target = box.getCenter(new THREE.Vector3());
  // Far enough for the whole scene, and for the largest object alone to fit.
  let distance = Math.max((box.getSize(new THREE.Vector3()).length() / 2 + size) * 2.6, size * 4.2);
  let azimuth = -0.95;
  let elevation = 0.32;
  function placeCamera() {
    camera.position.set(
      target.x + distance * Math.cos(elevation) * Math.cos(azimuth),
      target.y + distance * Math.cos(elevation) * Math.sin(azimuth),
      target.z + distance * Math.sin(elevation));
    camera.lookAt(target);
  }
  let drag = null;
  renderer.domElement.addEventListener('pointerdown', (e) => { drag = [e.clientX, e.clientY]; });
  window.addEventListener('pointerup', () => { drag = null; });
  window.addEventListener('pointermove', (e) => {
    if (!drag) return;
    azimuth -= (e.clientX - drag[0]) * 0.008;
    elevation = Math.max(-1.5, Math.min(1.5, elevation + (e.clientY - drag[1]) * 0.008));
    drag = [e.clientX, e.clientY];
    placeCamera();
    render();
  });
  renderer.domElement.addEventListener('wheel', (e) => {
    e.preventDefault();
    distance *= Math.exp(e.deltaY * 0.001);
    placeCamera();
    render();
  }, { passive: false });

  const render = () => renderer.render(scene, camera);
  function resize() {
    const w = Math.max(view.clientWidth, 1);
    const h = Math.max(view.clientHeight, 1);
    renderer.setSize(w, h);
    camera.aspect = w / h;
    // The scene a little right of the middle, clear of the panel at the top left.
    camera.setViewOffset(w, h, -0.14 * w, -0.04 * h, w, h);
    camera.updateProjectionMatrix();
    render();
  }

  // The slider, play/pause and speed.
  const slider = el('slider');
  slider.max = String(Math.max(last, 0));
  let current = -1;
  const label = (m) => 'move ' + (m.index + 1) + ' of ' + S.moves.length + (m.kind ? ': ' + m.kind : '') +
    (m.object ? ' ' + m.object : '') + (m.tasks.length ? ' (in ' + m.tasks.join(' → ') + ')' : '');
  function show(k) {
    if (frames.length === 0) {
      // A run without a move: the bodies where the script put them.
      el('time').textContent = 'no step: the run has no move';
      render();
      return;
    }
    k = Math.max(0, Math.min(last, k | 0));
    current = k;
    const f = frames[k];
    poses[k].forEach((p, o) => setPose(objects[o].mesh, p));
    const seen = new Set();
    for (const e of f.f) {
      showFinger(fingers[e.i], e);
      seen.add(e.i);
    }
    fingers.forEach((F, i) => {
      if (seen.has(i)) return;
      F.group.visible = false;
      F.contact.visible = false;
      F.arrow.visible = false;
    });
    slider.value = String(k);
    el('time').textContent = 't = ' + f.t.toFixed(3) + ' s, step ' + (k + 1) + ' of ' + frames.length;
    const m = f.m === null ? null : S.moves[f.m];
    el('move').textContent = m ? label(m) : '';
    el('stop').textContent = m ? '— stopped at t = ' + m.end.toFixed(3) + ' s: ' + m.stop : '';
    el('fingers').textContent = f.f.map((e) => {
      const name = fingers[e.i].info.name;
      const force = Math.hypot(e.f[0], e.f[1], e.f[2]);
      return name + ': ' + force.toFixed(3) + ' N, margin ' + e.g.toFixed(3) + ' N' + (e.s ? ' (slipping)' : '');
    }).join('\n');
    render();
  }
  slider.addEventListener('input', () => {
    if (frames.length === 0) return;
    show(Number(slider.value));
    clock = frames[current].t;
  });
  let playing = false;
  let clock = frames.length ? frames[0].t : 0;
  let before = null;
  const speed = () => Number(el('speed').value);
  function frameAt(t) {
    let lo = 0;
    let hi = last;
    while (lo < hi) {
      const mid = (lo + hi + 1) >> 1;
      if (frames[mid].t <= t) lo = mid; else hi = mid - 1;
    }
    return lo;
  }
  function tick(ts) {
    if (!playing) return;
    if (before !== null) clock += ((ts - before) / 1000) * speed();
    before = ts;
    const k = frameAt(clock);
    show(k);
    if (k >= last) { setPlaying(false); return; }
    requestAnimationFrame(tick);
  }
  function setPlaying(on) {
    playing = on && frames.length > 1;
    el('play').textContent = playing ? 'pause' : 'play';
    before = null;
    if (playing) {
      if (current >= last) clock = frames[0].t;
      requestAnimationFrame(tick);
    }
  }
  el('play').addEventListener('click', () => setPlaying(!playing));
  window.addEventListener('resize', resize);

  placeCamera();
  resize();
  const start = /^#frame=(\d+)$/.exec(location.hash);
  const at = /^#t=([0-9.]+)$/.exec(location.hash);
  show(start ? Number(start[1]) : at ? frameAt(Number(at[1])) : 0);
  if (selftest) runSelftest();

  // The self-test: step the slider as a user would, and look at every picture.
  function pixels() {
    const gl = renderer.getContext();
    const w = gl.drawingBufferWidth;
    const h = gl.drawingBufferHeight;
    const px = new Uint8Array(w * h * 4);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, px);
    let painted = 0;
    let hash = 0;
    for (let i = 0; i < px.length; i += 4) {
      if (Math.abs(px[i] - 0xf4) + Math.abs(px[i + 1] - 0xf5) + Math.abs(px[i + 2] - 0xf7) > 24) painted++;
      hash = (Math.imul(hash, 31) + px[i] + (px[i + 1] << 8) + (px[i + 2] << 16)) >>> 0;
    }
    return { painted, total: w * h, hash };
  }
  function runSelftest() {
    if (frames.length === 0) {
      const p = pixels();
      const errors = window.dexlErrors.slice();
      const painted = p.painted / p.total;
      verdict({ ok: errors.length === 0 && painted > 0.01, frames: 0, fingers: fingers.length,
        distinct: 1, steps: [], painted, errors });
      return;
    }
    const targets = [...new Set([0, Math.floor(last / 3), Math.floor((2 * last) / 3), last])];
    const steps = [];
    for (const k of targets) {
      slider.value = String(k);
      slider.dispatchEvent(new Event('input', { bubbles: true }));
      const p = pixels();
      steps.push({
        frame: k,
        shown: current,
        t: frames[current].t,
        move: el('move').textContent,
        stop: el('stop').textContent,
        painted: p.painted / p.total,
        hash: p.hash,
      });
    }
    const distinct = new Set(steps.map((s) => s.hash)).size;
    const errors = window.dexlErrors.slice();
    const ok = errors.length === 0 && frames.length > 0 &&
      steps.every((s) => s.shown === s.frame && s.painted > 0.01 && s.move !== '') &&
      (targets.length < 2 || distinct > 1);
    verdict({ ok, frames: frames.length, fingers: fingers.length, distinct, steps, errors });
  }
}
