// Tandem's web viewer: the live server's world (WebSocket /view, commands on /control,
// docs/protocol.md) or, in a replay.html, frames recorded by `tandem run` (window.TANDEM_REPLAY).
// World frame: Z up, metres, like the server.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

const PROTOCOL = 1;
const replay = window.TANDEM_REPLAY ?? null;
const $ = (id) => document.getElementById(id);

// renderer, camera, lights, ground
THREE.Object3D.DEFAULT_UP.set(0, 0, 1);
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setSize(window.innerWidth, window.innerHeight);
renderer.shadowMap.enabled = true;
$('view').appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x1b1d22);
const camera = new THREE.PerspectiveCamera(50, window.innerWidth / window.innerHeight, 0.05, 200);
camera.up.set(0, 0, 1);
camera.position.set(4.5, -4.5, 2.4);
const controls = new OrbitControls(camera, renderer.domElement);
controls.target.set(0, 0, 0.9);
controls.update();
let dirty = true;  // render only when something changed: software GL is slow
controls.addEventListener('change', () => { dirty = true; });
scene.add(new THREE.HemisphereLight(0xdde4ff, 0x303030, 0.9));
const sun = new THREE.DirectionalLight(0xffffff, 1.6);
sun.position.set(3, -2, 8);
sun.castShadow = true;
sun.shadow.mapSize.set(1024, 1024);
Object.assign(sun.shadow.camera, { left: -8, right: 8, top: 8, bottom: -8, near: 0.5, far: 30 });
scene.add(sun, sun.target);
const ground = new THREE.Mesh(new THREE.PlaneGeometry(60, 60),
                              new THREE.MeshStandardMaterial({ color: 0x3a3d44, roughness: 1 }));
ground.receiveShadow = true;
scene.add(ground);
const grid = new THREE.GridHelper(60, 60, 0x666a74, 0x4a4d55);
grid.rotation.x = Math.PI / 2;  // into the XY plane (Z up)
grid.position.z = 0.001;
scene.add(grid);

// y = 1 kinematic (blue) ... y = 0 dynamic (red)
const BLUE = new THREE.Color(0x3070ff), RED = new THREE.Color(0xff3838);
const colourOf = (y) => RED.clone().lerp(BLUE, Math.min(1, Math.max(0, y)));
// x = 1 the example pose q_exp (green) ... x = 0 the performer's q_rt (white): the LS axis
const GREEN = new THREE.Color(0x30c060), WHITE = new THREE.Color(0xe8e8e8);
const lsColourOf = (x) => WHITE.clone().lerp(GREEN, Math.min(1, Math.max(0, x)));

// one mesh per body in its body frame: a capsule from `from` to `to`, or the foot's box
function bodyMesh(b, material) {
  const group = new THREE.Group();
  let mesh;
  if (b.box) {
    mesh = new THREE.Mesh(new THREE.BoxGeometry(2 * b.box.half[0], 2 * b.box.half[1], 2 * b.box.half[2]), material);
    mesh.position.fromArray(b.box.center);
    const q = b.box.rotation;
    mesh.quaternion.set(q[1], q[2], q[3], q[0]);
  } else {
    const from = new THREE.Vector3().fromArray(b.from), to = new THREE.Vector3().fromArray(b.to);
    const axis = to.clone().sub(from);
    const length = axis.length();
    mesh = new THREE.Mesh(new THREE.CapsuleGeometry(Math.max(b.radius, 0.01), length, 4, 12), material);
    mesh.position.copy(from).add(to).multiplyScalar(0.5);
    if (length > 1e-6) mesh.quaternion.setFromUnitVectors(new THREE.Vector3(0, 1, 0), axis.normalize());
  }
  mesh.castShadow = material.opacity === 1;
  group.add(mesh);
  return group;
}

