// The swivel dashboard: plan a straight line over the trajectory WebSocket, or a sequence of
// PTP, LIN and CIRC segments over POST /v1/trajectories/sequence, and show it as a robotics
// engineer reads a plan: the arm in 3D at the slider's time, the joints' positions, velocities
// and accelerations against their limits (one small plot per joint, a sequence's segment
// boundaries marked on each), the arm angle in its feasible band, the elbow and TCP paths;
// explore the self-motion of one pose; download the plan as JSON, CSV or a ROS JointTrajectory.
import { Plot, smallMultiples, plotsAsSvg, fmt } from './plot.js';
import { Arm3D, armAt, compose, quatMatrix, redundancyCircle, sceneExtent } from './arm3d.js';

const DEG = 180 / Math.PI;
const COLORS = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2'];
const LIMIT_COLOR = '#b42318';
// The robot's own rate limits where the plan keeps lower ones: grey, dotted.
const OWN_COLOR = '#6b7280';
const CONFIGS = ['+++', '++-', '+-+', '+--', '-++', '-+-', '--+', '---'];
// A step larger than this between two points of one joint's curve is a wrap through +-180 deg
// (or, over psi, a leap of the profile), drawn as a gap: no joint moves a half turn between two
// samples of a plan, and a plot cannot show a curve that does.
const WRAP_GAP_DEG = 180;
// Over the arm angle (1 deg samples) and for psi itself, which may leap by up to 180 deg where
// the wrist passes over the base (README, "Plans never jump"): any step above a quarter turn.
const LEAP_GAP_DEG = 90;
const SEQUENCE = '/v1/trajectories/sequence';
const LINE = '/v1/trajectories/line';
// Segment boundaries and goals: solid and teal, unlike the slider's cursor (dashed, black).
const BOUNDARY_COLOR = '#0e7490';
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

// '+-+' as the API's configuration; undefined for 'auto'.
function configurationOf(v) {
  if (v === 'auto') return undefined;
  const s = (c) => (c === '+' ? 1 : -1);
  return { shoulder: s(v[0]), elbow: s(v[1]), wrist: s(v[2]) };
}

function configuration() {
  return configurationOf(byId('configuration').value);
}

// --- the request ---------------------------------------------------------------------------
class InputError extends Error {}

// "one for all, or 7" numbers in the page's unit, as 7 numbers in the API's (rad/s, rad/s^2).
function limitList(id, what) {
  const text = byId(id).value.trim();
  if (!text) return undefined;
  const values = text.split(/[\s,;]+/).filter(Boolean).map(Number);
  if (!values.every((v) => Number.isFinite(v) && v > 0) || (values.length !== 1 && values.length !== 7)) {
    throw new InputError(`${what}: one positive number for all joints, or 7, separated by commas (got "${text}").`);
  }
  return (values.length === 1 ? Array(7).fill(values[0]) : values).map((v) => v / DEG);
}

// A pose of the API ({position, rotation | quaternion}) as {p, R}; undefined for none.
function frame(p) {
  if (!p) return undefined;
  return { p: p.position, R: p.rotation || quatMatrix(p.quaternion) };
}

// The imported URDF's description, when the URDF model is selected.
function imported() {
  return byId('robot').value === 'urdf' ? robots.urdf?.dto : undefined;
}

// The TCP from the flange: an imported URDF's tool, then the offset typed in.
function toolFrame() {
  return compose(frame(imported()?.tool), toolOffset());
}

// The tool offset typed in as {p (m), R}, or undefined when it is the flange itself.
function toolOffset() {
  const p = ['x', 'y', 'z'].map((a) => num(`tool-${a}`) || 0);
  const rpy = ['roll', 'pitch', 'yaw'].map((a) => num(`tool-${a}`) || 0);
  if (p.every((v) => v === 0) && rpy.every((v) => v === 0)) return undefined;
  return { p, R: rpyMatrix(...rpy) };
}

function startJoints() {
  const rad = byId('start-joint-unit').value === 'rad';
  return Array.from({ length: 7 }, (_, j) => {
    const v = num(`start-joint-${j + 1}`);
    if (!Number.isFinite(v)) throw new InputError(`Start joint q${j + 1}: a number is needed.`);
    return rad ? v : v / DEG;
  });
}

// The robot as the API takes it: the model (or the imported URDF) with the tool typed in. Its
// own limits stay its own: the fields are the request's `limits`, which the server holds to them.
function robotDto() {
  const urdf = imported();
  const robot = urdf ? { ...urdf } : { model: byId('robot').value };
  const tool = toolFrame();
  if (tool) robot.tool = { position: tool.p, rotation: tool.R };
  return robot;
}

// A scaling field (%) as the API's factor in (0, 1]; undefined when empty.
function scalingFactor(id, what) {
  const text = byId(id).value.trim();
  if (!text) return undefined;
  const v = Number(text);
  if (!(v > 0 && v <= 100)) throw new InputError(`${what}: a share of the limits in force, in %, above 0 and at most 100 (got "${text}").`);
  return v / 100;
}

// The request's `limits` (a line's and a sequence's alike) from the limit and scaling fields;
// undefined when all are empty, so that the plan keeps the robot's own limits.
function limitsDto() {
  const limits = {};
  const v = limitList('velocity-limits', 'Speed limits');
  if (v) limits.joint_velocity = v;
  const a = limitList('acceleration-limits', 'Acceleration limits');
  if (a) limits.joint_acceleration = a;
  const vs = scalingFactor('velocity-scaling', 'Speed scaling');
  if (vs !== undefined) limits.velocity_scaling = vs;
  const as = scalingFactor('acceleration-scaling', 'Acceleration scaling');
  if (as !== undefined) limits.acceleration_scaling = as;
  return Object.keys(limits).length ? limits : undefined;
}

function request() {
  const strategy = byId('strategy').value;
  const armAngle = { strategy };
  if (strategy === 'fraction') armAngle.fraction = num('fraction');
  const value = num('value');
  if ((strategy === 'fixed' || strategy === 'continuous') && Number.isFinite(value)) armAngle.value = value / DEG;
  const req = {
    start: byId('start-from-joints').checked ? { joints: startJoints() } : pose('start'),
    goal: pose('goal'),
    waypoints: Math.round(num('waypoints')),
    time_scaling: byId('time-law').value,
    duration_policy: byId('duration-policy').value,
    arm_angle: armAngle,
    robot: robotDto(),
    include: ['feasible_intervals'],
  };
  const duration = num('duration');
  if (Number.isFinite(duration)) req.duration = duration;
  const c = configuration();
  if (c) req.configuration = c;
  const limits = limitsDto();
  if (limits) req.limits = limits;
  return req;
}

// --- state ---------------------------------------------------------------------------------
const robots = {};
let socket = null;
let reconnectDelay = 500;
let nextId = 1;
// The plan on view: {id, endpoint, request, robot, tool, base, started, waypoints, arms, summary,
// warnings, segments (a sequence's), api (the plan as the API sent it), cursor}; null when there
// is none.
let plan = null;
let cursor = 0;
let playing = null;
let redrawQueued = false;
let activeTab = 'plan';
// Each planning tab's own plan ('plan': the line's, 'seq': the sequence's), the one received last
// or being received; the plan view shows that of `viewTab` (the planning tab last on view). When
// a tab has none, why.
const tabPlan = { plan: null, seq: null };
const noPlanReason = { plan: 'No plan yet: choose a line and press Plan.', seq: 'No sequence yet: add segments (or the pick and place example) and press "Plan the sequence".' };
let viewTab = 'plan';
// The sequence request in flight, to cancel it.
let sequenceAbort = null;
// Each tab's status line and error message: one tab's news never shows on the other.
const tabStatus = { plan: 'no plan yet', seq: 'no sequence yet', self: 'self-motion: open the tab to compute it' };
const tabError = { plan: null, seq: null, self: null };
// The plan on view, as the API sent it (waypoints included): the last one received on its tab
// (a sequence's after a sequence); null when there is none.
window.swivelPlan = null;

