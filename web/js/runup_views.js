// A run-up's 1x response as a rotordynamics lab reads it: a Bode plot (1x amplitude in µm on a log axis over
// the 1x phase in degrees, per plane, against speed) and a polar plot per plane (the 1x x-phasor in the
// complex plane, speed marked every 1,000 rpm, the run's resonances labelled), for the selected run-up with
// a baseline run overlaid dashed. The data are the run's rows: GET /api/v1/runs/{id}/points for a stored
// run, the WebSocket run_point rows of a live one (both carry per plane amp_um, phase_deg, x1x_um [re, im]).

import { listAll } from './api.js';
import { makePlot, PLANES, uPlot, logSafe, logAxisValues, logRange } from './plots.js';
import { drawPolar } from './polar.js';

const $ = (id) => document.getElementById(id);
const num = (v) => (typeof v === 'number' && Number.isFinite(v) ? v : null);

/** Phase in degrees without jumps of more than 180 degrees between neighbours (nulls are kept). */
export function unwrapDeg(arr) {
  const out = [];
  let prev = null, offset = 0;
  for (const v of arr) {
    if (v === null) { out.push(null); continue; }
    if (prev !== null) {
      const d = v + offset - prev;
      offset -= 360 * Math.round(d / 360);
    }
    prev = v + offset;
    out.push(prev);
  }
  return out;
}

/** Run-up rows to per-plane arrays against speed; rows that do not go up in speed are skipped. */
export function rowsToCurves(rows) {
  const rpm = [];
  const planes = Object.fromEntries(PLANES.map((p) => [p.key, { amp: [], phase: [], re: [], im: [] }]));
  let last = -Infinity;
  for (const row of rows) {
    if (!row || !Number.isFinite(row.speed_rpm) || row.speed_rpm <= last) continue;
    last = row.speed_rpm;
    rpm.push(row.speed_rpm);
    for (const p of PLANES) {
      const v = (row.planes && row.planes[p.key]) || {};
      const c = planes[p.key];
      const x = Array.isArray(v.x1x_um) ? v.x1x_um : [];
      c.amp.push(num(v.amp_um));
      c.phase.push(num(v.phase_deg));
      c.re.push(num(x[0]));
      c.im.push(num(x[1]));
    }
  }
  for (const p of PLANES) planes[p.key].phase = unwrapDeg(planes[p.key].phase);
  return { rpm, planes };
}

/** One plane's phasor curve with the points that have both parts. */
function polarCurve(curves, key) {
  const c = curves.planes[key];
  const out = { rpm: [], re: [], im: [] };
  for (let i = 0; i < curves.rpm.length; i++) {
    if (c.re[i] === null || c.im[i] === null) continue;
    out.rpm.push(curves.rpm[i]); out.re.push(c.re[i]); out.im.push(c.im[i]);
  }
  return out;
}

/** Resonance speeds of a run-up result for one plane (result.peaks), else the run's list. */
export function resonancesOf(result, key) {
  if (!result) return [];
  const peaks = (result.peaks || []).filter((p) => p.plane === key && Number.isFinite(p.speed_rpm)).map((p) => p.speed_rpm);
  const all = (result.resonances_rpm || []).filter(Number.isFinite);
  return (peaks.length ? peaks : all).slice().sort((a, b) => a - b);
}

const pointsCache = new Map();
/** The rows of a finished run (cached: they do not change). */
export async function runRows(id) {
  id = String(id);
  if (!pointsCache.has(id)) {
    const p = listAll(`/api/v1/runs/${encodeURIComponent(id)}/points`, { max: 200000, limit: 500 }).then((items) => items.map((it) => it.row));
    pointsCache.set(id, p);
    p.catch(() => pointsCache.delete(id));
  }
  return pointsCache.get(id);
}

function bodeSeries(unit) {
  const run = PLANES.map((p) => ({ label: p.short, stroke: p.color, width: 1.5, spanGaps: true, points: { show: false },
    value: (u, v) => (v == null ? '-' : `${+v.toPrecision(3)} ${unit}`) }));
  const base = PLANES.map((p) => ({ label: `${p.short} (baseline)`, stroke: p.color, width: 1, dash: [5, 4], alpha: 0.55,
    spanGaps: true, points: { show: false }, value: (u, v) => (v == null ? '-' : `${+v.toPrecision(3)} ${unit}`) }));
  return [{ label: 'rpm' }, ...run, ...base];
}

/** Whole multiples of 90 degrees around the phase data. */
function phaseRange(u, lo, hi) {
  if (!Number.isFinite(lo) || !Number.isFinite(hi)) return [-180, 180];
  const a = Math.floor(lo / 90) * 90, b = Math.ceil(hi / 90) * 90;
  return a === b ? [a - 90, b + 90] : [a, b];
}