let world = null;  // {characters: [{name, bodies: [Group], ghosts: [Group]}], objects: [Mesh]}
let selected = null;  // {character, body}
function buildScene(desc) {
  if (world) for (const o of world.all) scene.remove(o);
  world = { characters: [], objects: [], all: [] };
  desc.characters.forEach((c, ci) => {
    const ch = { name: c.name, bodies: [], ghosts: [], names: c.bodies.map((b) => b.name) };
    const ghostMaterial = new THREE.MeshStandardMaterial({ color: 0xe0e0ff, transparent: true, opacity: 0.22, depthWrite: false });
    c.bodies.forEach((b, bi) => {
      const mat = new THREE.MeshStandardMaterial({ color: BLUE, roughness: 0.6 });
      mat.opacity = 1;
      const g = bodyMesh(b, mat);
      g.userData = { character: ci, body: bi };
      g.children[0].userData = g.userData;
      const ghost = bodyMesh(b, ghostMaterial);
      ch.bodies.push(g);
      ch.ghosts.push(ghost);
      world.all.push(g, ghost);
      scene.add(g, ghost);
    });
    world.characters.push(ch);
  });
  desc.objects.forEach((o) => {
    let geometry;
    if (o.shape === 'box') geometry = new THREE.BoxGeometry(2 * o.size[0], 2 * o.size[1], 2 * o.size[2]);
    else if (o.shape === 'capsule') geometry = new THREE.CapsuleGeometry(o.size[0], 2 * o.size[1], 4, 12).rotateX(Math.PI / 2);
    else geometry = new THREE.SphereGeometry(o.size[0], 20, 14);
    const mesh = new THREE.Mesh(geometry, new THREE.MeshStandardMaterial({ color: o.dynamic ? 0xffc040 : 0x8a8f99 }));
    mesh.castShadow = true;
    world.objects.push(mesh);
    world.all.push(mesh);
    scene.add(mesh);
  });
}

function place(object, a, i) {
  object.position.set(a[i], a[i + 1], a[i + 2]);
  object.quaternion.set(a[i + 4], a[i + 5], a[i + 6], a[i + 3]);
}

// each body by its KD weight y, or by its LS weight x where the character has an LS policy and
// the panel asks for it; the selected body lit
function colourBodies(s) {
  s.characters.forEach((c, ci) => {
    const byX = c.ls && $('colour').value === 'x';
    world.characters[ci]?.bodies.forEach((g, b) => {
      const sel = selected && selected.character === ci && selected.body === b;
      g.children[0].material.color.copy(byX ? lsColourOf(c.ls.x[b]) : colourOf(c.y[b]));
      g.children[0].material.emissive.set(sel ? 0x404040 : 0x000000);
    });
  });
  dirty = true;
}

// error history for the plot: per character, the last 300 samples [m]
const history = [];
let lastState = null;
function applyState(s) {
  if (!world) return;
  lastState = s;
  s.characters.forEach((c, ci) => {
    const ch = world.characters[ci];
    if (!ch) return;
    ch.bodies.forEach((g, b) => place(g, c.bodies, 7 * b));
    ch.ghosts.forEach((g, b) => place(g, c.target, 7 * b));
    (history[ci] ??= []).push(c.error);
    if (history[ci].length > 300) history[ci].shift();
  });
  // the LS policies: what q_exp is doing (the colour choice appears once a character has one)
  hud.ls = s.characters.filter((c) => c.ls).map((c) => {
    const clock = c.ls.following === null ? 'on its own clock'
      : c.ls.following ? 'following the performer' : 'not recognized';
    return `${c.name}: ${c.ls.action || 'example'} ${clock} at ${c.ls.example_time.toFixed(2)} s`;
  });
  if (hud.ls.length) $('colour_row').style.display = '';
  // supervised characters: the active controller, and whether physics has the character
  hud.controllers = s.characters.filter((c) => c.controller).map((c) =>
    `${c.name}: ${c.controller} (${c.dynamic ? 'dynamic' : 'kinematic'})`);
  colourBodies(s);
  world.objects.forEach((m, o) => place(m, s.objects, 7 * o));
  if (s.characters.length) {
    // the camera and the light follow the first character's pelvis over the ground
    const root = s.characters[0].bodies;
    const follow = new THREE.Vector3(root[0], root[1], 0.9).sub(controls.target).multiplyScalar(0.1);
    controls.target.add(follow);
    camera.position.add(follow);
    controls.update();
    sun.target.position.set(root[0], root[1], 0);
    sun.position.set(root[0] + 3, root[1] - 2, 8);
  }
  dirty = true;
  drawPlot();
}

