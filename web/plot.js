// A small SVG plotting module: line series, shaded rectangles, axes with ticks, a cursor, hover
// read-outs and decimation of long series. No dependencies.

const SVG = 'http://www.w3.org/2000/svg';
const MAX_POINTS = 4000;

function el(name, attrs = {}, parent) {
  const e = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

// Round tick steps (1, 2, 5 times a power of ten) covering [lo, hi] with about n ticks.
export function ticks(lo, hi, n = 6) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / n;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out;
}

function extent(values, pad = 0.05) {
  let lo = Infinity, hi = -Infinity;
  for (const v of values) if (Number.isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); }
  if (!Number.isFinite(lo)) return [0, 1];
  if (hi - lo < 1e-9) { lo -= 1; hi += 1; }
  const p = (hi - lo) * pad;
  return [lo - p, hi + p];
}

function decimate(points) {
  if (points.length <= MAX_POINTS) return points;
  const stride = Math.ceil(points.length / MAX_POINTS);
  const out = points.filter((_, i) => i % stride === 0);
  if (out[out.length - 1] !== points[points.length - 1]) out.push(points[points.length - 1]);
  return out;
}

const fmt = (v) => String(+v.toPrecision(Math.abs(v) >= 1 ? 4 : 3));

// One plot in a container element. `options`: {title, xLabel, yLabel, height, equal, xRange, yRange}.
export class Plot {
  constructor(container, options = {}) {
    // Each plot has a cell of its own, which it measures; several may share a container.
    this.container = document.createElement('div');
    this.container.className = 'plotcell';
    container.appendChild(this.container);
    this.options = options;
    this.data = { series: [] };
    this.cursor = null;
    this.svg = el('svg', { class: 'plot', role: 'img', 'aria-label': options.title || 'plot' }, this.container);
    this.tip = document.createElement('div');
    this.tip.className = 'tip';
    this.container.appendChild(this.tip);
    this.svg.addEventListener('mousemove', (e) => this.hover(e));
    this.svg.addEventListener('mouseleave', () => { this.tip.style.display = 'none'; });
    // Redraw when the cell's width changes, in the next frame (never inside the observer).
    this.width = 0;
    new ResizeObserver(() => {
      if (this.container.clientWidth !== this.width) requestAnimationFrame(() => this.render());
    }).observe(this.container);
  }

  // series: [{name, color, points: [[x, y]], dash?, width?} | {name, color, rects: [[x0, x1, y0, y1]]}]
  // markers: [{x, label, color}]
  draw(data) {
    this.data = data;
    this.render();
  }

  setCursor(x) {
    this.cursor = x;
    this.render();
  }

