// sinew's viewer: plays the glTF animation that examples/knee_flexion writes (bones, muscles,
// semi-transparent skin), with play, pause, a time slider and a switch per tissue group.
// Open index.html?file=URL (default: the knee example's output, out/knee/knee_flexion.glb,
// served from the repository root). window.viewer exposes the state for the tests.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const params = new URLSearchParams(location.search);
const file = params.get('file') ?? '../../out/knee/knee_flexion.glb';
const view = document.getElementById('view');
const status = document.getElementById('status');
const play = document.getElementById('play');
const slider = document.getElementById('time');
const clock = document.getElementById('clock');
const groupsBar = document.getElementById('groups');

const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(window.devicePixelRatio);
view.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.background = new THREE.Color(0xf2f2ee);
scene.add(new THREE.HemisphereLight(0xffffff, 0x8a8070, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 2.2);
sun.position.set(1.5, 2, 3);
scene.add(sun);
const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 20);
const controls = new OrbitControls(camera, renderer.domElement);
controls.addEventListener('change', render);

let mixer = null, action = null, duration = 0, playing = false, last = 0;
const state = { ready: false, error: null, duration: 0, time: 0, groups: [] };
window.viewer = state;

function render() { renderer.render(scene, camera); }

function resize() {
  const w = view.clientWidth, h = view.clientHeight;
  renderer.setSize(w, h, false);
  renderer.domElement.style.width = w + 'px';
  renderer.domElement.style.height = h + 'px';
  camera.aspect = w / Math.max(h, 1);
  camera.updateProjectionMatrix();
  render();
}
window.addEventListener('resize', resize);

/// Shows time t [s] of the animation.
function setTime(t) {
  t = Math.min(Math.max(t, 0), duration);
  if (mixer) {
    action.reset().play();  // a LoopOnce action that reached its end stays paused otherwise
    mixer.setTime(t);
  }
  state.time = t;
  slider.value = String(t);
  clock.textContent = `t = ${t.toFixed(3)} s`;
  render();
}
state.setTime = setTime;

function frame(now) {
  if (!playing) return;
  const t = state.time + (now - last) / 1000;
  last = now;
  setTime(t >= duration ? 0 : t);
  requestAnimationFrame(frame);
}

play.addEventListener('click', () => {
  playing = !playing;
  play.textContent = playing ? 'Pause' : 'Play';
  if (playing) { last = performance.now(); requestAnimationFrame(frame); }
});
slider.addEventListener('input', () => {
  if (playing) play.click();
  setTime(Number(slider.value));
});

new GLTFLoader().load(file, (gltf) => {
  const root = gltf.scene;
  scene.add(root);
  // one switch per tissue group: the root's children (bones, muscles, skin)
  const top = root.children.length === 1 && root.children[0].children.length ? root.children[0] : root;
  for (const group of top.children) {
    const label = document.createElement('label');
    const box = document.createElement('input');
    box.type = 'checkbox';
    box.checked = true;
    box.id = `show-${group.name}`;
    box.addEventListener('change', () => { group.visible = box.checked; render(); });
    label.append(box, ` ${group.name}`);
    groupsBar.append(label);
    state.groups.push(group.name);
  }
  if (gltf.animations.length) {
    mixer = new THREE.AnimationMixer(root);
    const clip = gltf.animations[0];
    // once, held at the end, so that the slider's last position shows the last frame
    action = mixer.clipAction(clip).setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
    duration = clip.duration;
  }
  state.duration = duration;
  slider.max = String(duration);
  slider.disabled = play.disabled = duration === 0;
  // frame the model at its first and last pose, seen from the lateral side, a little from the front
  const box = new THREE.Box3();
  for (const t of [duration, 0]) {
    setTime(t);
    root.updateMatrixWorld(true);
    box.union(new THREE.Box3().setFromObject(root, true));
  }
  const centre = box.getCenter(new THREE.Vector3()), size = box.getSize(new THREE.Vector3());
  const r = 0.5 * size.length();
  state.bounds = { centre: centre.toArray(), size: size.toArray() };
  camera.position.copy(centre).add(new THREE.Vector3(1.0, 0.2, -0.45).normalize().multiplyScalar(3.4 * r));
  camera.near = r / 100;
  camera.far = r * 10;
  controls.target.copy(centre);
  controls.update();
  status.textContent = file.split('/').pop();
  resize();
  setTime(0);
  state.ready = true;
  document.body.dataset.ready = 'true';
}, undefined, (err) => {
  state.error = String(err?.message ?? err);
  status.textContent = `cannot load ${file}: ${state.error}`;
  status.className = 'error';
  document.body.dataset.ready = 'error';
});
