// A small SVG plotting module: line series, shaded rectangles, axes with ticks and units, a
// cursor, hover read-outs, a legend laid out by its text, gaps where a curve wraps, an "empty"
// state that says why, and decimation of long series. No dependencies.
//
// Every style is an attribute of the SVG itself (not a class of the page's style sheet), so that a
// plot saved as a file looks as it does on the page.

export const SVG = 'http://www.w3.org/2000/svg';
const MAX_POINTS = 4000;
// An estimate of the width of one character of the 10-11 px labels, to lay the legend out
// without measuring text (which a hidden plot cannot do).
const CHAR_WIDTH = 6.2;
export const FONT = 'system-ui, sans-serif';

export function el(name, attrs = {}, parent) {
  const e = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (parent) parent.appendChild(e);
  return e;
}

// Round tick steps (1, 2, 5 times a power of ten; on an axis of angles wider than 60 deg, 15, 30,
// 45, 90 or 180 deg) covering [lo, hi] with about n ticks, and never fewer than three when the
// range allows: one label alone is no scale.
export function ticks(lo, hi, n = 6, angle = false) {
  if (!(hi > lo)) return [lo];
  const raw = (hi - lo) / n;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = angle && hi - lo >= 60
    ? [15, 30, 45, 90, 180, 360].find((s) => s >= raw)
    : [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw);
  const out = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  return out.length < 3 && n < 12 ? ticks(lo, hi, n * 2, angle) : out;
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

// Words in lines of at most `width` characters (a longer word has a line of its own).
function wrap(sentence, width) {
  const lines = [];
  for (const word of sentence.split(' ')) {
    const last = lines[lines.length - 1];
    if (last !== undefined && last.length + 1 + word.length <= width) lines[lines.length - 1] = `${last} ${word}`;
    else lines.push(word);
  }
  return lines;
}

export const fmt = (v) => String(+v.toPrecision(Math.abs(v) >= 1 ? 4 : 3));

// One plot in a container element. `options`: {title, xLabel, yLabel, height, equal, xRange,
// yRange, xAngle, yAngle (axes of angles in deg, ticked at 15, 30, 45, 90 or 180)}.
export class Plot {
  constructor(container, options = {}) {
    // Each plot has a cell of its own, which it measures; several may share a container.
    this.container = document.createElement('div');
    this.container.className = 'plotcell';
    container.appendChild(this.container);
    this.options = options;
    this.data = { series: [] };
    this.cursor = null;
    this.cursorLine = null;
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

  // series: [{name, color, points: [[x, y]], dash?, width?, gap?, dots?, legend?}
  //          | {name, color, rects: [[x0, x1, y0, y1]], legend?}
  //          | {name, color, xs: [x], labels?: [text], dash?, legend?}
  //          | {name, color, spans: [[x0, x1]], opacity?, legend?}]
  // `xs`: vertical lines across the plot at these x (one path; data-points is their count),
  // each labelled at the top unless it would run into the label before it.
  // `line: false`: the points alone (with `dots`), no line between them.
  // `gap`: a step in y larger than this starts a new piece of the curve (a joint wrapping
  // through +-180 deg is drawn with a gap, never with a line across the plot).
  // markers: [{x, label, color}]; empty: a sentence saying why there is nothing to plot.
  draw(data) {
    this.data = data;
    this.render();
  }

  // Moves the cursor line only (the plot is not redrawn: playing a long plan stays cheap).
  setCursor(x) {
    this.cursor = x;
    this.placeCursor();
  }

  placeCursor() {
    const s = this.scale;
    if (!this.cursorLine || !s) return;
    const inside = this.cursor !== null && this.cursor >= s.x0 && this.cursor <= s.x1;
    const px = inside ? s.m.l + ((this.cursor - s.x0) / (s.x1 - s.x0)) * s.pw : -10;
    this.cursorLine.setAttribute('x1', px);
    this.cursorLine.setAttribute('x2', px);
    this.cursorLine.setAttribute('visibility', inside ? 'visible' : 'hidden');
  }

  legendItems(series) {
    return series.filter((s) => s.legend).map((s) => ({ s, w: 22 + s.legend.length * CHAR_WIDTH }));
  }

  render() {
    const { series = [], markers = [], empty } = this.data;
    const o = this.options;
    this.width = this.container.clientWidth;
    const width = Math.max(this.width || 600, 200);
    const height = o.height || 260;
    // The legend goes on the title's line when both fit, else on lines of its own under it.
    const items = empty ? [] : this.legendItems(series);
    const legendWidth = items.reduce((a, i) => a + i.w, 0);
    const titleWidth = (o.title || '').length * (CHAR_WIDTH + 0.4) + 12;
    const m = { l: 50, r: 12, t: o.title ? 22 : 8, b: o.xLabel ? 32 : 18 };
    if (items.length && titleWidth + legendWidth <= width - 8) {
      let x = width - m.r - legendWidth;
      for (const i of items) { i.x = x; i.y = 12; x += i.w; }
    } else {
      let x = 8, y = m.t + 8;
      for (const i of items) {
        if (x > 8 && x + i.w > width - 4) { x = 8; y += 15; }
        i.x = x; i.y = y; x += i.w;
      }
      if (items.length) m.t = y + 10;
    }
    this.svg.setAttribute('viewBox', `0 0 ${width} ${height}`);
    this.svg.setAttribute('width', width);
    this.svg.setAttribute('height', height);
    this.svg.setAttribute('font-family', FONT);
    this.svg.setAttribute('font-size', 11);
    this.svg.replaceChildren();
    this.cursorLine = null;
    el('rect', { x: 0, y: 0, width, height, fill: '#fff' }, this.svg);
    if (o.title) el('text', { x: 8, y: 15, 'font-weight': 600 }, this.svg).textContent = o.title;
    const pw = width - m.l - m.r, ph = height - m.t - m.b;
    if (empty) {
      // No numbers on the axes: an empty plot has no scale, and 0..1 would be a lie.
      this.scale = null;
      this.svg.setAttribute('data-empty', empty);
      el('rect', { x: m.l, y: m.t, width: pw, height: ph, fill: '#fafbfc', stroke: '#c5cad3' }, this.svg);
      const lines = wrap(empty, Math.max(8, Math.floor((pw - 10) / CHAR_WIDTH)));
      const text = el('text', { x: m.l + pw / 2, y: m.t + ph / 2 + 4 - (lines.length - 1) * 7, 'text-anchor': 'middle', fill: '#667', class: 'empty' }, this.svg);
      lines.forEach((line, i) => { el('tspan', { x: m.l + pw / 2, dy: i ? 14 : 0 }, text).textContent = line; });
      this.axisLabels(m, pw, ph, width, height);
      return;
    }
    this.svg.removeAttribute('data-empty');
    const xs = [], ys = [];
    for (const s of series) {
      for (const [x, y] of s.points || []) { xs.push(x); ys.push(y); }
      for (const [x0, x1, y0, y1] of s.rects || []) { xs.push(x0, x1); ys.push(y0, y1); }
      xs.push(...(s.xs || []));
      for (const [a, b] of s.spans || []) xs.push(a, b);
    }
    let [x0, x1] = o.xRange || extent(xs, 0);
    let [y0, y1] = o.yRange || extent(ys);
    if (o.equal) {
      // Same scale on both axes, so circles look round.
      const sx = pw / (x1 - x0), sy = ph / (y1 - y0), s = Math.min(sx, sy);
      const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
      x0 = cx - pw / s / 2; x1 = cx + pw / s / 2; y0 = cy - ph / s / 2; y1 = cy + ph / s / 2;
    }
    this.scale = { x0, x1, y0, y1, m, pw, ph };
    const X = (x) => m.l + ((x - x0) / (x1 - x0)) * pw;
    const Y = (y) => m.t + ph - ((y - y0) / (y1 - y0)) * ph;
    const axes = el('g', { class: 'axes' }, this.svg);
    for (const t of ticks(x0, x1, Math.max(2, Math.floor(pw / 70)), o.xAngle)) {
      el('line', { x1: X(t), x2: X(t), y1: m.t, y2: m.t + ph, stroke: '#eef0f3' }, axes);
      el('text', { x: X(t), y: m.t + ph + 13, 'text-anchor': 'middle', fill: '#333' }, axes).textContent = fmt(t);
    }
    for (const t of ticks(y0, y1, Math.max(2, Math.floor(ph / 32)), o.yAngle)) {
      el('line', { x1: m.l, x2: m.l + pw, y1: Y(t), y2: Y(t), stroke: '#eef0f3' }, axes);
      el('text', { x: m.l - 4, y: Y(t) + 4, 'text-anchor': 'end', fill: '#333' }, axes).textContent = fmt(t);
    }
    el('rect', { x: m.l, y: m.t, width: pw, height: ph, fill: 'none', stroke: '#aab', class: 'frame' }, axes);
    this.axisLabels(m, pw, ph, width, height);
    const clip = `clip-${Math.random().toString(36).slice(2)}`;
    el('rect', { x: m.l, y: m.t, width: pw, height: ph }, el('clipPath', { id: clip }, el('defs', {}, this.svg)));
    const body = el('g', { 'clip-path': `url(#${clip})` }, this.svg);
    for (const s of series) {
      if (s.rects) {
        const d = s.rects.map(([a, b, c, e]) => `M${X(a)},${Y(c)}H${X(b)}V${Y(e)}H${X(a)}Z`).join('');
        el('path', { d, fill: s.color, 'fill-opacity': s.opacity ?? 0.25, stroke: 'none', 'data-series': s.name, 'data-points': s.rects.length }, body);
        continue;
      }
      if (s.spans) {
        // Bands across the plot's height between these x (data-points is their count).
        const d = s.spans.map(([a, b]) => `M${X(a).toFixed(1)},${m.t}H${X(b).toFixed(1)}V${m.t + ph}H${X(a).toFixed(1)}Z`).join('');
        el('path', { d, fill: s.color, 'fill-opacity': s.opacity ?? 0.25, stroke: 'none', 'data-series': s.name, 'data-points': s.spans.length }, body);
        continue;
      }
      if (s.xs) {
        const d = s.xs.map((x) => `M${X(x).toFixed(1)},${m.t}V${m.t + ph}`).join('');
        const attrs = { d, fill: 'none', stroke: s.color, 'stroke-width': s.width || 1.2, 'data-series': s.name, 'data-points': s.xs.length };
        if (s.dash) attrs['stroke-dasharray'] = s.dash;
        el('path', attrs, body);
        let last = -Infinity;
        (s.labels || []).forEach((label, i) => {
          const px = X(s.xs[i]) + 2;
          if (px < last + 4) return;
          // A white halo keeps the label readable over the curves and limit lines under it.
          el('text', { x: px, y: m.t + 10, 'font-size': 9, 'font-weight': 700, fill: s.color, stroke: '#fff', 'stroke-width': 3, 'paint-order': 'stroke', class: 'vline-label' }, body).textContent = label;
          last = px + label.length * 5.5;
        });
        continue;
      }
      const pts = decimate(s.points);
      let d = '';
      pts.forEach(([x, y], i) => {
        const jump = i > 0 && s.gap !== undefined && Math.abs(y - pts[i - 1][1]) > s.gap;
        d += `${i === 0 || jump || s.line === false ? 'M' : 'L'}${X(x).toFixed(1)},${Y(y).toFixed(1)}`;
      });
      const attrs = { d, fill: 'none', stroke: s.color, 'stroke-width': s.width || 1.5, 'stroke-linejoin': 'round', 'data-series': s.name, 'data-points': pts.length };
      if (s.dash) attrs['stroke-dasharray'] = s.dash;
      if (pts.length !== s.points.length) attrs['data-points-total'] = s.points.length;
      el('path', attrs, body);
      if (s.dots) for (const [x, y] of pts) el('circle', { cx: X(x), cy: Y(y), r: s.dots === true ? 3 : s.dots, fill: s.color }, body);
    }
    for (const mk of markers) {
      el('line', { x1: X(mk.x), x2: X(mk.x), y1: m.t, y2: m.t + ph, stroke: mk.color || '#c00', 'stroke-width': 2, class: 'marker' }, body);
      el('text', { x: X(mk.x) + 4, y: m.t + ph - 8, fill: mk.color || '#c00', class: 'marker-label' }, body).textContent = mk.label;
    }
    this.cursorLine = el('line', { y1: m.t, y2: m.t + ph, stroke: '#111', 'stroke-dasharray': '3 3', class: 'cursor' }, body);
    this.placeCursor();
    for (const { s, x: lx, y: ly } of items) {
      if (s.rects || s.spans) el('rect', { x: lx, y: ly - 5, width: 14, height: 9, fill: s.color, 'fill-opacity': s.opacity ?? 0.25 }, this.svg);
      else {
        const sw = { x1: lx, x2: lx + 14, y1: ly, y2: ly, stroke: s.color, 'stroke-width': Math.max(2, s.width || 1.5) };
        if (s.dash) sw['stroke-dasharray'] = '4 2';
        if (s.line !== false) el('line', sw, this.svg);
        if (s.dots) el('circle', { cx: lx + 7, cy: ly, r: 3, fill: s.color }, this.svg);
      }
      el('text', { x: lx + 18, y: ly + 4, 'font-size': 10, class: 'legend' }, this.svg).textContent = s.legend;
    }
  }

  axisLabels(m, pw, ph, width, height) {
    const o = this.options;
    if (o.xLabel) el('text', { x: m.l + pw / 2, y: height - 5, 'text-anchor': 'middle', fill: '#333' }, this.svg).textContent = o.xLabel;
    if (o.yLabel) {
      el('text', { x: 11, y: m.t + ph / 2, 'text-anchor': 'middle', fill: '#333', transform: `rotate(-90 11 ${m.t + ph / 2})` }, this.svg).textContent = o.yLabel;
    }
  }

  // Values of every line series at the point nearest the pointer's x.
  hover(e) {
    const s = this.scale;
    if (!s) return;
    const box = this.svg.getBoundingClientRect();
    const px = ((e.clientX - box.left) / box.width) * (s.m.l + s.pw + s.m.r);
    const x = s.x0 + ((px - s.m.l) / s.pw) * (s.x1 - s.x0);
    const lines = (this.data.series || []).filter((q) => q.points && q.points.length > 2 && q.legend);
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

// Several plots of one kind side by side (one per joint), in a grid the style sheet lays out.
export function smallMultiples(container, count, options) {
  container.classList.add('multiples');
  return Array.from({ length: count }, (_, i) => new Plot(container, options(i)));
}

// The plots' SVG elements under `root`, stacked into one standalone SVG document.
export function plotsAsSvg(root) {
  const svgs = [...root.querySelectorAll('svg')].filter((s) => s.getAttribute('width'));
  const width = Math.max(...svgs.map((s) => +s.getAttribute('width')), 1);
  let y = 0;
  const parts = svgs.map((s) => {
    const c = s.cloneNode(true);
    c.setAttribute('x', 0);
    c.setAttribute('y', y);
    y += +s.getAttribute('height') + 8;
    return new XMLSerializer().serializeToString(c);
  });
  return `<?xml version="1.0" encoding="UTF-8"?>\n<svg xmlns="${SVG}" width="${width}" height="${y}" viewBox="0 0 ${width} ${y}">${parts.join('')}</svg>\n`;
}