function drawPlot() {
  const cv = $('plot'), g = cv.getContext('2d');
  g.clearRect(0, 0, cv.width, cv.height);
  g.fillStyle = '#aab';
  g.fillText('tracking error [cm]', 6, 12);
  const top = Math.max(5, ...history.flat().map((e) => 100 * e));
  g.fillText(top.toFixed(0), cv.width - 24, 12);
  const colours = ['#7fd4ff', '#ffb070', '#b0ff90', '#ff90d0'];
  history.forEach((h, ci) => {
    g.strokeStyle = colours[ci % colours.length];
    g.beginPath();
    h.forEach((e, i) => {
      const x = (i / 300) * cv.width, y = cv.height - 4 - (100 * e / top) * (cv.height - 20);
      i ? g.lineTo(x, y) : g.moveTo(x, y);
    });
    g.stroke();
  });
}

// the event log: the last few events (launches, throws, pushes, falls, contacts between bodies
// and objects; the feet's every touch of the ground would drown the rest)
const eventLog = [];
function noteEvents(events) {
  for (const e of events ?? []) {
    if (e.kind === 'contact_begin' && e.detail.endsWith('touches ground')) continue;
    eventLog.push(`${e.time.toFixed(2)} s  ${e.kind}  ${e.who ? e.who + ': ' : ''}${e.detail}`);
  }
  if (!events?.length) return;
  while (eventLog.length > 8) eventLog.shift();
  $('events').textContent = eventLog.join('\n');
  dirty = true;
}
// The events of a state message without parsing the whole message: they are its last field, and
// every state's events count even when the page skips the state itself.
function noteEventsOf(data) {
  const at = data.lastIndexOf('"events":[');
  if (at < 0 || data.startsWith('"events":[]', at)) return;
  try {
    noteEvents(JSON.parse('{' + data.slice(at)).events);
  } catch (e) {
    // a state we cannot read is the server's bug; the next state replaces it
  }
}

// HUD
const hud = { time: 0, rtf: 0, latency: null, states: 0, paused: false, ls: [], controllers: [] };
function drawHud() {
  const lat = hud.latency === null ? '–' : `${hud.latency.toFixed(1)} ms`;
  $('hud').textContent = `sim time ${hud.time.toFixed(2)} s\nreal-time factor ${hud.rtf.toFixed(2)}\n` +
    `latency ${lat}\nstates ${hud.states}${hud.paused ? '\nPAUSED' : ''}` +
    hud.ls.map((line) => '\nLS ' + line).join('') +
    hud.controllers.map((line) => '\ncontroller ' + line).join('');
}