const jointPlots = smallMultiples(byId('joint-plot'), 7, (j) => ({ title: `q${j + 1}`, xLabel: 't (s)', yLabel: 'deg', height: 170, yAngle: true }));
const velocityPlots = smallMultiples(byId('velocity-plot'), 7, (j) => ({ title: `q${j + 1}`, xLabel: 't (s)', yLabel: 'deg/s', height: 170 }));
const accelerationPlots = smallMultiples(byId('acceleration-plot'), 7, (j) => ({ title: `q${j + 1}`, xLabel: 't (s)', yLabel: 'deg/s²', height: 170 }));
const bandPlot = new Plot(byId('band-plot'), { title: 'Arm angle psi in its feasible band', xLabel: 't (s)', yLabel: 'psi (deg)', height: 230, yAngle: true });
const PLANES = { xy: 'XY, from above', xz: 'XZ, from the front', yz: 'YZ, from the side' };
const pathPlots = Object.entries(PLANES).map(([p, title]) => [p, new Plot(byId('path-plot'), { title, xLabel: `${p[0]} (m)`, yLabel: `${p[1]} (m)`, equal: true, height: 260 })]);
const arm3d = new Arm3D(byId('arm-3d'));
const selfPlots = smallMultiples(byId('self-motion-plot'), 7, (j) => ({ title: `q${j + 1}`, xLabel: 'psi (deg)', yLabel: 'deg', height: 180, xRange: [-180, 180], yRange: [-185, 185], xAngle: true, yAngle: true }));
const circlePlots = Object.entries(PLANES).map(([p, title]) => [p, new Plot(byId('circle-plot'), { title: `Redundancy circle, ${title}`, xLabel: `${p[0]} (m)`, yLabel: `${p[1]} (m)`, equal: true, height: 240 })]);
const timePlots = () => [...jointPlots, ...velocityPlots, ...accelerationPlots, bandPlot];

function setStatus(tab, text) {
  tabStatus[tab] = text;
  if (tab === activeTab) byId('status').textContent = text;
}

function connection(state, text) {
  const c = byId('connection');
  c.dataset.state = state;
  c.textContent = text;
}

function renderError() {
  const box = byId('error');
  const e = tabError[activeTab];
  box.hidden = !e;
  box.replaceChildren();
  if (!e) return;
  box.textContent = e.lines.filter(Boolean).join('\n');
  if (e.reconnect) {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = 'Reconnect now';
    b.addEventListener('click', () => { reconnectDelay = 500; connect(); });
    box.appendChild(document.createElement('br'));
    box.appendChild(b);
  }
}

function showError(tab, lines, reconnect = false) {
  tabError[tab] = { lines, reconnect };
  renderError();
  if (tab === activeTab) byId('error').scrollIntoView({ block: 'nearest' });
}

function clearError(tab) {
  tabError[tab] = null;
  renderError();
}

function busy(on) {
  byId('plan').disabled = on;
  byId('sequence-plan').disabled = on;
  byId('cancel').disabled = !on;
}

function robotFacts() {
  const r = robots[byId('robot').value];
  if (!r) return;
  const lim = r.joint_limits;
  const range = (j) => `[${Math.round(lim.lower[j] * DEG)}, ${Math.round(lim.upper[j] * DEG)}]`;
  const speeds = r.joint_velocity_limits ? r.joint_velocity_limits.map((v) => Math.round(v * DEG)).join(', ') + ' deg/s' : 'none';
  const l = r.link_lengths;
  byId('robot-facts').textContent = `${r.description}. Links ${l.base_shoulder}, ${l.shoulder_elbow}, ${l.elbow_wrist}, ${l.wrist_tool} m; `
    + `joints ${r.joint_names.join(', ')}, limits (deg) ${Array.from({ length: 7 }, (_, j) => range(j)).join(' ')}; speed limits ${speeds}.`;
  limitsDefaults(r);
  r.joint_names.forEach((name, j) => {
    const unit = byId('start-joint-unit').value;
    document.querySelector(`.joint-label[data-joint="${j + 1}"]`).textContent = `q${j + 1} ${name === `joint_${j + 1}` ? '' : `${name} `}(${unit})`;
  });
}

// The limits box says what empty fields stand for: the model's own limits, the ceilings of any
// typed in; a field the model has no limit for says "none".
function limitsDefaults(r) {
  const own = (a, unit) => (a ? degList(a, unit) : 'none');
  const v = r.joint_velocity_limits;
  const a = r.joint_acceleration_limits;
  byId('limits-defaults').textContent = `The model's defaults (empty fields): speed ${own(v, 'deg/s')}; acceleration ${own(a, 'deg/s²')}. `
    + (v || a ? 'Limits typed in are held to these, joint by joint.' : 'This model has none of its own: a sequence or a time-optimal line needs both typed in.');
  byId('velocity-limits').placeholder = v ? "the model's" : 'none';
  byId('acceleration-limits').placeholder = a ? "the model's" : 'none';
}

// --- drawing -------------------------------------------------------------------------------
function axis(point, plane) {
  const i = { x: 0, y: 1, z: 2 };
  return [point[i[plane[0]]], point[i[plane[1]]]];
}

// One joint rate limit of a plan (`kind` velocity or acceleration), by the server's rule
// (planning/limits.rs): the request's limit held to the robot's own joint by joint, or the
// robot's own, times the request's scaling factor. In rad/s or rad/s^2: `own` (the robot's,
// null when it has none), `asked` (the request's), `held` (some joint asked above its own),
// `factor` and `inForce` (null when nothing bounds it).
function rateLimit(p, kind) {
  const own = p.robot[`joint_${kind}_limits`] || null;
  const asked = p.request.limits?.[`joint_${kind}`] || null;
  const factor = p.request.limits?.[`${kind}_scaling`] ?? 1;
  const base = asked && own ? asked.map((a, j) => Math.min(a, own[j])) : asked || own;
  const held = !!(asked && own && asked.some((a, j) => a > own[j]));
  return { own, asked, held, factor, inForce: base ? base.map((v) => v * factor) : null };
}

// The limits a plan was made with, in the page's units (deg, deg/s, deg/s^2; null when none):
// the joints' ranges, the rate limits in force (never above the robot's own) and the robot's
// own. The linear time law keeps no acceleration limit (its ends are velocity steps).
function planLimits(p) {
  const model = p.robot;
  const deg = (a) => (a ? a.map((v) => v * DEG) : null);
  const velocity = rateLimit(p, 'velocity');
  const acceleration = rateLimit(p, 'acceleration');
  const linear = p.endpoint === LINE && p.request.time_scaling === 'linear';
  return {
    lower: deg(model.joint_limits?.lower),
    upper: deg(model.joint_limits?.upper),
    velocity: deg(velocity.inForce),
    acceleration: linear ? null : deg(acceleration.inForce),
    ownVelocity: deg(velocity.own),
    ownAcceleration: deg(acceleration.own),
    rates: { velocity, acceleration: { ...acceleration, linear } },
  };
}

// The robot's own limit of one joint as dotted lines, when it is not the limit in force (a
// request's lower limit, or a scaling factor, made the plan keep less).
function ownLines(j, own, inForce, [x0, x1]) {
  if (!own || (inForce && Math.abs(own - inForce) <= 1e-9 * own)) return [];
  const legend = `robot's ±${fmt(own)}`;
  return [
    { name: `q${j + 1}-lower-own`, legend, color: OWN_COLOR, dash: '2 3', width: 1, points: [[x0, -own], [x1, -own]] },
    { name: `q${j + 1}-upper-own`, color: OWN_COLOR, dash: '2 3', width: 1, points: [[x0, own], [x1, own]] },
  ];
}

// Values in the page's unit, "85 deg/s on every joint" when they are all one.
function degList(a, unit) {
  const v = a.map((x) => +(x * DEG).toFixed(1));
  return v.every((x) => x === v[0]) ? `${v[0]} ${unit} on every joint` : `${v.join(', ')} ${unit}`;
}

