// The arm in 3D, drawn as SVG by an orthographic camera that orbits the scene: links from the base
// to the flange, the tool frame, the elbow's redundancy circle, the elbow and TCP paths, start and
// goal. Drag to orbit, wheel to zoom, double-click or "reset view" to go back. No dependencies.
import { el, FONT } from './plot.js';

const DEG = Math.PI / 180;
const VIEW = { az: 35, el: 22, zoom: 1 };
const MAX_PATH = 2000;
const VIA_COLOR = '#0e7490';

const sub = (a, b) => a.map((v, i) => v - b[i]);
const add = (a, b) => a.map((v, i) => v + b[i]);
const mul = (a, k) => a.map((v) => v * k);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.sqrt(dot(a, a));

export function quatMatrix({ w, x, y, z }) {
  return [
    [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
    [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
    [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
  ];
}

const matVec = (R, v) => R.map((row) => dot(row, v));
const matMul = (A, B) => A.map((row) => [0, 1, 2].map((j) => row[0] * B[0][j] + row[1] * B[1][j] + row[2] * B[2][j]));
const transpose = (R) => [0, 1, 2].map((i) => [R[0][i], R[1][i], R[2][i]]);
const column = (R, j) => [R[0][j], R[1][j], R[2][j]];

// The arm's points at a waypoint: base, shoulder, elbow, wrist, flange (m, world frame), and the
// TCP's frame. The elbow is the waypoint's; the flange is the TCP with the tool taken off
// (flange = TCP * tool^-1); the wrist is d7 behind the flange along its z axis, and the shoulder
// d1 along the base's z axis (table 3.1's DH model, whatever the joints' directions). `tool` and
// `base` are {p, R} or undefined.
export function armAt(w, links, tool, base) {
  const R = quatMatrix(w.pose.quaternion);
  const tcp = w.pose.position;
  const Rf = tool ? matMul(R, transpose(tool.R)) : R;
  const flange = tool ? sub(tcp, matVec(Rf, tool.p)) : tcp;
  const wrist = sub(flange, mul(column(Rf, 2), links.wrist_tool));
  const origin = base ? base.p : [0, 0, 0];
  const shoulder = add(origin, mul(base ? column(base.R, 2) : [0, 0, 1], links.base_shoulder));
  return { points: [origin, shoulder, w.elbow, wrist, flange], tcp, R };
}

// The pose a then b ({p, R} each, either may be undefined).
export function compose(a, b) {
  if (!a || !b) return a || b;
  return { p: add(a.p, matVec(a.R, b.p)), R: matMul(a.R, b.R) };
}

// Where the elbow can be with the shoulder and wrist where they are: a circle about the
// shoulder-wrist line (the self-motion, thesis figure 5-3).
export function redundancyCircle(shoulder, wrist, links, n = 72) {
  const sw = sub(wrist, shoulder);
  const l = norm(sw);
  if (l < 1e-9) return [];
  const u = mul(sw, 1 / l);
  const a = (links.shoulder_elbow ** 2 - links.elbow_wrist ** 2 + l * l) / (2 * l);
  const r = Math.sqrt(Math.max(0, links.shoulder_elbow ** 2 - a * a));
  const c = add(shoulder, mul(u, a));
  const helper = Math.abs(u[2]) < 0.9 ? [0, 0, 1] : [1, 0, 0];
  const e1 = mul(cross(u, helper), 1 / norm(cross(u, helper)));
  const e2 = cross(u, e1);
  return Array.from({ length: n + 1 }, (_, k) => {
    const t = (2 * Math.PI * k) / n;
    return add(c, add(mul(e1, r * Math.cos(t)), mul(e2, r * Math.sin(t))));
  });
}

function thin(points) {
  if (points.length <= MAX_PATH) return points;
  const stride = Math.ceil(points.length / MAX_PATH);
  const out = points.filter((_, i) => i % stride === 0);
  if (out[out.length - 1] !== points[points.length - 1]) out.push(points[points.length - 1]);
  return out;
}

export class Arm3D {
  constructor(container) {
    this.container = container;
    this.view = { ...VIEW };
    this.scene = null;
    this.empty = 'No plan yet: plan a line to see the arm.';
    this.svg = el('svg', { class: 'plot arm3d', role: 'img', 'aria-label': 'the arm in 3D' }, container);
    let drag = null;
    this.svg.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY, az: this.view.az, el: this.view.el };
      this.svg.setPointerCapture(e.pointerId);
      e.preventDefault();
    });
    this.svg.addEventListener('pointermove', (e) => {
      if (!drag) return;
      this.view.az = drag.az - (e.clientX - drag.x) * 0.5;
      this.view.el = Math.max(-89, Math.min(89, drag.el + (e.clientY - drag.y) * 0.5));
      this.render();
    });
    const end = () => { drag = null; };
    this.svg.addEventListener('pointerup', end);
    this.svg.addEventListener('pointercancel', end);
    this.svg.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.view.zoom = Math.max(0.3, Math.min(8, this.view.zoom * Math.exp(-e.deltaY * 0.0015)));
      this.render();
    }, { passive: false });
    this.svg.addEventListener('dblclick', () => this.reset());
    this.width = 0;
    new ResizeObserver(() => {
      if (container.clientWidth !== this.width) requestAnimationFrame(() => this.render());
    }).observe(container);
  }

  reset() {
    this.view = { ...VIEW };
    this.render();
  }

  // scene: {arm: {points, tcp, R}, circle, elbowPath, toolPath, start, goal, vias, frameSize,
  // extent} (null and a sentence when there is nothing to show); `vias`: [{p, label}], the goals
  // a sequence passes on its way (a dot each, labelled).
  draw(scene, empty) {
    this.scene = scene;
    this.empty = empty;
    this.render();
  }

  render() {
    const v = this.view;
    this.width = this.container.clientWidth;
    const width = Math.max(this.width || 480, 200);
    const height = Math.round(Math.min(560, Math.max(300, width * 0.95)));
    const svg = this.svg;
    svg.setAttribute('viewBox', `0 0 ${width} ${height}`);
    svg.setAttribute('width', width);
    svg.setAttribute('height', height);
    svg.setAttribute('font-family', FONT);
    svg.setAttribute('font-size', 11);
    svg.setAttribute('data-view', `az=${v.az.toFixed(1)} el=${v.el.toFixed(1)} zoom=${v.zoom.toFixed(2)}`);
    svg.replaceChildren();
    el('rect', { x: 0, y: 0, width, height, fill: '#fff' }, svg);
    const title = 'The arm in 3D (floor grid: 0.1 m)', hint = 'drag: orbit · wheel: zoom';
    el('text', { x: 8, y: 15, 'font-weight': 600 }, svg).textContent = title;
    // The hint beside the title when both fit (by an estimate of their widths), else under it.
    const hintY = title.length * 6.6 + hint.length * 6 + 24 > width ? 29 : 15;
    el('text', { x: width - 8, y: hintY, 'text-anchor': 'end', fill: '#667', 'font-size': 10, class: 'legend' }, svg).textContent = hint;
    if (!this.scene) {
      svg.setAttribute('data-empty', this.empty);
      el('text', { x: width / 2, y: height / 2, 'text-anchor': 'middle', fill: '#667', class: 'empty' }, svg).textContent = this.empty;
      return;
    }
    svg.removeAttribute('data-empty');
    const sc = this.scene;
    // Camera: looking at the scene's centre from azimuth az and elevation el; x right, y up.
    const [ca, sa, ce, se] = [Math.cos(v.az * DEG), Math.sin(v.az * DEG), Math.cos(v.el * DEG), Math.sin(v.el * DEG)];
    const right = [-sa, ca, 0];
    const up = [-se * ca, -se * sa, ce];
    const toward = [ce * ca, ce * sa, se];
    const { center, radius } = sc.extent;
    const s = (v.zoom * Math.min(width, height - 30)) / (2.2 * radius);
    const P = (p) => {
      const q = sub(p, center);
      return [width / 2 + dot(q, right) * s, (height + 10) / 2 - dot(q, up) * s, dot(q, toward)];
    };
    const d = (pts) => pts.map((p, i) => { const [x, y] = P(p); return `${i ? 'L' : 'M'}${x.toFixed(1)},${y.toFixed(1)}`; }).join('');
    const path = (name, pts, attrs) => el('path', { d: d(pts), fill: 'none', 'stroke-linejoin': 'round', 'stroke-linecap': 'round', 'data-series': name, 'data-points': pts.length, ...attrs }, svg);

    // The floor (z = 0) as a grid of 0.1 m around the base, and the world axes.
    const g = sc.floor;
    let floor = '';
    for (let k = -g; k <= g + 1e-9; k += 0.1) floor += d([[k, -g, 0], [k, g, 0]]) + d([[-g, k, 0], [g, k, 0]]);
    el('path', { d: floor, fill: 'none', stroke: '#e6e9ee', 'stroke-width': 1 }, svg);
    const axisColors = ['#d62728', '#2ca02c', '#1f5fd6'];
    ['x', 'y', 'z'].forEach((name, i) => {
      const tip = [0, 0, 0].map((_, j) => (j === i ? sc.frameSize * 1.6 : 0));
      path(`world-${name}`, [[0, 0, 0], tip], { stroke: axisColors[i], 'stroke-width': 1.5, 'stroke-opacity': 0.6 });
      const [tx, ty] = P(tip);
      el('text', { x: tx + 3, y: ty - 3, fill: axisColors[i] }, svg).textContent = name;
    });

    path('elbow-path', thin(sc.elbowPath), { stroke: '#d62728', 'stroke-width': 2, 'data-points-total': sc.elbowPath.length });
    path('tool-path', thin(sc.toolPath), { stroke: '#1f77b4', 'stroke-width': 2, 'data-points-total': sc.toolPath.length });
    if (sc.circle.length) path('redundancy-circle', sc.circle, { stroke: '#9467bd', 'stroke-width': 1.5, 'stroke-dasharray': '5 4' });

    const { points, tcp, R } = sc.arm;
    const links = path('arm', points, { stroke: '#3a3f47', 'stroke-width': 6, 'stroke-opacity': 0.85 });
    links.setAttribute('data-coords', JSON.stringify(points.map((p) => p.map((c) => +c.toFixed(6)))));
    if (norm(sub(tcp, points[4])) > 1e-6) path('tool-offset', [points[4], tcp], { stroke: '#3a3f47', 'stroke-width': 2, 'stroke-dasharray': '3 2' });
    ['base', 'S', 'E', 'W', 'F'].forEach((label, i) => {
      const [x, y] = P(points[i]);
      el('circle', { cx: x, cy: y, r: i === 0 ? 6 : 4.5, fill: i === 0 ? '#3a3f47' : '#fff', stroke: '#3a3f47', 'stroke-width': 2 }, svg);
      // The base's label goes to its left, clear of the world axes drawn from it.
      el('text', { x: i === 0 ? x - 9 : x + 7, y: y + 4, fill: '#3a3f47', 'font-size': 10, 'text-anchor': i === 0 ? 'end' : 'start' }, svg).textContent = label;
    });
    ['x', 'y', 'z'].forEach((name, i) => {
      path(`tool-frame-${name}`, [tcp, add(tcp, mul(column(R, i), sc.frameSize))], { stroke: axisColors[i], 'stroke-width': 2.5 });
    });
    for (const [name, p, color] of [['start', sc.start, '#2ca02c'], ['goal', sc.goal, '#d62728']]) {
      const [x, y] = P(p);
      el('rect', { x: x - 5, y: y - 5, width: 10, height: 10, fill: 'none', stroke: color, 'stroke-width': 2, 'data-series': name, 'data-points': 1 }, svg);
      el('text', { x: x + 8, y: y - 6, fill: color, 'font-size': 10 }, svg).textContent = name;
    }
    if (sc.vias?.length) {
      const vias = el('g', { 'data-series': 'segment-goals', 'data-points': sc.vias.length, 'data-coords': JSON.stringify(sc.vias.map(({ p }) => p.map((c) => +c.toFixed(9)))) }, svg);
      for (const { p, label } of sc.vias) {
        const [x, y] = P(p);
        el('circle', { cx: x, cy: y, r: 3.5, fill: VIA_COLOR }, vias);
        // Below and to the left: the start's and goal's labels are above and to the right.
        el('text', { x: x - 6, y: y + 13, 'text-anchor': 'end', fill: VIA_COLOR, 'font-size': 10, stroke: '#fff', 'stroke-width': 3, 'paint-order': 'stroke' }, vias).textContent = label;
      }
    }
    // Legend, one item a line, in the bottom left corner (the arm stands above the floor).
    const legend = [['arm', '#3a3f47', 4, ''], ['elbow path', '#d62728', 2, ''], ['TCP path', '#1f77b4', 2, ''], ['redundancy circle', '#9467bd', 1.5, '5 4']];
    legend.forEach(([text, color, w, dash], i) => {
      const y = height - 22 - (legend.length - 1 - i) * 14;
      el('line', { x1: 8, x2: 24, y1: y, y2: y, stroke: color, 'stroke-width': w, 'stroke-dasharray': dash }, svg);
      el('text', { x: 28, y: y + 4, 'font-size': 10 }, svg).textContent = text;
    });
    axisColors.forEach((color, i) => el('line', { x1: 8 + i * 6, x2: 12 + i * 6, y1: height - 8, y2: height - 8, stroke: color, 'stroke-width': 3 }, svg));
    el('text', { x: 28, y: height - 4, 'font-size': 10 }, svg).textContent = 'TCP frame x, y, z';
  }
}

// The scene's centre and radius: every point the arm and its paths reach, the base included.
export function sceneExtent(points) {
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  for (const p of points) for (let i = 0; i < 3; i++) { lo[i] = Math.min(lo[i], p[i]); hi[i] = Math.max(hi[i], p[i]); }
  const center = mul(add(lo, hi), 0.5);
  let radius = 0.05;
  for (const p of points) radius = Math.max(radius, norm(sub(p, center)));
  return { center, radius, lo, hi };
}