// live: /view for the state, /control for commands
let control = null;
let latestState = null;  // the newest unparsed state message
const pending = new Map();
function send(cmd) {
  if (control && control.readyState === 1) control.send(JSON.stringify(cmd));
}
function connect() {
  const base = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host;
  const view = new WebSocket(base + '/view');
  view.onopen = () => view.send(JSON.stringify({ type: 'hello', protocol: PROTOCOL, client: 'viewer' }));
  // a heartbeat, so the server's idle timeout never mistakes a quiet viewer for a dead one
  const beat = setInterval(() => { if (view.readyState === 1) view.send('{"type":"ping"}'); }, 2000);
  view.onmessage = (ev) => {
    // states are only kept here and parsed once per animation frame, so a page slower than the
    // state rate skips states instead of queueing them (and falling ever further behind)
    if (ev.data.startsWith('{"type":"state"')) {
      latestState = ev.data;
      noteEventsOf(ev.data);
      hud.states++;
      return;
    }
    const m = JSON.parse(ev.data);
    if (m.type === 'welcome') $('status').textContent = 'connected';
    else if (m.type === 'scene') buildScene(m);
  };
  view.onclose = () => {
    $('status').textContent = 'disconnected';
    clearInterval(beat);
    if (control) control.close();
    setTimeout(connect, 1000);
  };
  control = new WebSocket(base + '/control');
  control.onopen = () => control.send(JSON.stringify({ type: 'hello', protocol: PROTOCOL, client: 'viewer' }));
  control.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === 'pong' && pending.has(m.id)) {
      hud.latency = performance.now() - pending.get(m.id);
      pending.delete(m.id);
    } else if (m.type === 'error') {
      $('status').textContent = `error: ${m.why}`;
    }
  };
  let pingId = 0;
  setInterval(() => {
    if (control.readyState !== 1) return;
    pending.set(++pingId, performance.now());
    send({ type: 'ping', id: pingId });
  }, 500);
}

const characterName = () => (world && world.characters[selected ? selected.character : 0]?.name) ?? '';
const bodyName = () => (selected ? world.characters[selected.character].names[selected.body] : 'thorax');

// The replay's controller switches as marks over the scrubber, each at its frame, coloured by its
// transition (K→D, D→K, K→K, D→D); a click goes there.
const transitionClass = { 'K->D': 'kd', 'D->K': 'dk', 'K->K': 'kk', 'D->D': 'dd' };
function markSwitches(seek) {
  const marks = $('switches');
  marks.replaceChildren();
  const last = Math.max(1, replay.frames.length - 1);
  // switches close in time would cover each other: each mark takes the first row where the
  // previous mark is far enough to its left
  const rowEnds = [];
  replay.frames.forEach((s, f) => {
    for (const e of s.events ?? []) {
      if (e.kind !== 'controller_switch') continue;
      const kind = e.detail.slice(0, 4);
      const m = document.createElement('div');
      m.className = 'mark ' + (transitionClass[kind] ?? '');
      const at = (100 * f) / last;
      let row = rowEnds.findIndex((end) => at - end >= 6);
      if (row < 0) row = Math.min(rowEnds.length, 2);
      rowEnds[row] = at;
      m.style.left = `${at}%`;
      m.style.bottom = `${16 * row}px`;
      m.textContent = kind.replace('->', '→');
      m.title = `${e.time.toFixed(2)} s  ${e.who}: ${e.detail}`;
      m.dataset.frame = String(f);
      m.onclick = () => seek(f);
      marks.appendChild(m);
    }
  });
}

// replay: a timeline over recorded states
function startReplay() {
  $('status').textContent = 'replay';
  // a recording: no server to throw, push or tune
  for (const id of ['throw', 'push', 'alpha', 'kp', 'kq', 'y']) $(id).closest('div, label').style.display = 'none';
  $('pause').textContent = 'play/pause';
  buildScene(replay.scene);
  const scrub = $('scrub');
  $('timeline').style.display = 'block';
  scrub.max = replay.frames.length - 1;
  let frame = 0, playing = true, last = performance.now();
  const show = (f) => {
    frame = f;
    scrub.value = f;
    const s = replay.frames[f];
    hud.time = s.time; hud.rtf = 1; hud.states = f + 1; hud.paused = !playing;
    applyState(s);
    if (playing) noteEvents(s.events);
    window.tandemState = s;
  };
  scrub.oninput = () => { playing = false; show(Number(scrub.value)); };
  markSwitches((f) => { playing = false; show(f); });
  $('pause').onclick = () => { playing = !playing; };
  $('step').onclick = () => { playing = false; show(Math.min(frame + 1, replay.frames.length - 1)); };
  $('reset').onclick = () => show(0);
  const rate = replay.rate ?? 60;
  const tick = (now) => {
    if (playing && now - last >= 1000 / rate) {
      last = now;
      show((frame + 1) % replay.frames.length);
    }
    requestAnimationFrame(tick);
  };
  show(0);
  requestAnimationFrame(tick);
}

