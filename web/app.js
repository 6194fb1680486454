// The swivel dashboard: plan a straight line over the trajectory WebSocket and plot the joints,
// the arm angle in its feasible band and the elbow path; explore the self-motion of one pose.
import { Plot } from './plot.js';

const DEG = 180 / Math.PI;
const COLORS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2'];
const CONFIGS = ['+++', '++-', '+-+', '+--', '-++', '-+-', '--+', '---'];
const byId = (id) => document.getElementById(id);
const num = (id) => parseFloat(byId(id).value);

// --- rotations -----------------------------------------------------------------------------
function rpyMatrix(rollDeg, pitchDeg, yawDeg) {
  const [r, p, y] = [rollDeg, pitchDeg, yawDeg].map((d) => d / DEG);
  const [cr, sr, cp, sp, cy, sy] = [Math.cos(r), Math.sin(r), Math.cos(p), Math.sin(p), Math.cos(y), Math.sin(y)];
  // Rz(yaw) Ry(pitch) Rx(roll)
  return [
    [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
    [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
    [-sp, cp * sr, cp * cr],
  ];
}

function matrixRpy(R) {
  const pitch = Math.asin(Math.max(-1, Math.min(1, -R[2][0])));
  return [Math.atan2(R[2][1], R[2][2]) * DEG, pitch * DEG, Math.atan2(R[1][0], R[0][0]) * DEG];
}

function quatZAxis({ w, x, y, z }) {
  return [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)];
}

// The thesis' lines (section 5.5); the Z line with R13 = +0.0052 (see NOTES.md).
const PRESETS = {
  x: { start: [0.2, -0.6, 0.3], goal: [-0.2, -0.6, 0.3], R: [[1, 0, 0], [0, 1, 0], [0, 0, 1]] },
  y: { start: [-0.4, -0.2, 0.5], goal: [-0.4, 0.2, 0.5], R: [[1, 0, -0.0052], [0, 1, 0], [0.0052, 0, 1]] },
  z: { start: [0.5, 0.1, 0.5], goal: [0.5, 0.1, 0.0], R: [[1, 0, 0.0052], [0, -1, 0], [0.0052, 0, -1]] },
};

function setPose(prefix, position, rpy) {
  byId(`${prefix}-orientation`).value = 'rpy';
  orientationKind(prefix);
  ['x', 'y', 'z'].forEach((a, i) => { byId(`${prefix}-position-${a}`).value = position[i]; });
  ['roll', 'pitch', 'yaw'].forEach((a, i) => { byId(`${prefix}-${a}`).value = +rpy[i].toFixed(4); });
}

function pose(prefix) {
  const position = ['x', 'y', 'z'].map((a) => num(`${prefix}-position-${a}`));
  if (byId(`${prefix}-orientation`).value === 'quaternion') {
    const [w, x, y, z] = ['qw', 'qx', 'qy', 'qz'].map((a) => num(`${prefix}-${a}`));
    return { position, quaternion: { w, x, y, z } };
  }
  return { position, rotation: rpyMatrix(num(`${prefix}-roll`), num(`${prefix}-pitch`), num(`${prefix}-yaw`)) };
}

// Show the orientation inputs of the chosen kind only.
function orientationKind(prefix) {
  const quaternion = byId(`${prefix}-orientation`).value === 'quaternion';
  for (const a of ['roll', 'pitch', 'yaw']) byId(`${prefix}-${a}`).parentElement.hidden = quaternion;
  for (const a of ['qw', 'qx', 'qy', 'qz']) byId(`${prefix}-${a}`).parentElement.hidden = !quaternion;
}

function configuration() {
  const v = byId('configuration').value;
  if (v === 'auto') return undefined;
  const s = (c) => (c === '+' ? 1 : -1);
  return { shoulder: s(v[0]), elbow: s(v[1]), wrist: s(v[2]) };
}

function request() {
  const strategy = byId('strategy').value;
  const armAngle = { strategy };
  if (strategy === 'fraction') armAngle.fraction = num('fraction');
  const value = num('value');
  if ((strategy === 'fixed' || strategy === 'continuous') && Number.isFinite(value)) armAngle.value = value / DEG;
  const req = {
    start: pose('start'),
    goal: pose('goal'),
    waypoints: Math.round(num('waypoints')),
    time_scaling: byId('time-law').value,
    arm_angle: armAngle,
    robot: { model: byId('robot').value },
    include: ['feasible_intervals'],
  };
  const duration = num('duration');
  if (Number.isFinite(duration)) req.duration = duration;
  const c = configuration();
  if (c) req.configuration = c;
  return req;
}

// --- state ---------------------------------------------------------------------------------
const robots = {};
let socket = null;
let nextId = 1;
let plan = null; // {id, configuration, duration, total, waypoints: [], summary, warnings}
let cursor = 0;
let playing = null;
let redrawQueued = false;

const jointPlot = new Plot(byId('joint-plot'), { title: 'Joint angles', xLabel: 't (s)', yLabel: 'deg', height: 300 });
const bandPlot = new Plot(byId('band-plot'), { title: 'Arm angle in its feasible band', xLabel: 't (s)', yLabel: 'psi (deg)' });
const pathPlots = ['xy', 'xz', 'yz'].map((p) => [p, new Plot(byId('path-plot'), { title: `Elbow and tool, ${p.toUpperCase()}`, xLabel: `${p[0]} (m)`, yLabel: `${p[1]} (m)`, equal: true, height: 240 })]);
const selfPlot = new Plot(byId('self-motion-plot'), { title: 'Joints over the arm angle', xLabel: 'psi (deg)', yLabel: 'deg', height: 320, xRange: [-180, 180] });
const circlePlots = ['xy', 'xz', 'yz'].map((p) => [p, new Plot(byId('circle-plot'), { title: `Redundancy circle, ${p.toUpperCase()}`, xLabel: `${p[0]} (m)`, yLabel: `${p[1]} (m)`, equal: true, height: 240 })]);

function limits() {
  return robots[byId('robot').value]?.joint_limits;
}

function status(text) {
  byId('status').textContent = text;
}

function showError(lines, reconnect = false) {
  const box = byId('error');
  box.hidden = false;
  box.textContent = lines.filter(Boolean).join('\n');
  if (reconnect) {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = 'Reconnect';
    b.addEventListener('click', () => { box.hidden = true; connect(); });
    box.appendChild(document.createElement('br'));
    box.appendChild(b);
  }
  box.scrollIntoView({ block: 'nearest' });
}

function clearError() {
  byId('error').hidden = true;
  byId('error').textContent = '';
}

function busy(on) {
  byId('plan').disabled = on;
  byId('cancel').disabled = !on;
}

// --- drawing -------------------------------------------------------------------------------
function axis(point, plane) {
  const i = { x: 0, y: 1, z: 2 };
  return [point[i[plane[0]]], point[i[plane[1]]]];
}

function armPoints(w) {
  const link = robots[byId('robot').value]?.link_lengths || { base_shoulder: 0.3, wrist_tool: 0.0824 };
  const zf = quatZAxis(w.pose.quaternion);
  const f = w.pose.position;
  const wrist = f.map((v, i) => v - link.wrist_tool * zf[i]);
  return [[0, 0, link.base_shoulder], w.elbow, wrist, f];
}

function drawPlan(markers = []) {
  const wps = plan ? plan.waypoints : [];
  const lim = limits();
  const tEnd = plan && wps.length ? (plan.duration ?? wps[wps.length - 1].t) : 1;
  const series = [];
  for (let j = 0; j < 7; j++) {
    series.push({ name: `q${j + 1}`, legend: `q${j + 1}`, color: COLORS[j], points: wps.map((w) => [w.t, w.joints[j] * DEG]) });
    if (lim) {
      for (const [side, v] of [['lower', lim.lower[j]], ['upper', lim.upper[j]]]) {
        series.push({ name: `q${j + 1}-${side}-limit`, color: COLORS[j], dash: '5 4', width: 1, points: [[0, v * DEG], [tEnd, v * DEG]] });
      }
    }
  }
  jointPlot.draw({ series, markers });
  const rects = [];
  wps.forEach((w, k) => {
    const t0 = k === 0 ? w.t : (w.t + wps[k - 1].t) / 2;
    const t1 = k === wps.length - 1 ? w.t : (w.t + wps[k + 1].t) / 2;
    for (const [lo, hi] of w.feasible_intervals || []) rects.push([t0, t1, lo * DEG, hi * DEG]);
  });
  bandPlot.draw({
    series: [
      { name: 'band', color: '#2ca02c', rects },
      { name: 'arm-angle', legend: 'psi', color: '#111', width: 2, points: wps.map((w) => [w.t, w.arm_angle * DEG]) },
    ],
    markers,
  });
  drawPaths();
  const t = wps[cursor]?.t ?? null;
  jointPlot.setCursor(t);
  bandPlot.setCursor(t);
}

function drawPaths() {
  const wps = plan ? plan.waypoints : [];
  const at = wps[Math.min(cursor, wps.length - 1)];
  for (const [p, plot] of pathPlots) {
    const series = [
      { name: `elbow-${p}`, legend: 'elbow', color: '#d62728', points: wps.map((w) => axis(w.elbow, p)) },
      { name: `tool-${p}`, legend: 'tool', color: '#1f77b4', points: wps.map((w) => axis(w.pose.position, p)) },
    ];
    if (at) series.push({ name: `arm-${p}`, color: '#444', width: 3, dots: true, points: armPoints(at).map((q) => axis(q, p)) });
    plot.draw({ series });
  }
}

function scheduleRedraw() {
  if (redrawQueued) return;
  redrawQueued = true;
  requestAnimationFrame(() => { redrawQueued = false; drawPlan(); });
}

function summaryTable() {
  const s = plan.summary;
  const rows = [
    ['configuration', plan.configurationText],
    ['duration', `${plan.duration.toFixed(3)} s`],
    ['waypoints', plan.waypoints.length],
    ['max joint step', `${(s.max_joint_step * DEG).toFixed(3)}°`],
    ['min limit margin', `${(s.min_limit_margin * DEG).toFixed(2)}°`],
    ['max joint velocity', s.max_joint_velocity.map((v) => (v * DEG).toFixed(1)).join(', ') + ' °/s'],
    ['max position error', `${s.max_position_error.toExponential(1)} m`],
    ['path length', `${s.path_length.toFixed(3)} m`],
  ];
  for (const w of plan.warnings || []) rows.push(['warning', w]);
  const body = byId('summary').tBodies[0];
  body.replaceChildren();
  for (const [k, v] of rows) {
    const tr = body.insertRow();
    tr.insertCell().textContent = k;
    tr.insertCell().textContent = v;
  }
}

function summaryMessage(text) {
  const body = byId('summary').tBodies[0];
  body.replaceChildren();
  body.insertRow().insertCell().textContent = text;
}

function setCursor(k) {
  if (!plan || !plan.waypoints.length) return;
  cursor = Math.max(0, Math.min(k, plan.waypoints.length - 1));
  byId('slider').value = cursor;
  const t = plan.waypoints[cursor].t;
  byId('time-readout').textContent = `t = ${t.toFixed(3)} s`;
  jointPlot.setCursor(t);
  bandPlot.setCursor(t);
  drawPaths();
}

// --- the WebSocket -------------------------------------------------------------------------
function connect() {
  const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/v1/trajectories/stream`;
  socket = new WebSocket(url);
  status('connecting…');
  socket.addEventListener('open', () => status('connected'));
  socket.addEventListener('close', () => {
    status('disconnected');
    busy(false);
    showError(['The connection to the server was lost.'], true);
  });
  socket.addEventListener('message', (e) => handle(JSON.parse(e.data)));
}

function configText(c) {
  return [c.shoulder, c.elbow, c.wrist].map((v) => (v > 0 ? '+' : '-')).join('');
}

function handle(m) {
  if (m.id !== null && plan && m.id !== plan.id) return;
  switch (m.type) {
    case 'started':
      plan.configurationText = configText(m.configuration);
      plan.duration = m.duration;
      plan.total = m.waypoints;
      byId('progress').max = m.waypoints;
      status(`streaming ${m.waypoints} waypoints`);
      break;
    case 'waypoint':
      plan.waypoints.push(m);
      byId('progress').value = plan.waypoints.length;
      scheduleRedraw();
      break;
    case 'done':
      plan.summary = m.summary;
      plan.warnings = m.warnings;
      busy(false);
      status(`planned: ${plan.configurationText}, ${plan.duration.toFixed(2)} s`);
      byId('slider').max = plan.waypoints.length - 1;
      cursor = 0;
      drawPlan();
      setCursor(0);
      summaryTable();
      break;
    case 'cancelled':
      busy(false);
      summaryMessage('Cancelled.');
      status('cancelled');
      break;
    case 'error': {
      busy(false);
      const p = m.problem || {};
      const where = [];
      if (p.waypoint !== undefined) where.push(`waypoint ${p.waypoint}`);
      if (p.s !== undefined) where.push(`s = ${p.s.toFixed(6)}`);
      if (p.blocking_joints) where.push(`blocking joints: ${p.blocking_joints.map((j) => `q${j}`).join(', ')}`);
      if (p.joints) where.push(`jumping joints: ${p.joints.map((j) => `q${j}`).join(', ')}`);
      if (p.configuration) where.push(`configuration ${configText(p.configuration)}`);
      if (p.minimum_duration !== undefined) where.push(`minimum duration: ${p.minimum_duration.toFixed(3)} s`);
      const fields = (p.errors || []).map((e) => `${e.pointer}: ${e.message}`);
      showError([`${p.title || 'Error'}: ${p.detail || ''}`, where.join(' · '), ...fields]);
      status(p.code ? `no plan (${p.code})` : 'error');
      const duration = num('duration');
      const markers = p.s !== undefined ? [{ x: p.s * (Number.isFinite(duration) ? duration : 1), label: `fails at s = ${p.s.toFixed(4)}` }] : [];
      plan = { id: plan?.id, waypoints: [] };
      summaryMessage('No plan: see the message under the Plan button.');
      drawPlan(markers);
      break;
    }
    default:
      break;
  }
}

function startPlan() {
  clearError();
  stopPlaying();
  if (!socket || socket.readyState !== WebSocket.OPEN) {
    showError(['Not connected to the server.'], true);
    return;
  }
  const id = `plan-${nextId++}`;
  plan = { id, waypoints: [], configurationText: '' };
  cursor = 0;
  byId('progress').value = 0;
  busy(true);
  summaryMessage('Planning…');
  status('planning…');
  socket.send(JSON.stringify({ type: 'plan', id, request: request() }));
}

function stopPlaying() {
  if (playing) cancelAnimationFrame(playing);
  playing = null;
  byId('play').textContent = '▶';
}

function play() {
  if (playing) { stopPlaying(); return; }
  if (!plan || !plan.waypoints.length) return;
  byId('play').textContent = '⏸';
  const wps = plan.waypoints;
  const t0 = performance.now() - wps[cursor].t * 1000;
  const step = () => {
    const t = (performance.now() - t0) / 1000;
    let k = cursor;
    while (k < wps.length - 1 && wps[k + 1].t <= t) k++;
    setCursor(k);
    if (k >= wps.length - 1) { stopPlaying(); return; }
    playing = requestAnimationFrame(step);
  };
  playing = requestAnimationFrame(step);
}

// --- self-motion ---------------------------------------------------------------------------
async function post(path, body) {
  const r = await fetch(path, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body) });
  const json = await r.json();
  if (!r.ok) throw json;
  return json;
}

async function selfMotion() {
  clearError();
  const c = configuration() || { shoulder: 1, elbow: 1, wrist: 1 };
  const body = { pose: pose('start'), configuration: c, robot: { model: byId('robot').value } };
  try {
    const profile = await post('/v1/arm-angle/profile', { ...body, samples: 361 });
    if (profile.reason) {
      showError([`No self-motion: ${profile.reason.detail}`]);
      return;
    }
    const psi = profile.arm_angles.map((a) => a * DEG);
    const lim = limits();
    const series = [{ name: 'feasible', color: '#2ca02c', rects: profile.feasible_intervals.map(([lo, hi]) => [lo * DEG, hi * DEG, -185, 185]) }];
    for (let j = 0; j < 7; j++) {
      series.push({ name: `q${j + 1}`, legend: `q${j + 1}`, color: COLORS[j], points: profile.joints.map((q, i) => [psi[i], q[j] * DEG]) });
      if (lim) {
        for (const [side, v] of [['lower', lim.lower[j]], ['upper', lim.upper[j]]]) {
          series.push({ name: `q${j + 1}-${side}-limit`, color: COLORS[j], dash: '5 4', width: 1, points: [[-180, v * DEG], [180, v * DEG]] });
        }
      }
    }
    selfPlot.options.title = `Joints over the arm angle (${configText(c)}; feasible: ${profile.feasible_intervals.map(([a, b]) => `[${(a * DEG).toFixed(1)}, ${(b * DEG).toFixed(1)}]`).join(' ∪ ') || 'none'})`;
    selfPlot.draw({ series });
    const feasible = await post('/v1/arm-angle/feasible', body);
    const best = feasible.configurations[0]?.best_arm_angle;
    for (const [p, plot] of circlePlots) {
      const s = [{ name: `circle-${p}`, legend: 'elbow', color: '#d62728', points: profile.elbow_positions.map((e) => axis(e, p)) }];
      if (best !== null && best !== undefined) {
        const i = psi.reduce((bi, v, k) => (Math.abs(v - best * DEG) < Math.abs(psi[bi] - best * DEG) ? k : bi), 0);
        s.push({ name: `best-${p}`, legend: 'best psi', color: '#2ca02c', dots: true, points: [axis(profile.elbow_positions[i], p)] });
      }
      plot.draw({ series: s });
    }
  } catch (problem) {
    showError([`${problem.title || 'Error'}: ${problem.detail || problem}`]);
  }
}

function showTab(selfMotionView) {
  byId('plan-view').hidden = selfMotionView;
  byId('self-motion-view').hidden = !selfMotionView;
  byId('plan-tab').classList.toggle('active', !selfMotionView);
  byId('self-motion-tab').classList.toggle('active', selfMotionView);
  if (selfMotionView) selfMotion();
}

// --- wiring --------------------------------------------------------------------------------
for (const c of CONFIGS) {
  const o = document.createElement('option');
  o.value = c;
  o.textContent = c;
  byId('configuration').appendChild(o);
}
for (const [key, p] of Object.entries(PRESETS)) {
  byId(`preset-${key}-line`).addEventListener('click', () => {
    const rpy = matrixRpy(p.R);
    setPose('start', p.start, rpy);
    setPose('goal', p.goal, rpy);
  });
}
byId('fraction-third').addEventListener('click', () => { byId('strategy').value = 'fraction'; byId('fraction').value = (1 / 3).toFixed(4); });
byId('fraction-two-thirds').addEventListener('click', () => { byId('strategy').value = 'fraction'; byId('fraction').value = (2 / 3).toFixed(4); });
byId('form').addEventListener('submit', (e) => { e.preventDefault(); startPlan(); });
byId('cancel').addEventListener('click', () => { if (plan && socket) socket.send(JSON.stringify({ type: 'cancel', id: plan.id })); });
byId('slider').addEventListener('input', (e) => { stopPlaying(); setCursor(parseInt(e.target.value, 10)); });
byId('play').addEventListener('click', play);
byId('plan-tab').addEventListener('click', () => showTab(false));
byId('self-motion-tab').addEventListener('click', () => showTab(true));
for (const prefix of ['start', 'goal']) {
  byId(`${prefix}-orientation`).addEventListener('change', () => orientationKind(prefix));
  orientationKind(prefix);
}
byId('robot').addEventListener('change', () => { if (!byId('self-motion-view').hidden) selfMotion(); });

fetch('/v1/robots')
  .then((r) => r.json())
  .then((list) => { for (const r of list.robots) robots[r.name] = r; drawPlan(); })
  .catch(() => showError(['Could not load the robot models from the server.']));
drawPlan();
connect();
