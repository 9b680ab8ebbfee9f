// uPlot helpers: plots that follow their container's size (tabs hide containers, tablets are narrower),
// log-axis data hygiene, and the colours every panel uses for the three planes.

import uPlot from '../vendor/uplot/uPlot.esm.js';

export { uPlot };

export const PLANES = [
  { key: 'amb1', label: 'AMB 1 (mass 1)', short: 'AMB 1', color: '#1f6feb' },
  { key: 'disk', label: 'Disk (mass 2)', short: 'Disk', color: '#cf222e' },
  { key: 'amb2', label: 'AMB 2 (mass 3)', short: 'AMB 2', color: '#1a7f37' },
];

/** The loop's channels in its order [A x, A y, B x, B y], as the lab names them. */
export const CHANNELS = ['AMB 1 x', 'AMB 1 y', 'AMB 2 x', 'AMB 2 y'];

/**
 * A channel index (0, 1, ...) as the lab names it; a name the daemon already gave is kept. Of `n` = 4 (the
 * loop): "AMB 1 x", "AMB 1 y", "AMB 2 x", "AMB 2 y". Of `n` = 2 (a design's one-plane model, sensors
 * [AMB 1, AMB 2] of a plane, x and y alike): "AMB 1", "AMB 2".
 */
export function channelName(c, n = 4) {
  const i = typeof c === 'number' ? c : (typeof c === 'string' && /^\d+$/.test(c) ? Number(c) : NaN);
  if (!Number.isInteger(i) || i < 0) return c === undefined || c === null ? '-' : String(c);
  if (n === 2) return `AMB ${i + 1}`;
  return CHANNELS[i] || `AMB ${Math.floor(i / 2) + 1} ${i % 2 ? 'y' : 'x'}`;
}

const observed = new Map();  // container -> uPlot
const ro = new ResizeObserver((entries) => {
  for (const e of entries) {
    const u = observed.get(e.target);
    if (!u) continue;
    const { width, height: h } = sizeOf(e.target);
    const height = Math.max(60, h - (u.__legendPx || 0));
    if (width > 0 && h > 0 && (Math.abs(u.width - width) > 1 || Math.abs(u.height - height) > 1)) {
      u.setSize({ width, height });
    }
  }
});

function sizeOf(container) {
  const r = container.getBoundingClientRect();
  return { width: Math.floor(r.width), height: Math.floor(r.height) };
}

/**
 * A uPlot in `container` sized to it. opts is uPlot's options without width/height. The container's CSS
 * decides the size; until it is laid out (hidden tab), a 300x200 placeholder size is used.
 */
export function makePlot(container, opts, data) {
  const prev = observed.get(container);
  if (prev) { prev.destroy(); observed.delete(container); }
  container.replaceChildren();
  let { width, height } = sizeOf(container);
  if (!(width > 0)) width = 300;
  if (!(height > 0)) height = 200;
  // the legend sits inside the container: leave it room
  const legendPx = opts.legend && opts.legend.show === false ? 0 : 28;
  const u = new uPlot({ ...opts, width, height: Math.max(60, height - legendPx) }, data, container);
  u.__legendPx = legendPx;
  observed.set(container, u);
  ro.observe(container);
  container.append(exportBar(container, u));
  return u;
}

/** The plot's data as CSV: one column per series (the x series first), labels as the header. */
export function plotCsv(u) {
  const cell = (v) => (v === null || v === undefined || (typeof v === 'number' && !Number.isFinite(v)) ? '' : String(v));
  const head = u.series.map((s, i) => `"${String((s && s.label) || (i === 0 ? 'x' : `series ${i}`)).replace(/"/g, '""')}"`);
  const rows = [head.join(',')];
  const n = (u.data[0] || []).length;
  for (let k = 0; k < n; k += 1) rows.push(u.data.map((col) => cell(col ? col[k] : null)).join(','));
  return `${rows.join('\n')}\n`;
}

function download(name, href) {
  const a = document.createElement('a');
  a.href = href;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
}

// PNG (the canvas as drawn, hooks included) and CSV (the data) buttons beside every plot.
function exportBar(container, u) {
  const bar = document.createElement('div');
  bar.className = 'plot-export';
  const name = container.id || 'plot';
  for (const [label, act] of [
    ['PNG', () => download(`${name}.png`, u.ctx.canvas.toDataURL('image/png'))],
    ['CSV', () => {
      const url = URL.createObjectURL(new Blob([plotCsv(u)], { type: 'text/csv' }));
      download(`${name}.csv`, url);
      setTimeout(() => URL.revokeObjectURL(url), 10000);
    }],
  ]) {
    const b = document.createElement('button');
    b.type = 'button';
    b.textContent = label;
    b.title = `${label === 'PNG' ? 'the plot as a PNG image' : 'the plotted data as CSV'} (${name})`;
    b.dataset.export = label.toLowerCase();
    b.addEventListener('click', act);
    bar.append(b);
  }
  return bar;
}

export function destroyPlot(container) {
  const u = observed.get(container);
  if (u) { u.destroy(); observed.delete(container); ro.unobserve(container); }
  container.replaceChildren();
}

/** Values a log axis can show: non-positive and non-finite become null (a gap). */
export function logSafe(arr) {
  return Array.from(arr, (v) => (typeof v === 'number' && Number.isFinite(v) && v > 0 ? v : null));
}

export function logAxisValues(u, splits) {
  return splits.map((v) => {
    if (v == null) return '';
    const e = Math.log10(v);
    if (Math.abs(e - Math.round(e)) > 1e-6) return '';
    return v >= 1e4 || v < 1e-2 ? `1e${Math.round(e)}` : String(v);
  });
}

/** Range of a log scale that covers the data with a margin of a decade fraction. */
export function logRange(u, min, max) {
  if (min == null || max == null || !(min > 0) || !(max > 0)) return [0.1, 1000];
  const lo = Math.pow(10, Math.floor(Math.log10(min)));
  const hi = Math.pow(10, Math.ceil(Math.log10(max)));
  return lo === hi ? [lo / 10, hi * 10] : [lo, hi];
}

/**
 * uPlot path builder for x-y (mode 2) series drawn as one polyline in data order. uPlot's linear builder
 * decimates per pixel column once there are 4x more points than pixels, which assumes ascending x: an orbit
 * (x goes back and forth) would collapse to a sliver on a narrow plot.
 */
export function xyPolyline(u, seriesIdx) {
  const d = u.data[seriesIdx];
  const xs = d[0], ys = d[1];
  const s = u.series[seriesIdx];
  const xk = s.facets[0].scale, yk = s.facets[1].scale;
  const stroke = new Path2D();
  let pen = false;
  for (let i = 0; i < xs.length; i++) {
    const xv = xs[i], yv = ys[i];
    if (xv == null || yv == null) { pen = false; continue; }
    const x = u.valToPos(xv, xk, true), y = u.valToPos(yv, yk, true);
    if (pen) stroke.lineTo(x, y); else { stroke.moveTo(x, y); pen = true; }
  }
  return { stroke, fill: null, clip: null, band: null, gaps: null, flags: 0 };
}
