// A rotatable 3D view (three.js, orbit controls, z up): an object mesh with per-vertex
// colours, hands, and contact points. Draws on demand; the drawing buffer is kept so the
// browser tests can read its pixels.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/OrbitControls.js';
import { BACKGROUND, skin } from './colors.js';

export class Viewer {
  constructor(container, { width = 480, height = 420 } = {}) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);
    this.renderer.setSize(width, height);
    this.renderer.setClearColor(BACKGROUND, 1);
    this.canvas = this.renderer.domElement;
    this.canvas.classList.add('viewer');
    container.appendChild(this.canvas);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(35, width / height, 0.005, 10);
    this.camera.up.set(0, 0, 1);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x888888, 1.6));
    const key = new THREE.DirectionalLight(0xffffff, 1.6);
    key.position.set(1, -1.5, 2);
    this.scene.add(key);
    const fill = new THREE.DirectionalLight(0xffffff, 0.6);
    fill.position.set(-1.5, 1, 0.5);
    this.scene.add(fill);
    this.controls = new OrbitControls(this.camera, this.canvas);
    this.controls.addEventListener('change', () => this.draw());
    this.object = null;
    this.hands = [];
    this.points = null;
    this.framed = false;
  }

  static geometry(mesh) {
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(mesh.positions, 3));
    g.setIndex(new THREE.BufferAttribute(mesh.index, 1));
    g.computeVertexNormals();
    return g;
  }

  // The object with per-vertex colours (Float32Array, 3 per vertex).
  setObject(mesh, colors) {
    if (this.object) {
      this.scene.remove(this.object);
      this.object.geometry.dispose();
    }
    const g = Viewer.geometry(mesh);
    g.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    this.object = new THREE.Mesh(g, new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.8, metalness: 0 }));
    this.scene.add(this.object);
    this.frame();
  }

  recolorObject(colors) {
    if (!this.object) return;
    this.object.geometry.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    this.draw();
  }

  clearHands() {
    for (const h of this.hands) {
      this.scene.remove(h);
      h.geometry.dispose();
    }
    this.hands = [];
  }

  addHand(mesh, color = skin()) {
    const m = new THREE.Mesh(Viewer.geometry(mesh),
      new THREE.MeshStandardMaterial({ color: new THREE.Color().setRGB(...color, THREE.SRGBColorSpace), roughness: 0.6, metalness: 0 }));
    this.hands.push(m);
    this.scene.add(m);
    this.draw();
  }

  setHandsVisible(visible) {
    for (const h of this.hands) h.visible = visible;
    this.draw();
  }

  setObjectVisible(visible) {
    if (this.object) this.object.visible = visible;
    this.draw();
  }

  // Contact points: flat xyz (m) and colours.
  setPoints(flat, colors) {
    if (this.points) {
      this.scene.remove(this.points);
      this.points.geometry.dispose();
      this.points = null;
    }
    if (!flat || flat.length === 0) return this.draw();
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(flat), 3));
    g.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    this.points = new THREE.Points(g, new THREE.PointsMaterial({ size: 0.004, vertexColors: true }));
    this.scene.add(this.points);
    this.draw();
  }

  // Frames the object (once, so that stepping along a path keeps the camera).
  frame(force = false) {
    if (!this.object || (this.framed && !force)) return this.draw();
    const sphere = new THREE.Box3().setFromObject(this.object).getBoundingSphere(new THREE.Sphere());
    const r = Math.max(sphere.radius, 0.02) * 1.35;
    const d = r / Math.sin(THREE.MathUtils.degToRad(this.camera.fov / 2));
    this.controls.target.copy(sphere.center);
    this.camera.position.copy(sphere.center).add(new THREE.Vector3(0.55, -0.75, 0.45).normalize().multiplyScalar(d));
    this.camera.near = d / 100;
    this.camera.far = d * 10;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.framed = true;
    this.draw();
  }

  draw() {
    this.renderer.render(this.scene, this.camera);
  }

  dispose() {
    this.clearHands();
    this.setPoints(null);
    this.controls.dispose();
    this.renderer.dispose();
    this.canvas.remove();
  }
}