// Where one of a plan's rate limits came from, in words: the model's defaults or the user's
// limits (held to the model's, the server's warning then in the summary), and the scaling.
function limitSource(r, unit, what) {
  if (r.linear && !(r.asked || r.factor !== 1)) return `none: the linear time law's velocity steps at its ends are unbounded accelerations${r.own ? ` (the model's ${degList(r.own, unit)} not kept)` : ''}`;
  if (!r.inForce) return `none: the model has no ${what} limits and none were given`;
  let text;
  if (!r.asked) text = `the model's defaults: ${degList(r.own, unit)}`;
  else if (!r.own) text = `your limits: ${degList(r.asked, unit)} (the model has none)`;
  else if (r.held) text = `your limits: ${degList(r.asked, unit)}, held to the model's ${degList(r.own, unit)} (the server's warning below)`;
  else text = `your limits: ${degList(r.asked, unit)}, within the model's ${degList(r.own, unit)}`;
  if (r.factor !== 1) text += `; scaled to ${+(r.factor * 100).toFixed(2)} %`;
  // The limits in force are worth listing when they are neither the asked nor the model's.
  const partly = r.held && r.asked.some((a, j) => a < r.own[j]);
  if (partly || r.factor !== 1) text += `; in force: ${degList(r.inForce, unit)}`;
  return text;
}

// A joint's two limits as dashed lines over [x0, x1], one legend for both.
function limitLines(j, lo, hi, [x0, x1], legend) {
  return [
    { name: `q${j + 1}-lower-limit`, legend, color: LIMIT_COLOR, dash: '5 3', width: 1, points: [[x0, lo], [x1, lo]] },
    { name: `q${j + 1}-upper-limit`, color: LIMIT_COLOR, dash: '5 3', width: 1, points: [[x0, hi], [x1, hi]] },
  ];
}

function drawPlan() {
  const wps = plan.waypoints;
  const lim = planLimits(plan);
  const tEnd = wps.length ? Math.max(plan.started?.duration ?? 0, wps[wps.length - 1].t) : 1;
  const names = plan.started?.joint_names || [];
  // A sequence's segments: a line at each one's start on every time plot.
  // A blended start is where the blend before it joins this segment without stopping: the blend
  // (from where the TCP enters its sphere, `blend_start_time`, to where it leaves it, the
  // segment's end and the next one's start) is shaded across the plot, up to that start's line.
  const blends = (plan.segments || []).map((g, i) => [g, i]).filter(([g]) => typeof g.blend === 'number' && typeof g.blend_start_time === 'number');
  const bounds = plan.segments ? [...(blends.length ? [{
    name: 'segment-blends', legend: undefined, color: BOUNDARY_COLOR, opacity: 0.18,
    spans: blends.map(([g]) => [g.blend_start_time, g.end_time]),
  }] : []), {
    name: 'segment-boundaries', legend: undefined, color: BOUNDARY_COLOR, width: 1.2,
    xs: plan.segments.map((g) => g.start_time),
    labels: plan.segments.map((_, i) => `${i}`),
  }] : [];
  for (let j = 0; j < 7; j++) {
    const title = `q${j + 1}${names[j] && names[j] !== `joint_${j + 1}` ? ` (${names[j]})` : ''}`;
    const color = COLORS[j];
    const q = { name: `q${j + 1}`, legend: `q${j + 1}`, color, gap: WRAP_GAP_DEG, points: wps.map((w) => [w.t, w.joints[j] * DEG]) };
    jointPlots[j].options.title = title;
    jointPlots[j].draw({
      series: [...bounds, q, ...(lim.lower ? limitLines(j, lim.lower[j], lim.upper[j], [0, tEnd], `limits ${fmt(lim.lower[j])}, ${fmt(lim.upper[j])}`) : [])],
    });
    const v = lim.velocity?.[j];
    velocityPlots[j].options.title = title;
    velocityPlots[j].draw({
      series: [...bounds, { ...q, gap: undefined, points: wps.map((w) => [w.t, w.velocities[j] * DEG]) }, ...(v ? limitLines(j, -v, v, [0, tEnd], `limit ±${fmt(v)}`) : []), ...ownLines(j, lim.ownVelocity?.[j], v, [0, tEnd])],
    });
    const a = lim.acceleration?.[j];
    accelerationPlots[j].options.title = title;
    accelerationPlots[j].draw({
      series: [...bounds, { ...q, gap: undefined, points: wps.map((w) => [w.t, w.accelerations[j] * DEG]) }, ...(a ? limitLines(j, -a, a, [0, tEnd], `limit ±${fmt(a)}`) : []), ...ownLines(j, lim.ownAcceleration?.[j], a, [0, tEnd])],
    });
  }
  const rects = [];
  wps.forEach((w, k) => {
    const t0 = k === 0 ? w.t : (w.t + wps[k - 1].t) / 2;
    const t1 = k === wps.length - 1 ? w.t : (w.t + wps[k + 1].t) / 2;
    for (const [lo, hi] of w.feasible_intervals || []) rects.push([t0, t1, lo * DEG, hi * DEG]);
  });
  // A sequence's waypoints carry no feasible intervals: its psi is drawn alone.
  bandPlot.options.title = plan.segments ? 'Arm angle psi' : 'Arm angle psi in its feasible band';
  bandPlot.draw({
    series: [
      ...(plan.segments ? bounds.map((b) => ({ ...b, legend: b.spans ? 'blends' : 'segment starts' })) : [{ name: 'band', legend: 'feasible', color: '#2ca02c', rects }]),
      { name: 'arm-angle', legend: 'psi', color: '#111', width: 2, gap: LEAP_GAP_DEG, points: wps.map((w) => [w.t, w.arm_angle * DEG]) },
    ],
  });
  drawPaths(true);
  const t = wps[cursor]?.t ?? null;
  for (const p of timePlots()) p.setCursor(t);
}

// The extent of everything the arm and its paths reach, the base included, so that the axes of
// the path plots and the 3D view hold the whole arm and do not move with the slider.
function planExtent() {
  if (plan.extentFor === plan.arms.length) return plan.extent;
  const pts = [[0, 0, 0]];
  const stride = Math.max(1, Math.floor(plan.arms.length / 200));
  plan.arms.forEach((a, k) => { if (k % stride === 0 || k === plan.arms.length - 1) pts.push(...a.points, a.tcp); });
  plan.extent = sceneExtent(pts);
  plan.extentFor = plan.arms.length;
  return plan.extent;
}

function drawPaths(full) {
  const wps = plan.waypoints;
  if (!wps.length) return;
  const k = Math.min(cursor, wps.length - 1);
  const arm = plan.arms[k];
  const ext = planExtent();
  const i = { x: 0, y: 1, z: 2 };
  for (const [p, plot] of pathPlots) {
    const range = (c) => {
      const lo = ext.lo[i[c]], hi = ext.hi[i[c]], pad = Math.max(0.03, (hi - lo) * 0.06);
      return [lo - pad, hi + pad];
    };
    plot.options.xRange = range(p[0]);
    plot.options.yRange = range(p[1]);
    if (full || !plot.pathSeries) {
      plot.pathSeries = [
        { name: `elbow-${p}`, legend: 'elbow', color: '#d62728', points: wps.map((w) => axis(w.elbow, p)) },
        { name: `tool-${p}`, legend: 'TCP', color: '#1f77b4', points: wps.map((w) => axis(w.pose.position, p)) },
      ];
      const vias = segmentGoals();
      plot.ends = [
        ...(vias.length ? [{ name: `segment-goals-${p}`, legend: 'segment goals', color: BOUNDARY_COLOR, dots: 3.5, line: false, points: vias.map((v) => axis(v.p, p)) }] : []),
        { name: `start-${p}`, legend: 'start', color: '#2ca02c', dots: 4.5, points: [axis(wps[0].pose.position, p)] },
        { name: `goal-${p}`, legend: 'goal', color: '#b42318', dots: 4.5, points: [axis(wps[wps.length - 1].pose.position, p)] },
      ];
    }
    // The arm under the start and goal markers, so that the TCP's dot does not hide them.
    const armPts = [...arm.points, arm.tcp].map((q) => axis(q, p));
    plot.draw({ series: [...plot.pathSeries, { name: `arm-${p}`, legend: 'arm', color: '#444', width: 3, dots: true, points: armPts }, ...plot.ends] });
  }
  const links = plan.robot.link_lengths;
  arm3d.draw({
    arm,
    circle: redundancyCircle(arm.points[1], arm.points[3], links),
    elbowPath: wps.map((w) => w.elbow),
    toolPath: wps.map((w) => w.pose.position),
    start: wps[0].pose.position,
    goal: wps[wps.length - 1].pose.position,
    vias: segmentGoals(),
    extent: ext,
    floor: Math.ceil(Math.max(...ext.lo.slice(0, 2).map(Math.abs), ...ext.hi.slice(0, 2).map(Math.abs)) * 10) / 10 + 0.1,
    frameSize: Math.max(0.04, ext.radius * 0.12),
  });
}

// A sequence's goals on its way (every segment's but the last's), each labelled with the
// segments that end there ("0, 2": a pick and place comes back above the pick); none for a line.
// A blended segment's goal is the corner its blend cuts: the TCP does not reach it, and its last
// waypoint is where the blend joins the next segment, so the goal is the one requested (a pose's
// position; a goal given as joints is left unmarked, the page has no forward kinematics).
function segmentGoals() {
  const vias = [];
  for (const [i, g] of (plan.segments || []).slice(0, -1).entries()) {
    const blended = typeof g.blend === 'number';
    const p = blended ? plan.request.segments[i]?.goal?.position : plan.waypoints[g.last_waypoint].pose.position;
    if (!p) continue;
    const same = vias.find((v) => Math.hypot(...v.p.map((c, k) => c - p[k])) < 1e-3);
    if (same) same.label += `, ${i}`;
    else vias.push({ p, label: `${i}` });
  }
  return vias;
}

function scheduleRedraw() {
  if (redrawQueued) return;
  redrawQueued = true;
  requestAnimationFrame(() => { redrawQueued = false; if (plan) drawPlan(); });
}

// The tab has no plan (none yet, or its last one failed or was cancelled); if it is on view, every
// view says so and nothing of an older plan stays on the screen.
function showNoPlan(reason, tab = 'plan') {
  tabPlan[tab] = null;
  noPlanReason[tab] = reason;
  if (tab === viewTab) clearViews(reason);
}

function clearViews(reason) {
  plan = null;
  window.swivelPlan = null;
  cursor = 0;
  stopPlaying();
  const slider = byId('slider');
  slider.max = 0;
  slider.value = 0;
  slider.disabled = true;
  byId('play').disabled = true;
  byId('time-readout').textContent = 'no plan';
  byId('progress').value = 0;
  for (const [j, p] of [...jointPlots, ...velocityPlots, ...accelerationPlots].entries()) p.options.title = `q${(j % 7) + 1}`;
  for (const p of timePlots()) p.draw({ series: [], empty: reason });
  for (const [, p] of pathPlots) { p.pathSeries = null; p.draw({ series: [], empty: reason }); }
  arm3d.draw(null, reason);
  summaryMessage(reason);
  byId('segment-summary').hidden = true;
  exportsEnabled(false);
}

// The plan view shows this planning tab's plan: the whole plan, the one still being received, or
// why there is none.
function display(tab) {
  viewTab = tab;
  const p = tabPlan[tab];
  if (!p) {
    clearViews(noPlanReason[tab]);
    return;
  }
  clearViews(p.summary ? '' : 'Planning…');
  plan = p;
  if (p.summary) showPlan();
  else if (p.waypoints.length) drawPlan();
}

// The plan on view, received whole: every view, the slider at its last place, the exports.
function showPlan() {
  window.swivelPlan = plan.api;
  const slider = byId('slider');
  slider.max = plan.waypoints.length - 1;
  slider.disabled = false;
  byId('play').disabled = false;
  cursor = plan.cursor ?? 0;
  drawPlan();
  setCursor(cursor);
  summaryTable();
  exportsEnabled(true);
}

function exportsEnabled(on) {
  for (const id of ['export-json', 'export-csv', 'export-joint-trajectory', 'export-svg', 'joints-from-slider']) byId(id).disabled = !on;
}

function summaryTable() {
  const s = plan.summary;
  const lim = planLimits(plan);
  const list = (a, unit) => a.map((v) => (v * DEG).toFixed(1)).join(', ') + ` ${unit}`;
  const rows = [
    ['robot', `${plan.robot.name}${plan.request.robot.tool ? ', with a tool' : ''}`],
    plan.segments
      ? ['configuration', `${plan.configurationText} at the end (signs of q2, q4, q6)`]
      : ['configuration', `${plan.configurationText} (signs of q2, q4, q6)`],
    ['duration', `${plan.started.duration.toFixed(3)} s`],
    ['waypoints', plan.segments ? `${plan.waypoints.length}, every ${plan.request.sample_time ?? 0.004} s` : plan.waypoints.length],
    ...(plan.segments ? [['segments', `${plan.segments.length}: ${plan.segments.map((g) => g.type.toUpperCase()).join(', ')}`]] : []),
    ['path length', `${s.path_length.toFixed(3)} m`],
    ['max joint step', `${(s.max_joint_step * DEG).toFixed(3)} deg`],
    ['min limit margin', `${(s.min_limit_margin * DEG).toFixed(2)} deg`],
    ['min singularity measure', s.min_singularity_measure.toFixed(3)],
    ['speed limits', limitSource(lim.rates.velocity, 'deg/s', 'speed'), 'summary-velocity-limits'],
    ['acceleration limits', limitSource(lim.rates.acceleration, 'deg/s²', 'acceleration'), 'summary-acceleration-limits'],
    ['max joint velocity', list(s.max_joint_velocity, 'deg/s')],
  ];
  // Against the limits in force, never above the robot's own: 100 % is the most the plan may use.
  const share = (max, limit) => `${Math.max(...max.map((v, j) => (v * DEG) / limit[j] * 100)).toFixed(0)} % at most`;
  if (lim.velocity) rows.push(['of the speed limit', share(s.max_joint_velocity, lim.velocity), 'summary-speed-share']);
  rows.push(['max joint acceleration', s.max_joint_acceleration ? list(s.max_joint_acceleration, 'deg/s²') : 'unbounded (linear time law)']);
  if (lim.acceleration && s.max_joint_acceleration) rows.push(['of the acceleration limit', share(s.max_joint_acceleration, lim.acceleration), 'summary-acceleration-share']);
  rows.push(['max position error', `${s.max_position_error.toExponential(1)} m`]);
  for (const w of plan.warnings || []) rows.push(['warning', w, 'summary-warning']);
  const body = byId('summary').tBodies[0];
  body.replaceChildren();
  for (const [k, v, testid] of rows) {
    const tr = body.insertRow();
    if (testid) tr.dataset.testid = testid;
    if (testid === 'summary-warning') tr.className = 'warning';
    tr.insertCell().textContent = k;
    tr.insertCell().textContent = v;
  }
  const table = byId('segment-summary');
  table.hidden = !plan.segments;
  const seg = table.tBodies[0];
  seg.replaceChildren();
  for (const [i, g] of (plan.segments || []).entries()) {
    const tr = seg.insertRow();
    for (const v of [i, g.type.toUpperCase(), g.start_time.toFixed(3), g.end_time.toFixed(3), configText(g.configuration), blendText(g)]) tr.insertCell().textContent = v;
  }
}

// The blend a segment ends with: "stop" without one (null), else its radius (m) and when the
// TCP enters its sphere (`blend_start_time`, s); it joins the next segment at the segment's end.
function blendText(g) {
  if (typeof g.blend !== 'number') return 'stop';
  return `${fmt(g.blend)} m, from ${g.blend_start_time.toFixed(3)} s`;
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
  plan.cursor = cursor;
  const w = plan.waypoints[cursor];
  const g = w.segment !== undefined ? plan.segments[w.segment] : null;
  const blending = g && typeof g.blend === 'number' && w.t >= g.blend_start_time - 1e-9 && w.segment + 1 < plan.segments.length;
  const segment = g ? `segment ${w.segment} (${g.type.toUpperCase()}${blending ? `, blending into ${w.segment + 1}` : ''}) · ` : '';
  byId('time-readout').textContent = `t = ${w.t.toFixed(3)} s · ${segment}s = ${w.s.toFixed(3)} · psi = ${(w.arm_angle * DEG).toFixed(1).replace(/^-0\.0$/, '0.0')} deg`;
  for (const p of timePlots()) p.setCursor(w.t);
  drawPaths(false);
}

// --- the WebSocket -------------------------------------------------------------------------
// A lost connection is retried on its own (0.5 s, then twice as long each time, at most 10 s);
// the inputs are the page's own and stay as they are.
function connect() {
  if (socket && socket.readyState <= WebSocket.OPEN) return;
  const url = `${location.protocol === 'https:' ? 'wss' : 'ws'}://${location.host}/v1/trajectories/stream`;
  socket = new WebSocket(url);
  connection('connecting', 'connecting…');
  socket.addEventListener('open', () => {
    reconnectDelay = 500;
    connection('connected', 'connected');
    if (tabError.plan?.reconnect) clearError('plan');
  });
  socket.addEventListener('close', () => {
    connection('disconnected', 'disconnected');
    if (tabPlan.plan && !tabPlan.plan.summary) {
      busy(false);
      showNoPlan('No plan: the connection was lost while planning.');
      setStatus('plan', 'no plan (connection lost)');
    }
    showError('plan', [`The connection to the server was lost; trying again in ${(reconnectDelay / 1000).toFixed(1)} s. The inputs are kept.`], true);
    setTimeout(connect, reconnectDelay);
    reconnectDelay = Math.min(reconnectDelay * 2, 10000);
  });
  socket.addEventListener('message', (e) => handle(JSON.parse(e.data)));
}

function configText(c) {
  return [c.shoulder, c.elbow, c.wrist].map((v) => (v > 0 ? '+' : '-')).join('');
}

// The plan as the API sends it: the `started` and `done` members and the waypoints, without the
// stream's `type` and `id`.
function apiPlan(p) {
  const { id: _i, type: _t, waypoints: _n, ...started } = p.started;
  const { id: _j, type: _u, ...done } = p.done;
  return { ...started, ...done, waypoints: p.waypoints };
}

// Request members the page fills from one of its fields, by their JSON pointer (a joint's
// index, or the stream's "/request", around it).
const POINTER_FIELDS = {
  '/limits/joint_velocity': 'speed limits (deg/s)',
  '/limits/joint_acceleration': 'acceleration limits (deg/s²)',
  '/limits/velocity_scaling': 'speed scaling (%)',
  '/limits/acceleration_scaling': 'acceleration scaling (%)',
  '/sample_time': 'sample time (s)',
  '/time_scaling': 'time law',
};

function pointerField(pointer) {
  const bare = (pointer || '').replace(/^\/request(?=\/)/, '').replace(/\/\d+$/, '');
  return POINTER_FIELDS[bare];
}

// A segment's member the editor has a field for: its name on the page and its inputs' test ids.
const SEGMENT_FIELDS = {
  blend_radius: ['blend radius (m)', ['segment-blend']],
  interim: ['arc by a point on it: via x, y, z (m)', ['x', 'y', 'z'].map((a) => `segment-circ-${a}`)],
  center: ['arc by its center: center x, y, z (m)', ['x', 'y', 'z'].map((a) => `segment-circ-${a}`)],
};

function segmentMember(pointer) {
  const m = /^\/segments\/(\d+)\/([a-z_]+)$/.exec(pointer || '');
  return m && SEGMENT_FIELDS[m[2]] ? { index: +m[1], name: SEGMENT_FIELDS[m[2]][0], ids: SEGMENT_FIELDS[m[2]][1].map((t) => `${t}-${m[1]}`) } : null;
}

function segmentField(pointer) {
  const f = segmentMember(pointer);
  return f && `segment ${f.index}: ${f.name}`;
}

function problemLines(p) {
  const where = [];
  if (p.segment !== undefined) where.push(`segment ${p.segment}`);
  if (p.waypoint !== undefined) where.push(`waypoint ${p.waypoint}`);
  if (p.s !== undefined) where.push(`s = ${p.s.toFixed(6)}`);
  if (p.blocking_joints) where.push(`blocking joints: ${p.blocking_joints.map((j) => `q${j}`).join(', ')}`);
  if (p.joints) where.push(`jumping joints: ${p.joints.map((j) => `q${j}`).join(', ')}`);
  if (p.configuration) where.push(`configuration ${configText(p.configuration)}`);
  if (p.minimum_duration !== undefined) where.push(`minimum duration: ${p.minimum_duration.toFixed(3)} s`);
  const fields = (p.errors || []).map((e) => {
    const field = pointerField(e.pointer) || segmentField(e.pointer);
    return `${e.pointer}: ${e.message}${field ? ` (the page's field "${field}")` : ''}`;
  });
  return [`${p.title || 'Error'}: ${p.detail || ''}`, where.join(' · '), ...fields];
}

// A message of the line's stream: it builds the line tab's plan, drawn as it comes when on view.
function handle(m) {
  const p = tabPlan.plan;
  if (m.id !== null && (!p || m.id !== p.id)) return;
  const onView = plan === p;
  switch (m.type) {
    case 'started':
      p.started = m;
      p.configurationText = configText(m.configuration);
      if (onView) byId('progress').max = Math.max(1, m.waypoints);
      setStatus('plan', `streaming ${m.waypoints} waypoints`);
      break;
    case 'waypoint': {
      const { id: _i, type: _t, ...w } = m;
      p.waypoints.push(w);
      p.arms.push(armAt(w, p.robot.link_lengths, p.tool, p.base));
      if (onView) {
        byId('progress').value = p.waypoints.length;
        scheduleRedraw();
      }
      break;
    }
    case 'done': {
      p.done = m;
      p.summary = m.summary;
      p.warnings = m.warnings;
      p.api = apiPlan(p);
      p.cursor = 0;
      busy(false);
      setStatus('plan', `planned: ${p.configurationText}, ${p.started.duration.toFixed(2)} s, ${p.waypoints.length} waypoints`);
      if (onView) showPlan();
      break;
    }
    case 'cancelled':
      busy(false);
      showNoPlan('No plan: cancelled.');
      setStatus('plan', 'no plan (cancelled)');
      break;
    case 'error': {
      busy(false);
      const q = m.problem || {};
      showError('plan', problemLines(q));
      const where = q.s !== undefined ? ` at s = ${q.s.toFixed(4)}` : '';
      showNoPlan(`No plan: ${(q.code || q.title || 'error').replaceAll('_', ' ')}${where}.`);
      setStatus('plan', q.code ? `no plan (${q.code})` : 'no plan (error)');
      break;
    }
    default:
      break;
  }
}

function startPlan() {
  clearError('plan');
  stopPlaying();
  let req;
  try {
    req = request();
  } catch (e) {
    if (!(e instanceof InputError)) throw e;
    showError('plan', [e.message]);
    return;
  }
  if (!socket || socket.readyState !== WebSocket.OPEN) {
    showError('plan', ['Not connected to the server; trying again. The inputs are kept.'], true);
    return;
  }
  const model = robots[byId('robot').value];
  if (!model) {
    showError('plan', ['The robot models are not loaded from the server yet.']);
    return;
  }
  viewTab = 'plan';
  showNoPlan('Planning…');
  const id = `plan-${nextId++}`;
  plan = { id, endpoint: LINE, request: req, robot: model, tool: toolFrame(), base: frame(imported()?.base), waypoints: [], arms: [], configurationText: '' };
  tabPlan.plan = plan;
  busy(true);
  setStatus('plan', 'planning…');
  socket.send(JSON.stringify({ type: 'plan', id, request: req }));
}

// --- the sequence ----------------------------------------------------------------------------
// The segments as the editor holds them, each field as typed: `type` (ptp, lin, circ), the
// goal's `position` (m), its `orientation` ('start': the start's, 'rpy': `rpy` in deg,
// 'quaternion': `quaternion` as w, x, y, z), a PTP's `configuration` ('auto' or '+-+'), a CIRC's
// `circKind` ('interim' or 'center') and `circ` point (m), a LIN's or CIRC's `blend` radius (m;
// empty: it stops at its goal). The editor's rows are drawn from this list.
const segments = [];

function newSegment(type, position) {
  return {
    type, position: position.map(String), orientation: 'start', rpy: ['180', '0', '0'], quaternion: ['0', '1', '0', '0'],
    configuration: 'auto', circKind: 'interim', circ: position.map(String), blend: '',
  };
}

const AXES = ['x', 'y', 'z'];

// A labelled input of the editor whose value is kept in `list[k]` as typed (a list's item or an
// object's member).
function segmentInput(label, list, k, testid, placeholder) {
  const l = document.createElement('label');
  l.append(`${label} `);
  const input = document.createElement('input');
  input.type = 'number';
  input.step = 'any';
  input.value = list[k];
  input.dataset.testid = testid;
  if (placeholder) input.placeholder = placeholder;
  input.addEventListener('input', () => { list[k] = input.value; });
  l.appendChild(input);
  return l;
}

// A labelled select of the editor; `onChange` gets the value.
function segmentSelect(label, options, value, testid, onChange) {
  const l = document.createElement('label');
  l.append(`${label} `);
  const select = document.createElement('select');
  for (const [v, text] of options) {
    const o = document.createElement('option');
    o.value = v;
    o.textContent = text;
    select.appendChild(o);
  }
  select.value = value;
  select.dataset.testid = testid;
  select.addEventListener('change', () => onChange(select.value));
  l.appendChild(select);
  return l;
}

function group(text) {
  const g = document.createElement('span');
  g.className = 'group';
  g.textContent = text;
  return g;
}

function segmentButton(text, label, testid, disabled, onClick) {
  const b = document.createElement('button');
  b.type = 'button';
  b.textContent = text;
  b.title = label;
  b.setAttribute('aria-label', label);
  b.dataset.testid = testid;
  b.disabled = disabled;
  b.addEventListener('click', onClick);
  return b;
}

function segmentRow(g, i) {
  const li = document.createElement('li');
  li.className = 'segment';
  li.dataset.type = g.type;
  li.dataset.index = i;
  const head = document.createElement('div');
  head.className = 'head';
  const index = document.createElement('span');
  index.className = 'index';
  index.textContent = `#${i}`;
  const type = segmentSelect('', [['ptp', 'PTP'], ['lin', 'LIN'], ['circ', 'CIRC']], g.type, `segment-type-${i}`, (v) => { g.type = v; renderSegments(); });
  const kind = document.createElement('span');
  kind.className = 'kind';
  kind.textContent = { ptp: 'joint space', lin: 'line', circ: 'arc' }[g.type];
  const spacer = document.createElement('span');
  spacer.className = 'spacer';
  const move = (k) => () => { [segments[i], segments[k]] = [segments[k], segments[i]]; renderSegments(); };
  head.append(index, type, kind, spacer,
    segmentButton('↑', `move segment ${i} up`, `segment-up-${i}`, i === 0, move(i - 1)),
    segmentButton('↓', `move segment ${i} down`, `segment-down-${i}`, i === segments.length - 1, move(i + 1)),
    segmentButton('✕', `remove segment ${i}`, `segment-remove-${i}`, false, () => { segments.splice(i, 1); renderSegments(); }));
  li.appendChild(head);
  li.appendChild(group('goal, the TCP in the world'));
  AXES.forEach((a, k) => li.appendChild(segmentInput(`${a} (m)`, g.position, k, `segment-goal-${a}-${i}`)));
  const orientation = segmentSelect('orientation', [['start', 'as the start'], ['rpy', 'roll/pitch/yaw'], ['quaternion', 'quaternion']], g.orientation, `segment-orientation-${i}`, (v) => { g.orientation = v; renderSegments(); });
  orientation.querySelector('select').className = 'orientation';
  li.appendChild(orientation);
  if (g.orientation === 'rpy') ['roll', 'pitch', 'yaw'].forEach((a, k) => li.appendChild(segmentInput(`${a} (deg)`, g.rpy, k, `segment-${a}-${i}`)));
  if (g.orientation === 'quaternion') ['w', 'qx', 'qy', 'qz'].forEach((a, k) => li.appendChild(segmentInput(a, g.quaternion, k, `segment-q${a.at(-1)}-${i}`)));
  if (g.type === 'ptp') {
    li.appendChild(segmentSelect('configuration', [['auto', 'nearest'], ...CONFIGS.map((c) => [c, c])], g.configuration, `segment-configuration-${i}`, (v) => { g.configuration = v; }));
  }
  if (g.type === 'circ') {
    const by = segmentSelect('arc by', [['interim', 'a point on it'], ['center', 'its center']], g.circKind, `segment-circ-kind-${i}`, (v) => { g.circKind = v; renderSegments(); });
    by.querySelector('select').classList.add('orientation');
    li.appendChild(by);
    AXES.forEach((a, k) => li.appendChild(segmentInput(`${g.circKind === 'center' ? 'center' : 'via'} ${a} (m)`, g.circ, k, `segment-circ-${a}-${i}`)));
  }
  if (g.type !== 'ptp') {
    const blend = segmentInput('blend radius (m)', g, 'blend', `segment-blend-${i}`, 'stop');
    blend.querySelector('input').min = '0';
    li.appendChild(blend);
  }
  return li;
}

function renderSegments() {
  byId('segment-list').replaceChildren(...segments.map(segmentRow));
}

// The rows of these segments marked as the ones a problem is in (none: unmarked).
function markSegments(indices) {
  for (const li of byId('segment-list').children) li.classList.toggle('bad', !!indices && indices.has(+li.dataset.index));
  for (const e of byId('segment-list').querySelectorAll('input.bad')) e.classList.remove('bad');
}

// Where a new segment goes by default: where the last one ends (the start's position first).
function lastGoal() {
  if (segments.length) return segments[segments.length - 1].position.map(Number);
  if (byId('start-from-joints').checked) return [0.4, 0, 0.4];
  return AXES.map((a) => num(`start-position-${a}`));
}

// The limits the pick and place example filled in for a model without its own (field id ->
// value), emptied again when a model with its own is chosen while they are still as filled.
const exampleLimits = {};

// A pick and place with the tool pointing down: from the start above the table, PTP above the
// pick, LIN down to it, LIN up, PTP above the place, LIN down to it.
function pickAndPlaceExample() {
  byId('start-from-joints').checked = false;
  startFromJoints();
  setPose('start', [0.4, -0.3, 0.4], [180, 0, 0]);
  const steps = [['ptp', [0.5, 0.1, 0.4]], ['lin', [0.5, 0.1, 0.3]], ['lin', [0.5, 0.1, 0.4]], ['ptp', [0.3, -0.4, 0.4]], ['lin', [0.3, -0.4, 0.3]]];
  segments.splice(0, segments.length, ...steps.map(([t, p]) => newSegment(t, p)));
  // A time-optimal plan needs both limits. A robot's own are the ones to keep (the fields are
  // emptied); only where the model has none (the LWA) are limits filled in, if none are typed.
  const model = robots[byId('robot').value];
  for (const [id, own, fill] of [['velocity-limits', model?.joint_velocity_limits, '90'], ['acceleration-limits', model?.joint_acceleration_limits, '180']]) {
    const field = byId(id);
    delete exampleLimits[id];
    if (own) field.value = '';
    else if (!field.value.trim()) {
      field.value = fill;
      exampleLimits[id] = fill;
    }
  }
  renderSegments();
}

// A model with its own limits chosen: the example's stand-ins for the LWA's missing ones go.
function dropExampleLimits() {
  const model = robots[byId('robot').value];
  for (const [id, own] of [['velocity-limits', model?.joint_velocity_limits], ['acceleration-limits', model?.joint_acceleration_limits]]) {
    if (own && id in exampleLimits && byId(id).value === exampleLimits[id]) byId(id).value = '';
    if (own) delete exampleLimits[id];
  }
}

// A number typed in the editor, or an InputError that names the segment and the field.
function segmentNumber(text, what, i) {
  const v = parseFloat(text);
  if (!Number.isFinite(v)) throw new InputError(`Segment ${i}: ${what} needs a number (got "${text}").`);
  return v;
}

function segmentDto(g, i, startOrientation) {
  const position = g.position.map((v, k) => segmentNumber(v, `goal ${AXES[k]} (m)`, i));
  let orientation;
  if (g.orientation === 'start') orientation = startOrientation;
  else if (g.orientation === 'rpy') orientation = { rotation: rpyMatrix(...g.rpy.map((v, k) => segmentNumber(v, ['roll', 'pitch', 'yaw'][k] + ' (deg)', i))) };
  else {
    const [w, x, y, z] = g.quaternion.map((v, k) => segmentNumber(v, ['w', 'qx', 'qy', 'qz'][k], i));
    orientation = { quaternion: { w, x, y, z } };
  }
  const dto = { type: g.type, goal: { position, ...orientation } };
  const c = configurationOf(g.configuration);
  if (g.type === 'ptp' && c) dto.configuration = c;
  if (g.type === 'circ') dto[g.circKind] = g.circ.map((v, k) => segmentNumber(v, `${g.circKind === 'center' ? 'center' : 'interim point'} ${AXES[k]} (m)`, i));
  if (g.type !== 'ptp' && g.blend.trim() !== '') {
    const r = segmentNumber(g.blend, 'blend radius (m)', i);
    if (!(r >= 0)) throw new InputError(`Segment ${i}: the blend radius is a distance, 0 or more (got ${r} m).`);
    dto.blend_radius = r;
  }
  return dto;
}

// The request of POST /v1/trajectories/sequence the page's inputs make. A goal with the start's
// orientation takes the start pose's, or FK's of the start joints.
async function sequenceRequest() {
  if (!segments.length) throw new InputError('No segments: add one ("+ segment"), or load the pick and place example.');
  const robot = robotDto();
  const fromJoints = byId('start-from-joints').checked;
  const start = fromJoints ? { joints: startJoints() } : pose('start');
  let startOrientation;
  if (segments.some((g) => g.orientation === 'start')) {
    if (fromJoints) startOrientation = { rotation: (await post('/v1/fk', { joints: start.joints, robot })).pose.rotation };
    else {
      const { position: _p, ...o } = start;
      startOrientation = o;
    }
  }
  const req = { robot, start, segments: segments.map((g, i) => segmentDto(g, i, startOrientation)) };
  const limits = limitsDto();
  if (limits) req.limits = limits;
  const sampleTime = byId('sequence-sample-time').value.trim();
  if (sampleTime) {
    const t = Number(sampleTime);
    if (!Number.isFinite(t)) throw new InputError(`Sample time: a number of seconds is needed (got "${sampleTime}").`);
    req.sample_time = t;
  }
  return req;
}

// A 422 of the sequence: the error box names the segment (its index and type) and its row is
// marked; an invalid member's pointer into /segments/N marks that row too.
function sequenceProblem(q, req) {
  const where = new Set();
  if (q.segment !== undefined) where.add(q.segment);
  for (const e of q.errors || []) {
    const m = /^\/segments\/(\d+)/.exec(e.pointer || '');
    if (m) where.add(+m[1]);
  }
  const named = [...where].map((i) => `segment ${i} (${(req.segments[i]?.type || '?').toUpperCase()})`);
  showError('seq', [named.length ? `In ${named.join(' and ')}:` : '', ...problemLines(q)]);
  markSegments(where);
  // The fields the problem points at, marked in their rows.
  for (const pointer of new Set([q.pointer, ...(q.errors || []).map((e) => e.pointer)])) {
    for (const id of segmentMember(pointer)?.ids || []) document.querySelector(`[data-testid="${id}"]`)?.classList.add('bad');
  }
  const code = (q.code || q.title || 'error').replaceAll('_', ' ');
  showNoPlan(`No sequence: ${code}${q.segment !== undefined ? ` in segment ${q.segment}` : ''}.`, 'seq');
  setStatus('seq', `no sequence (${q.code || 'error'}${q.segment !== undefined ? `, segment ${q.segment}` : ''})`);
}

async function startSequence() {
  clearError('seq');
  markSegments(null);
  stopPlaying();
  const model = robots[byId('robot').value];
  let req;
  try {
    if (!model) throw new InputError('The robot models are not loaded from the server yet.');
    req = await sequenceRequest();
  } catch (e) {
    if (e instanceof InputError) showError('seq', [e.message]);
    else showError('seq', ["The start joints' orientation (for the goals with the start's):", ...problemLines(e)]);
    return;
  }
  const id = `sequence-${nextId++}`;
  viewTab = 'seq';
  showNoPlan('Planning the sequence…', 'seq');
  const p = { id, endpoint: SEQUENCE, request: req, robot: model, tool: toolFrame(), base: frame(imported()?.base), waypoints: [], arms: [], configurationText: '' };
  tabPlan.seq = p;
  plan = p;
  busy(true);
  setStatus('seq', 'planning the sequence…');
  const abort = new AbortController();
  sequenceAbort = abort;
  let r;
  let answer;
  try {
    r = await fetch(SEQUENCE, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(req), signal: abort.signal });
    answer = await r.json();
  } catch (e) {
    if (tabPlan.seq !== p) return;
    busy(false);
    sequenceAbort = null;
    const cancelled = e.name === 'AbortError';
    if (!cancelled) showError('seq', [`The server did not answer: ${e.message}`]);
    showNoPlan(cancelled ? 'No sequence: cancelled.' : 'No sequence: the server did not answer.', 'seq');
    setStatus('seq', cancelled ? 'no sequence (cancelled)' : 'no sequence (no answer)');
    return;
  }
  if (tabPlan.seq !== p) return;
  busy(false);
  sequenceAbort = null;
  if (!r.ok) {
    sequenceProblem(answer, req);
    return;
  }
  Object.assign(p, {
    api: answer,
    started: { duration: answer.duration, joint_names: answer.joint_names },
    configurationText: configText(answer.configuration),
    waypoints: answer.waypoints,
    arms: answer.waypoints.map((w) => armAt(w, model.link_lengths, p.tool, p.base)),
    summary: answer.summary,
    warnings: answer.warnings,
    segments: answer.segments,
    cursor: 0,
  });
  setStatus('seq', `planned: ${answer.segments.length} segments, ${answer.duration.toFixed(2)} s, ${answer.waypoints.length} waypoints`);
  if (plan === p) showPlan();
}

function stopPlaying() {
  if (playing) cancelAnimationFrame(playing);
  playing = null;
  byId('play').textContent = '▶';
  byId('play').setAttribute('aria-label', 'play');
}

function play() {
  if (playing) { stopPlaying(); return; }
  if (!plan || !plan.waypoints.length) return;
  if (cursor >= plan.waypoints.length - 1) setCursor(0);
  byId('play').textContent = '⏸';
  byId('play').setAttribute('aria-label', 'pause');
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

// --- export --------------------------------------------------------------------------------
function download(name, type, text) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}

// CSV and JointTrajectory are the REST endpoints' own formats: the plan's request is sent again
// to its endpoint (planning is deterministic, so the answer is the plan shown).
async function exportRest(kind) {
  if (!plan?.summary) return;
  const p = plan;
  const { include: _i, ...req } = p.request;
  const headers = { 'content-type': 'application/json' };
  if (kind === 'csv') headers.accept = 'text/csv';
  else req.format = 'joint_trajectory';
  const r = await fetch(p.endpoint, { method: 'POST', headers, body: JSON.stringify(req) });
  const tab = p.endpoint === SEQUENCE ? 'seq' : 'plan';
  if (!r.ok) {
    showError(tab, ['Export failed.', ...problemLines(await r.json())]);
    return;
  }
  const text = await r.text();
  const name = tab === 'seq' ? 'swivel-sequence' : 'swivel-plan';
  if (kind === 'csv') download(`${name}.csv`, 'text/csv', text);
  else download(tab === 'seq' ? 'swivel-sequence-joint-trajectory.json' : 'swivel-joint-trajectory.json', 'application/json', text);
}

// --- self-motion ---------------------------------------------------------------------------
async function post(path, body) {
  const r = await fetch(path, { method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(body) });
  const json = await r.json();
  if (!r.ok) throw json;
  return json;
}

function selfMotionEmpty(reason) {
  for (const p of selfPlots) p.draw({ series: [], empty: reason });
  for (const [, p] of circlePlots) p.draw({ series: [], empty: reason });
}

async function selfMotion() {
  clearError('self');
  setStatus('self', 'self-motion: computing…');
  try {
    const robot = robotDto();
    let startPose = pose('start');
    let c = configuration() || { shoulder: 1, elbow: 1, wrist: 1 };
    let markers = [];
    let from = 'the start pose';
    if (byId('start-from-joints').checked) {
      // The pose and configuration of the start joints, and their own arm angle marked.
      const fk = await post('/v1/fk', { joints: startJoints(), robot });
      startPose = { position: fk.pose.position, rotation: fk.pose.rotation };
      c = fk.configuration;
      from = 'the start joints\' pose';
      if (fk.arm_angle !== null && fk.arm_angle !== undefined) markers = [{ x: fk.arm_angle * DEG, label: 'start joints', color: '#111' }];
    }
    const body = { pose: startPose, configuration: c, robot };
    const profile = await post('/v1/arm-angle/profile', { ...body, samples: 361 });
    if (profile.reason) {
      selfMotionEmpty(`No self-motion: ${profile.reason.detail}`);
      setStatus('self', `no self-motion (${profile.reason.code || 'unreachable'})`);
      return;
    }
    const psi = profile.arm_angles.map((a) => a * DEG);
    const lim = robots[byId('robot').value]?.joint_limits;
    const feasible = profile.feasible_intervals.map(([lo, hi]) => [lo * DEG, hi * DEG, -185, 185]);
    const intervals = profile.feasible_intervals.map(([a, b]) => `[${(a * DEG).toFixed(1)}, ${(b * DEG).toFixed(1)}]`).join(' ∪ ') || 'none';
    selfPlots.forEach((plot, j) => {
      const series = [
        { name: 'feasible', legend: 'feasible', color: '#2ca02c', rects: feasible },
        { name: `q${j + 1}`, legend: `q${j + 1}`, color: COLORS[j], gap: LEAP_GAP_DEG, points: profile.joints.map((q, i) => [psi[i], q[j] * DEG]) },
      ];
      if (lim) series.push(...limitLines(j, lim.lower[j] * DEG, lim.upper[j] * DEG, [-180, 180], `limits ${fmt(lim.lower[j] * DEG)}, ${fmt(lim.upper[j] * DEG)}`));
      plot.draw({ series, markers });
    });
    byId('self-motion-hint').textContent = `Joints of ${from} (${configText(c)}) over every arm angle psi; shaded: the feasible psi, ${intervals} deg. Gaps: a joint wrapping through ±180 deg.`;
    const best = (await post('/v1/arm-angle/feasible', body)).configurations.find((k) => configText(k.configuration) === configText(c))?.best_arm_angle;
    for (const [p, plot] of circlePlots) {
      const s = [{ name: `circle-${p}`, legend: 'elbow over psi', color: '#9467bd', points: profile.elbow_positions.map((e) => axis(e, p)) }];
      if (best !== null && best !== undefined) {
        const i = psi.reduce((bi, v, k) => (Math.abs(v - best * DEG) < Math.abs(psi[bi] - best * DEG) ? k : bi), 0);
        s.push({ name: `best-${p}`, legend: 'best psi', color: '#2ca02c', dots: true, points: [axis(profile.elbow_positions[i], p)] });
      }
      s.push({ name: `base-${p}`, legend: 'base', color: '#444', dots: true, points: [[0, 0]] });
      plot.draw({ series: s });
    }
    setStatus('self', `self-motion of ${from}, ${configText(c)}: feasible psi ${intervals} deg`);
  } catch (problem) {
    const lines = problem instanceof InputError ? [problem.message] : problemLines(problem);
    showError('self', lines);
    selfMotionEmpty(`No self-motion: ${problem.message || problem.code || problem.title || 'error'}`);
    setStatus('self', 'no self-motion (error)');
  }
}

// 'plan' (a line), 'seq' (a sequence) or 'self' (the self-motion). The two planning tabs share
// the plan view, each showing its own plan; the form shows the tab's own controls.
function showTab(tab) {
  activeTab = tab;
  const self = tab === 'self';
  document.body.dataset.tab = tab;
  byId('plan-view').hidden = self;
  byId('self-motion-view').hidden = !self;
  byId('plan-tab').classList.toggle('active', tab === 'plan');
  byId('sequence-tab').classList.toggle('active', tab === 'seq');
  byId('self-motion-tab').classList.toggle('active', self);
  byId('status').textContent = tabStatus[activeTab];
  renderError();
  if (self) selfMotion();
  else if (tab !== viewTab || !plan) {
    stopPlaying();
    display(tab);
  }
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
byId('form').addEventListener('submit', (e) => {
  e.preventDefault();
  if (activeTab === 'seq') startSequence();
  else startPlan();
});
byId('cancel').addEventListener('click', () => {
  if (sequenceAbort) sequenceAbort.abort();
  const p = tabPlan.plan;
  if (p && !p.summary && socket) socket.send(JSON.stringify({ type: 'cancel', id: p.id }));
});
byId('slider').addEventListener('input', (e) => { stopPlaying(); setCursor(parseInt(e.target.value, 10)); });
byId('play').addEventListener('click', play);
byId('arm-3d-reset').addEventListener('click', () => arm3d.reset());
byId('plan-tab').addEventListener('click', () => showTab('plan'));
byId('sequence-tab').addEventListener('click', () => showTab('seq'));
byId('self-motion-tab').addEventListener('click', () => showTab('self'));
byId('segment-add').addEventListener('click', () => {
  segments.push(newSegment(segments.length ? segments[segments.length - 1].type : 'ptp', lastGoal()));
  renderSegments();
});
byId('sequence-example').addEventListener('click', pickAndPlaceExample);
for (const prefix of ['start', 'goal']) {
  byId(`${prefix}-orientation`).addEventListener('change', () => orientationKind(prefix));
  orientationKind(prefix);
}
byId('robot').addEventListener('change', () => { robotFacts(); dropExampleLimits(); if (activeTab === 'self') selfMotion(); });
function startFromJoints() {
  const on = byId('start-from-joints').checked;
  byId('start-pose').disabled = on;
  for (let j = 1; j <= 7; j++) byId(`start-joint-${j}`).disabled = !on;
}
byId('start-from-joints').addEventListener('change', startFromJoints);
byId('start-joint-unit').addEventListener('change', (e) => {
  const k = e.target.value === 'rad' ? 1 / DEG : DEG;
  for (let j = 1; j <= 7; j++) {
    const v = num(`start-joint-${j}`);
    if (Number.isFinite(v)) byId(`start-joint-${j}`).value = +(v * k).toFixed(6);
  }
  robotFacts();
});
byId('joints-from-slider').addEventListener('click', () => {
  if (!plan?.summary) return;
  const k = byId('start-joint-unit').value === 'rad' ? 1 : DEG;
  plan.waypoints[cursor].joints.forEach((q, j) => { byId(`start-joint-${j + 1}`).value = +(q * k).toFixed(6); });
  byId('start-from-joints').checked = true;
  startFromJoints();
});
byId('urdf-import').addEventListener('click', async () => {
  const tip = byId('urdf-tip').value.trim();
  const r = await fetch(`/v1/robots/urdf${tip ? `?tip=${encodeURIComponent(tip)}` : ''}`, {
    method: 'POST', headers: { 'content-type': 'application/xml' }, body: byId('urdf-text').value,
  });
  const answer = await r.json();
  if (!r.ok) {
    byId('urdf-result').textContent = problemLines(answer).filter(Boolean).join(' · ');
    return;
  }
  const name = /<robot[^>]*name="([^"]*)"/.exec(byId('urdf-text').value)?.[1] || 'imported';
  robots.urdf = {
    ...answer,
    name: `URDF ${name}`,
    description: `URDF "${name}"${answer.tool ? ', with its tool' : ''}${answer.base ? ', on its base' : ''}`,
    dto: answer,
  };
  let option = document.querySelector('#robot option[value="urdf"]');
  if (!option) {
    option = document.createElement('option');
    option.value = 'urdf';
    byId('robot').appendChild(option);
  }
  option.textContent = `URDF: ${name}`;
  byId('robot').value = 'urdf';
  byId('urdf-result').textContent = `Imported "${name}": joints ${answer.joint_names.join(', ')}.`;
  robotFacts();
  if (activeTab === 'self') selfMotion();
});
byId('export-json').addEventListener('click', () => {
  if (window.swivelPlan) download(plan.endpoint === SEQUENCE ? 'swivel-sequence.json' : 'swivel-plan.json', 'application/json', JSON.stringify(window.swivelPlan, null, 1));
});
byId('export-csv').addEventListener('click', () => exportRest('csv'));
byId('export-joint-trajectory').addEventListener('click', () => exportRest('joint_trajectory'));
byId('export-svg').addEventListener('click', () => download('swivel-plots.svg', 'image/svg+xml', plotsAsSvg(byId('plan-view'))));
byId('export-self-motion-svg').addEventListener('click', () => download('swivel-self-motion.svg', 'image/svg+xml', plotsAsSvg(byId('self-motion-view'))));

startFromJoints();
renderSegments();
clearViews(noPlanReason.plan);
selfMotionEmpty('Open this tab to compute the self-motion.');
fetch('/v1/robots')
  .then((r) => r.json())
  .then((list) => { for (const r of list.robots) robots[r.name] = r; robotFacts(); })
  .catch(() => showError('plan', ['Could not load the robot models from the server.']));
connect();