  render() {
    const { series = [], markers = [] } = this.data;
    const o = this.options;
    this.width = this.container.clientWidth;
    const width = Math.max(this.width || 600, 240);
    const height = o.height || 260;
    const m = { l: 52, r: 18, t: o.title ? 22 : 8, b: 34 };
    this.svg.setAttribute('viewBox', `0 0 ${width} ${height}`);
    this.svg.setAttribute('width', width);
    this.svg.setAttribute('height', height);
    this.svg.replaceChildren();
    const xs = [], ys = [];
    for (const s of series) {
      for (const [x, y] of s.points || []) { xs.push(x); ys.push(y); }
      for (const [x0, x1, y0, y1] of s.rects || []) { xs.push(x0, x1); ys.push(y0, y1); }
    }
    let [x0, x1] = o.xRange || extent(xs, 0);
    let [y0, y1] = o.yRange || extent(ys);
    const pw = width - m.l - m.r, ph = height - m.t - m.b;
    if (o.equal) {
      // Same scale on both axes, so circles look round.
      const sx = pw / (x1 - x0), sy = ph / (y1 - y0), s = Math.min(sx, sy);
      const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
      x0 = cx - pw / s / 2; x1 = cx + pw / s / 2; y0 = cy - ph / s / 2; y1 = cy + ph / s / 2;
    }
    this.scale = { x0, x1, y0, y1, m, pw, ph };
    const X = (x) => m.l + ((x - x0) / (x1 - x0)) * pw;
    const Y = (y) => m.t + ph - ((y - y0) / (y1 - y0)) * ph;
    if (o.title) el('text', { x: m.l, y: 15, class: 'title' }, this.svg).textContent = o.title;
    const axes = el('g', { class: 'axes' }, this.svg);
    for (const t of ticks(x0, x1, Math.max(2, Math.floor(pw / 80)))) {
      el('line', { x1: X(t), x2: X(t), y1: m.t, y2: m.t + ph, class: 'grid' }, axes);
      el('text', { x: X(t), y: m.t + ph + 14, 'text-anchor': 'middle' }, axes).textContent = fmt(t);
    }
    for (const t of ticks(y0, y1, Math.max(2, Math.floor(ph / 40)))) {
      el('line', { x1: m.l, x2: m.l + pw, y1: Y(t), y2: Y(t), class: 'grid' }, axes);
      el('text', { x: m.l - 4, y: Y(t) + 4, 'text-anchor': 'end' }, axes).textContent = fmt(t);
    }
    el('rect', { x: m.l, y: m.t, width: pw, height: ph, class: 'frame' }, axes);
    if (o.xLabel) el('text', { x: m.l + pw / 2, y: height - 4, 'text-anchor': 'middle' }, axes).textContent = o.xLabel;
    if (o.yLabel) {
      el('text', { x: 12, y: m.t + ph / 2, 'text-anchor': 'middle', transform: `rotate(-90 12 ${m.t + ph / 2})` }, axes).textContent = o.yLabel;
    }
    const clip = `clip-${Math.random().toString(36).slice(2)}`;
    el('rect', { x: m.l, y: m.t, width: pw, height: ph }, el('clipPath', { id: clip }, el('defs', {}, this.svg)));
    const body = el('g', { 'clip-path': `url(#${clip})` }, this.svg);
    for (const s of series) {
      if (s.rects) {
        const d = s.rects.map(([a, b, c, e]) => `M${X(a)},${Y(c)}H${X(b)}V${Y(e)}H${X(a)}Z`).join('');
        el('path', { d, fill: s.color, 'fill-opacity': s.opacity ?? 0.25, stroke: 'none', 'data-series': s.name, 'data-points': s.rects.length }, body);
        continue;
      }
      const pts = decimate(s.points);
      const d = pts.map(([x, y], i) => `${i ? 'L' : 'M'}${X(x).toFixed(1)},${Y(y).toFixed(1)}`).join('');
      const attrs = { d, fill: 'none', stroke: s.color, 'stroke-width': s.width || 1.5, 'data-series': s.name, 'data-points': pts.length };
      if (s.dash) attrs['stroke-dasharray'] = s.dash;
      if (pts.length !== s.points.length) attrs['data-points-total'] = s.points.length;
      el('path', attrs, body);
      if (s.dots) for (const [x, y] of pts) el('circle', { cx: X(x), cy: Y(y), r: 3, fill: s.color }, body);
    }
    for (const mk of markers) {
      el('line', { x1: X(mk.x), x2: X(mk.x), y1: m.t, y2: m.t + ph, stroke: mk.color || '#c00', 'stroke-width': 2, class: 'marker' }, body);
      el('text', { x: X(mk.x) + 4, y: m.t + ph - 8, fill: mk.color || '#c00', class: 'marker-label' }, body).textContent = mk.label;
    }
    if (this.cursor !== null && this.cursor >= x0 && this.cursor <= x1) {
      el('line', { x1: X(this.cursor), x2: X(this.cursor), y1: m.t, y2: m.t + ph, class: 'cursor' }, body);
    }
    const legend = series.filter((s) => s.legend);
    legend.forEach((s, i) => {
      const lx = m.l + 8 + i * 44;
      el('line', { x1: lx, x2: lx + 12, y1: m.t + 10, y2: m.t + 10, stroke: s.color, 'stroke-width': 3 }, this.svg);
      el('text', { x: lx + 15, y: m.t + 14, class: 'legend' }, this.svg).textContent = s.legend;
    });
  }

  // Values of every line series at the point nearest the pointer's x.
  hover(e) {
    const s = this.scale;
    if (!s) return;
    const box = this.svg.getBoundingClientRect();
    const px = ((e.clientX - box.left) / box.width) * (s.m.l + s.pw + s.m.r);
    const x = s.x0 + ((px - s.m.l) / s.pw) * (s.x1 - s.x0);
    const lines = (this.data.series || []).filter((q) => q.points && q.points.length && q.legend);
    if (!lines.length || px < s.m.l || px > s.m.l + s.pw) { this.tip.style.display = 'none'; return; }
    const rows = lines.map((q) => {
      let best = q.points[0];
      for (const p of q.points) if (Math.abs(p[0] - x) < Math.abs(best[0] - x)) best = p;
      return `${q.legend}: ${fmt(best[1])}`;
    });
    this.tip.textContent = `${this.options.xLabel || 'x'} ${fmt(x)} · ${rows.join(' · ')}`;
    this.tip.style.display = 'block';
  }
}