// UI
$('pause').onclick = () => send({ type: hud.paused ? 'resume' : 'pause' });
$('step').onclick = () => send({ type: 'step', steps: 16 });
$('reset').onclick = () => send({ type: 'reset' });
$('throw').onclick = () => send({ type: 'throw', character: characterName(), body: bodyName() });
const pushSelected = () => {
  const dir = new THREE.Vector3();
  camera.getWorldDirection(dir);
  dir.z = 0;
  dir.normalize().multiplyScalar(400);
  send({ type: 'push', character: characterName(), body: bodyName(), force: [dir.x, dir.y, 0], duration: 0.1 });
};
$('push').onclick = pushSelected;
// a CIPC scene (tandem serve --cipc): the arrow keys steer the pair, up/down the desired
// distance (±0.1 m), left/right the turning rate (±0.1 rad/s); other scenes refuse the command
const steps = { ArrowUp: [0.1, 0], ArrowDown: [-0.1, 0], ArrowLeft: [0, 0.1], ArrowRight: [0, -0.1] };
window.addEventListener('keydown', (ev) => {
  const step = steps[ev.key];
  if (!step || ev.target.closest?.('input, select, textarea')) return;
  ev.preventDefault();
  send({ type: 'steer', distance: step[0], turn: step[1] });
});
const gains = () => {
  const kp = 10 ** Number($('kp').value), kq = 10 ** Number($('kq').value);
  $('kp_v').textContent = kp.toFixed(0);
  $('kq_v').textContent = kq.toFixed(0);
  return { kp, kq };
};
gains();
for (const id of ['alpha', 'kp', 'kq', 'y', 'y_on']) {
  $(id).onchange = () => {
    $('alpha_v').textContent = $('alpha').value;
    const { kp, kq } = gains();
    for (const c of world ? world.characters : []) {
      send({ type: 'set', character: c.name, alpha: Number($('alpha').value), kp, kq,
             y: $('y_on').checked ? Number($('y').value) : null });
    }
  };
}
const raycaster = new THREE.Raycaster();
renderer.domElement.addEventListener('click', (ev) => {
  if (!world) return;
  const p = new THREE.Vector2((ev.clientX / window.innerWidth) * 2 - 1, -(ev.clientY / window.innerHeight) * 2 + 1);
  raycaster.setFromCamera(p, camera);
  const hits = raycaster.intersectObjects(world.characters.flatMap((c) => c.bodies), true);
  if (!hits.length) return;
  selected = hits[0].object.userData;
  $('selected').textContent = `${characterName()}:${bodyName()}`;
  if (ev.shiftKey) pushSelected();
});
$('colour').onchange = () => {
  $('colour_legend').textContent = $('colour').value === 'x'
    ? 'x: green the example (q_exp), white the performer (q_rt)' : 'y: blue kinematic, red dynamic';
  if (lastState && world) colourBodies(lastState);
};
window.addEventListener('resize', () => {
  camera.aspect = window.innerWidth / window.innerHeight;
  camera.updateProjectionMatrix();
  renderer.setSize(window.innerWidth, window.innerHeight);
});

function animate() {
  if (latestState) {
    const m = JSON.parse(latestState);
    latestState = null;
    hud.time = m.time; hud.rtf = m.rtf; hud.paused = m.paused;
    applyState(m);
    window.tandemState = m;  // for the browser test
  }
  if (dirty) {
    drawHud();
    renderer.render(scene, camera);
    dirty = false;
  }
  requestAnimationFrame(animate);
}
if (replay) startReplay(); else connect();
animate();
