// Full-spectrum cascade of a run-up (issue 16) as a heat map: speed up the page, frequency across it, forward
// whirl right of zero and backward whirl left of it, amplitude in dB below the plot's largest (60 dB shown).
// The data are the daemon's: GET /api/v1/runs/{id}/cascade?plane=... (a row per tracking block, amplitudes
// at k df_hz for k = -bins .. bins). The 1x and 2x lines (f = +-rpm/60, +-2 rpm/60) and the run's resonances
// (its API 684 peaks) are drawn over it. Each row is its own strip of rectangles at its own bin spacing.

import { api } from './api.js';
import { makePlot } from './plots.js';

const $ = (id) => document.getElementById(id);
const DB_RANGE = 60;

// A perceptual-ish ramp from dark blue (-60 dB) through green to yellow (0 dB).
function colour(t) {
  const stops = [[13, 8, 135], [84, 2, 163], [139, 10, 165], [185, 50, 137], [219, 92, 104], [244, 136, 73], [254, 188, 43], [240, 249, 33]];
  const x = Math.min(1, Math.max(0, t)) * (stops.length - 1);
  const i = Math.min(stops.length - 2, Math.floor(x)), f = x - i;
  const c = stops[i].map((v, k) => Math.round(v + f * (stops[i + 1][k] - v)));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

/** For each row, the frequency [Hz] of its largest amplitude: what the heat map's brightest cell is. */
export function peakFrequencies(rows, plane) {
  return rows.map((r) => {
    const a = r.amplitude_m[plane];
    let best = 0;
    for (let i = 1; i < a.length; i += 1) if (a[i] > a[best]) best = i;
    return (best - r.bins) * r.df_hz;
  });
}

function drawCells(u, rows, plane, top) {
  const ctx = u.ctx;
  for (let j = 0; j < rows.length; j += 1) {
    const r = rows[j];
    const s0 = j ? 0.5 * (rows[j - 1].speed_rpm + r.speed_rpm) : r.speed_rpm;
    const s1 = j < rows.length - 1 ? 0.5 * (rows[j + 1].speed_rpm + r.speed_rpm) : r.speed_rpm + 1;
    const y0 = u.valToPos(s0, 'y', true), y1 = u.valToPos(s1, 'y', true);
    const a = r.amplitude_m[plane];
    for (let k = 0; k < a.length; k += 1) {
      const f = (k - r.bins) * r.df_hz;
      const x0 = u.valToPos(f - 0.5 * r.df_hz, 'x', true), x1 = u.valToPos(f + 0.5 * r.df_hz, 'x', true);
      const db = a[k] > 0 ? 20 * Math.log10(a[k] / top) : -Infinity;
      ctx.fillStyle = colour(1 + db / DB_RANGE);
      ctx.fillRect(x0, y1, x1 - x0 + 0.5, y0 - y1 + 0.5);
    }
  }
}

function drawLines(u, rows, resonances) {
  const ctx = u.ctx;
  const px = devicePixelRatio;
  const sMin = rows[0].speed_rpm, sMax = rows[rows.length - 1].speed_rpm;
  ctx.save();
  ctx.lineWidth = 1.5 * px;
  ctx.font = `${Math.round(10 * px)}px system-ui`;
  for (const [order, sign, dash] of [[1, 1, []], [2, 1, [6, 4]], [1, -1, [2, 3]]]) {
    ctx.strokeStyle = 'rgba(255,255,255,0.85)';
    ctx.setLineDash(dash.map((d) => d * px));
    ctx.beginPath();
    ctx.moveTo(u.valToPos((sign * order * sMin) / 60, 'x', true), u.valToPos(sMin, 'y', true));
    ctx.lineTo(u.valToPos((sign * order * sMax) / 60, 'x', true), u.valToPos(sMax, 'y', true));
    ctx.stroke();
    ctx.fillStyle = '#ffffff';
    ctx.fillText(`${sign < 0 ? '-' : ''}${order}x`, u.valToPos((sign * order * sMax) / 60, 'x', true) + 3 * px, u.valToPos(sMax, 'y', true) + 12 * px);
  }
  ctx.setLineDash([4 * px, 3 * px]);
  ctx.strokeStyle = '#ffffff';
  for (const rpm of resonances) {
    const y = u.valToPos(rpm, 'y', true);
    ctx.beginPath();
    ctx.moveTo(u.bbox.left, y);
    ctx.lineTo(u.bbox.left + u.bbox.width, y);
    ctx.stroke();
    ctx.fillText(`critical ${Math.round(rpm)} rpm`, u.bbox.left + 4 * px, y - 3 * px);
  }
  ctx.restore();
}

export class CascadeView {
  constructor() {
    this.data = null;
    this.result = null;
    this.plot = null;
    this.drawMs = null;
    $('cascade-plane').addEventListener('change', () => this.draw());
  }

  /** Loads and draws the cascade of a finished run-up (result: its stored result, for the resonances). */
  async load(id, result) {
    this.result = result;
    try {
      const { data } = await api(`/api/v1/runs/${encodeURIComponent(id)}/cascade`, { quiet: true });
      this.data = data;
    } catch {
      this.data = null;
    }
    this.draw();
  }

  draw() {
    const d = this.data;
    const box = $('cascade-plot');
    if (!d || !Array.isArray(d.rows) || !d.rows.length) {
      box.dataset.rows = '0';
      return;
    }
    const t0 = performance.now();
    const plane = $('cascade-plane').value;
    const rows = d.rows;
    let top = 0, fMax = 0;
    for (const r of rows) {
      for (const v of r.amplitude_m[plane]) top = Math.max(top, v);
      fMax = Math.max(fMax, r.bins * r.df_hz);
    }
    const peaks = ((this.result && this.result.peaks) || []).filter((p) => p.plane === plane).map((p) => p.speed_rpm);
    const speeds = rows.map((r) => r.speed_rpm);
    this.plot = makePlot(box, {
      legend: { show: false },
      scales: { x: { time: false, range: [-fMax, fMax] }, y: { range: [speeds[0], speeds[speeds.length - 1]] } },
      axes: [{ label: 'frequency (Hz): backward whirl < 0 < forward whirl', size: 30, labelSize: 16 },
        { label: 'speed (rpm)', size: 56, labelSize: 16 }],
      series: [{ label: 'Hz' }, { label: 'rpm', show: false }],
      hooks: { drawClear: [(u) => drawCells(u, rows, plane, top)], draw: [(u) => drawLines(u, rows, peaks)] },
    }, [speeds.map((s) => s / 60), speeds]);
    this.drawMs = performance.now() - t0;
    box.dataset.rows = String(rows.length);
    box.dataset.drawMs = this.drawMs.toFixed(1);
    $('cascade-note').textContent = `${rows.length} spectra, ${rows[0].df_hz.toFixed(1)} Hz bins, 0 dB = ${(top * 1e6).toFixed(2)} µm; drawn in ${this.drawMs.toFixed(0)} ms`;
  }
}