export class RunupViews {
  constructor() {
    this.run = null;       // {id, rows, result, live}
    this.baseline = null;  // {id, rows, result}
    this.rafPending = false;
    this.info = { polar: {} };
    this.makePlots();
    this.polars = Object.fromEntries(PLANES.map((p) => [p.key, document.querySelector(`#runup-polar canvas[data-plane="${p.key}"]`)]));
    const ro = new ResizeObserver(() => this.drawPolars());
    for (const c of Object.values(this.polars)) ro.observe(c);
  }

  makePlots() {
    const sync = { key: 'runup-bode', setSeries: true };
    this.amp = makePlot($('bode-amp'), {
      legend: { show: true },
      cursor: { sync, drag: { x: true, y: false } },
      scales: { x: { time: false }, y: { distr: 3, log: 10, range: logRange } },
      axes: [{ size: 24 }, { label: '1× amplitude (µm)', size: 50, labelSize: 16, values: logAxisValues }],
      series: bodeSeries('µm'),
    }, [[], [], [], [], [], [], []]);
    this.phase = makePlot($('bode-phase'), {
      legend: { show: false },
      cursor: { sync, drag: { x: true, y: false } },
      scales: { x: { time: false }, y: { range: phaseRange } },
      axes: [{ label: 'speed (rpm)', size: 30, labelSize: 16 }, { label: '1× phase (°)', size: 50, labelSize: 16, space: 24, incrs: [15, 30, 45, 90, 180, 360, 720] }],
      series: bodeSeries('°'),
    }, [[], [], [], [], [], [], []]);
  }

  /** The run-up to show: {id, rows, result, live}. */
  setRun(run) { this.run = run; this.draw(); }
  setBaseline(base) { this.baseline = base; this.draw(); }

  /** A live row arrived (the rows array is the run's own): redrawn once per animation frame. */
  rowAdded() {
    if (this.rafPending) return;
    this.rafPending = true;
    requestAnimationFrame(() => { this.rafPending = false; this.draw(); });
  }

  /** The baseline curves, unless the baseline is the run itself. */
  baseCurves() {
    const b = this.baseline;
    if (!b || !this.run || String(b.id) === String(this.run.id)) return null;
    return rowsToCurves(b.rows || []);
  }

  draw() {
    const cur = rowsToCurves((this.run && this.run.rows) || []);
    const base = this.baseCurves();
    this.drawBode(cur, base);
    this.drawPolars(cur, base);
    const t = $('runup-views-title');
    t.textContent = this.run ? `run #${this.run.id}${this.run.live ? ' (live)' : ''}${base ? `, baseline #${this.baseline.id} dashed` : ''}` : '';
  }

  drawBode(cur, base) {
    const table = (c, q, f) => [c.rpm, ...PLANES.map((p) => f(c.planes[p.key][q]))];
    const join = (q, f) => {
      const a = table(cur, q, f);
      if (!base) return [...a, ...PLANES.map(() => a[0].map(() => null))];
      return uPlot.join([a, table(base, q, f)]);
    };
    this.amp.setData(join('amp', logSafe));
    this.phase.setData(join('phase', (v) => v));
    for (let i = 4; i <= 6; i++) {
      this.amp.setSeries(i, { show: !!base });
      this.phase.setSeries(i, { show: !!base });
    }
    $('bode-amp').dataset.points = String(cur.rpm.length);
    $('bode-amp').dataset.baselinePoints = String(base ? base.rpm.length : 0);
  }

  drawPolars(cur = null, base) {
    if (!cur) {
      cur = rowsToCurves((this.run && this.run.rows) || []);
      base = this.baseCurves();
    }
    for (const p of PLANES) {
      const canvas = this.polars[p.key];
      if (!canvas || !canvas.clientWidth) continue;  // hidden tab: drawn when shown (resize)
      this.info.polar[p.key] = drawPolar(canvas, {
        curve: polarCurve(cur, p.key), baseline: base ? polarCurve(base, p.key) : null, color: p.color,
        resonances: this.run && !this.run.live ? resonancesOf(this.run.result, p.key) : [],
      });
    }
  }

  /** What the views show, for the tests and the devtools console. */
  stats() {
    const d = this.amp.data, ph = this.phase.data;
    const finite = (s) => (s || []).filter((v) => typeof v === 'number' && Number.isFinite(v)).length;
    return {
      run: this.run ? String(this.run.id) : null,
      baseline: this.baselineShown() ? String(this.baseline.id) : null,
      amp: this.amp.series.slice(1).map((s, i) => ({ label: s.label, show: s.show, finite: finite(d[i + 1]) })),
      phase: this.phase.series.slice(1).map((s, i) => ({ label: s.label, show: s.show, finite: finite(ph[i + 1]) })),
      ampLog: this.amp.scales.y.distr === 3,
      polar: this.info.polar,
    };
  }

  baselineShown() { return !!(this.baseline && this.run && String(this.baseline.id) !== String(this.run.id)); }
}
