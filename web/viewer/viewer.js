// simhuman's browser viewer (web/viewer/index.html): loads an exported run (glTF
// 2.0, io/gltf_file.hpp) and plays it with an orbit camera, play/pause, a timeline
// and a person picker whose choice the camera follows. window.simhuman is its API
// for scripts and tests: loaded, duration, people, setTime(s), play(), pause(),
// follow(i), rootPositions(), projectToScreen(x, y, z), setPeopleVisible(b), render().
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const params = new URLSearchParams(location.search);
const runUrl = params.get('run') || 'run.glb';
const canvas = document.getElementById('view');
const status = document.getElementById('status');
const playButton = document.getElementById('play');
const slider = document.getElementById('time');
const clock = document.getElementById('clock');
const picker = document.getElementById('follow');

const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
renderer.shadowMap.enabled = true;
const scene = new THREE.Scene();
scene.background = new THREE.Color(0x2a2f36);
const camera = new THREE.PerspectiveCamera(45, 1, 0.05, 500);
const controls = new OrbitControls(camera, canvas);
controls.enableDamping = true;

// Light from above at an angle (it casts the shadows) and a dim sky fill.
scene.add(new THREE.HemisphereLight(0xdde6ff, 0x3a3530, 0.9));
const sun = new THREE.DirectionalLight(0xffffff, 2.0);
sun.position.set(6, 12, 4);
sun.castShadow = true;
sun.shadow.mapSize.set(2048, 2048);
scene.add(sun, sun.target);

const api = (window.simhuman = { loaded: false, error: null, duration: 0, people: [] });
let mixer = null, playing = true, following = -1, duration = 0;
const people = [];  // root nodes, "person_N"
const personObjects = [];  // those and their skinned meshes, "person_N_body"
const followOffset = new THREE.Vector3();

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(1, h);
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);

function setTime(t) {
  if (!mixer) return;
  mixer.setTime(Math.max(0, Math.min(duration, t)));
  scene.updateMatrixWorld(true);
}

function currentTime() { return mixer ? mixer.time % (duration || 1) : 0; }

function rootPositions() {
  return people.map((p) => p.getWorldPosition(new THREE.Vector3()).toArray());
}

function frameCamera(object) {
  const box = new THREE.Box3().setFromObject(object);
  const size = box.getSize(new THREE.Vector3()), centre = box.getCenter(new THREE.Vector3());
  const radius = Math.max(2, size.length() / 2);
  controls.target.copy(centre);
  camera.position.copy(centre).add(new THREE.Vector3(0.6, 0.5, 1).normalize().multiplyScalar(radius * 2.2));
  camera.far = radius * 20;
  camera.updateProjectionMatrix();
  // The floor under everything, and the sun's shadow box over it.
  const floor = new THREE.Mesh(new THREE.PlaneGeometry(radius * 6, radius * 6),
                               new THREE.MeshStandardMaterial({ color: 0x8a8f96, roughness: 0.95 }));
  floor.rotation.x = -Math.PI / 2;
  floor.position.set(centre.x, 0, centre.z);
  floor.receiveShadow = true;
  scene.add(floor);
  const grid = new THREE.GridHelper(radius * 6, Math.round(radius * 6), 0x4a4f56, 0x5f646b);
  grid.position.set(centre.x, 0.001, centre.z);
  scene.add(grid);
  sun.target.position.copy(centre);
  sun.position.copy(centre).add(new THREE.Vector3(6, 12, 4));
  Object.assign(sun.shadow.camera, { left: -radius * 2, right: radius * 2, top: radius * 2, bottom: -radius * 2, far: 60 });
  sun.shadow.camera.updateProjectionMatrix();
}

function follow(i) {
  following = i;
  picker.value = String(i);
  if (i >= 0 && people[i]) {
    const at = people[i].getWorldPosition(new THREE.Vector3());
    followOffset.copy(camera.position).sub(controls.target);
    // Close enough to see the person move: at most 5 m away, from where the camera looks.
    if (followOffset.length() > 5) followOffset.setLength(5);
    controls.target.set(at.x, at.y + 1.0, at.z);
    camera.position.copy(controls.target).add(followOffset);
  }
}

function showClock() {
  const t = currentTime();
  clock.textContent = `${t.toFixed(2)} / ${duration.toFixed(2)} s`;
  slider.value = duration > 0 ? String(t / duration) : '0';
}

playButton.addEventListener('click', () => (playing ? api.pause() : api.play()));
window.addEventListener('keydown', (e) => { if (e.code === 'Space') { e.preventDefault(); playButton.click(); } });
slider.addEventListener('input', () => { api.pause(); setTime(Number(slider.value) * duration); });
picker.addEventListener('change', () => follow(Number(picker.value)));

const timer = new THREE.Clock();
function tick() {
  const dt = timer.getDelta();
  if (mixer && playing) mixer.update(dt);
  if (following >= 0 && people[following]) {
    // The camera keeps its offset and glides after the person.
    const at = people[following].getWorldPosition(new THREE.Vector3());
    const want = new THREE.Vector3(at.x, at.y + 1.0, at.z);
    const step = want.sub(controls.target).multiplyScalar(Math.min(1, dt * 4));
    controls.target.add(step);
    camera.position.add(step);
  }
  controls.update();
  showClock();
  renderer.render(scene, camera);
  requestAnimationFrame(tick);
}

Object.assign(api, {
  setTime: (t) => { api.pause(); setTime(t); showClock(); },
  play: () => { playing = true; playButton.textContent = 'pause'; },
  pause: () => { playing = false; playButton.textContent = 'play'; },
  follow,
  rootPositions,
  // Normalised device coordinates (−1..1) of a world point in the current view.
  projectToScreen: (x, y, z) => { camera.updateMatrixWorld(); const v = new THREE.Vector3(x, y, z).project(camera); return [v.x, v.y]; },
  setPeopleVisible: (v) => { for (const o of personObjects) o.visible = v; },
  render: () => { controls.update(); renderer.render(scene, camera); },
});

resize();
new GLTFLoader().load(runUrl, (gltf) => {
  const root = gltf.scene;
  root.traverse((o) => {
    if (o.isMesh) { o.castShadow = true; o.receiveShadow = true; o.frustumCulled = false; }
  });
  for (const node of root.children) {
    if (/^person_\d+(_body)?$/.test(node.name)) personObjects.push(node);
    if (/^person_\d+$/.test(node.name)) people.push(node);
  }
  scene.add(root);
  root.updateMatrixWorld(true);
  frameCamera(root);
  for (const [i, p] of people.entries()) picker.add(new Option(p.name, String(i)));
  if (gltf.animations.length) {
    mixer = new THREE.AnimationMixer(root);
    const clip = gltf.animations[0];
    duration = clip.duration;
    mixer.clipAction(clip).play();
  }
  api.duration = duration;
  api.people = people.map((p) => p.name);
  api.loaded = true;
  status.textContent = `${runUrl}: ${people.length} people, ${duration.toFixed(2)} s`;
  setTime(0);
  tick();
}, undefined, (err) => {
  api.error = String(err && err.message ? err.message : err);
  status.textContent = `could not load ${runUrl}: ${api.error}`;
});
