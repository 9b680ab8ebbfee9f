// Polar plot of a run-up's 1x phasor (one plane, µm, real part right, imaginary part up) on a small canvas:
// equal scales on both axes, rings at round amplitudes, the curve in speed order, a dot and a label every
// 1,000 rpm along it, and the run's resonances marked and labelled. A baseline run is drawn dashed under it.
// Canvas rather than uPlot: uPlot scales x and y independently, and a polar plot must keep circles round.

const MARK_EVERY_RPM = 1000;
const FONT = '10px system-ui, sans-serif';

/** A round step for `max / n` (1, 2 or 5 times a power of ten). */
export function niceStep(max, n = 4) {
  const raw = max / n;
  if (!(raw > 0) || !Number.isFinite(raw)) return 1;
  const p = Math.pow(10, Math.floor(Math.log10(raw)));
  const m = raw / p;
  return (m < 1.5 ? 1 : m < 3.5 ? 2 : m < 7.5 ? 5 : 10) * p;
}

/** The phasor at `rpm` by linear interpolation between the curve's neighbouring points (null outside it). */
export function phasorAt(curve, rpm) {
  const { rpm: s, re, im } = curve;
  for (let i = 1; i < s.length; i++) {
    if (s[i - 1] <= rpm && rpm <= s[i]) {
      const f = s[i] === s[i - 1] ? 0 : (rpm - s[i - 1]) / (s[i] - s[i - 1]);
      return [re[i - 1] + f * (re[i] - re[i - 1]), im[i - 1] + f * (im[i] - im[i - 1])];
    }
  }
  return null;
}

/** Labels that keep out of each other's way: a label goes to the first free slot above or below its spot. */
class Labels {
  constructor(ctx) { this.ctx = ctx; this.boxes = []; }
  free(b) { return this.boxes.every((o) => b.x1 < o.x0 || b.x0 > o.x1 || b.y1 < o.y0 || b.y0 > o.y1); }
  /** Draws `text` left of (right = true) or right of (x, y) at the first free slot; false when none within `tries`. */
  place(text, x, y, { right = false, tries = 1 } = {}) {
    const w = this.ctx.measureText(text).width, h = 11;
    for (let k = 0; k < tries; k++) {
      const dy = (k % 2 ? -1 : 1) * Math.ceil(k / 2) * h;
      const x0 = right ? x - w : x, b = { x0, x1: x0 + w, y0: y + dy - h / 2, y1: y + dy + h / 2 };
      if (!this.free(b)) continue;
      this.boxes.push(b);
      this.ctx.textAlign = 'left';
      this.ctx.textBaseline = 'middle';
      this.ctx.fillText(text, x0, y + dy);
      return true;
    }
    return false;
  }
}

function extent(curves) {
  let r = 0;
  for (const c of curves) for (let i = 0; i < c.re.length; i++) r = Math.max(r, Math.hypot(c.re[i], c.im[i]));
  return r > 0 ? r : 1;
}

function sizeCanvas(canvas) {
  const dpr = window.devicePixelRatio || 1;
  const w = Math.max(120, Math.floor(canvas.clientWidth || 300));
  const h = Math.max(120, Math.floor(canvas.clientHeight || w));
  if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
    canvas.width = Math.round(w * dpr);
    canvas.height = Math.round(h * dpr);
  }
  const ctx = canvas.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  return { ctx, w, h };
}

function drawGrid(ctx, g) {
  const { cx, cy, k, rmax, step } = g;
  ctx.strokeStyle = '#d9dde3';
  ctx.fillStyle = '#687280';
  ctx.lineWidth = 1;
  ctx.font = FONT;
  ctx.textAlign = 'left';
  ctx.textBaseline = 'bottom';
  for (let r = step; r <= rmax + 1e-9; r += step) {
    ctx.beginPath();
    ctx.arc(cx, cy, r * k, 0, 2 * Math.PI);
    ctx.stroke();
    ctx.fillText(`${+r.toPrecision(3)}`, cx + r * k * Math.SQRT1_2 + 2, cy - r * k * Math.SQRT1_2);
  }
  ctx.strokeStyle = '#8b949e';
  ctx.beginPath();
  ctx.moveTo(cx - rmax * k, cy); ctx.lineTo(cx + rmax * k, cy);
  ctx.moveTo(cx, cy - rmax * k); ctx.lineTo(cx, cy + rmax * k);
  ctx.stroke();
  ctx.textAlign = 'right';
  ctx.textBaseline = 'top';
  ctx.fillText('Re µm', cx + rmax * k, cy + 2);
  ctx.textAlign = 'left';
  ctx.fillText('Im', cx + 3, cy - rmax * k);
}

function drawCurve(ctx, g, c, color, dashed) {
  const P = (re, im) => [g.cx + re * g.k, g.cy - im * g.k];
  ctx.strokeStyle = color;
  ctx.lineWidth = dashed ? 1 : 1.5;
  ctx.globalAlpha = dashed ? 0.55 : 1;
  ctx.setLineDash(dashed ? [5, 4] : []);
  ctx.beginPath();
  for (let i = 0; i < c.re.length; i++) {
    const [x, y] = P(c.re[i], c.im[i]);
    if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
  }
  ctx.stroke();
  ctx.setLineDash([]);
  ctx.globalAlpha = 1;
}

/** Dots every 1,000 rpm along the curve, labelled in thousands of rpm; returns how many were drawn. */
function drawSpeedMarks(ctx, g, c, color, labels) {
  if (!c.rpm.length) return 0;
  let n = 0;
  ctx.font = FONT;
  const top = c.rpm[c.rpm.length - 1];
  for (let s = MARK_EVERY_RPM; s <= top; s += MARK_EVERY_RPM) {
    const p = phasorAt(c, s);
    if (!p) continue;
    const x = g.cx + p[0] * g.k, y = g.cy - p[1] * g.k;
    ctx.fillStyle = color;
    ctx.beginPath();
    ctx.arc(x, y, 2.5, 0, 2 * Math.PI);
    ctx.fill();
    labels.place(`${s / 1000}k`, x + 4, y - 6);  // a speed label that would cover another is left out
    n++;
  }
  return n;
}

/** A ring and "1st 2,850 rpm" at each resonance; returns the labels drawn. */
function drawResonances(ctx, g, c, rpms, placer) {
  const labels = [];
  const ord = ['1st', '2nd', '3rd'];
  ctx.font = `bold ${FONT}`;
  ctx.textBaseline = 'middle';
  rpms.forEach((rpm, i) => {
    const p = phasorAt(c, rpm);
    if (!p) return;
    const x = g.cx + p[0] * g.k, y = g.cy - p[1] * g.k;
    ctx.strokeStyle = '#1d232b';
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    ctx.arc(x, y, 5, 0, 2 * Math.PI);
    ctx.stroke();
    const text = `${ord[i] || `${i + 1}th`} ${Math.round(rpm).toLocaleString('en-US')} rpm`;
    const right = x < g.cx;
    ctx.fillStyle = '#1d232b';
    placer.place(text, x + (right ? -8 : 8), y + 8, { right, tries: 12 });
    labels.push(text);
  });
  return labels;
}

/**
 * Draws `curve` ({rpm:[], re:[], im:[]}, µm) and optionally `baseline` on `canvas`; `resonances` are the
 * run's resonance speeds for this plane. Returns what was drawn (also left on canvas.dataset for tests).
 */
export function drawPolar(canvas, { curve, baseline = null, color = '#1f6feb', resonances = [] }) {
  const { ctx, w, h } = sizeCanvas(canvas);
  ctx.clearRect(0, 0, w, h);
  const curves = [curve, baseline].filter((c) => c && c.re.length);
  const rmax0 = extent(curves);
  const step = niceStep(rmax0);
  const rmax = Math.ceil(rmax0 / step) * step;
  const g = { cx: w / 2, cy: h / 2, k: (Math.min(w, h) / 2 - 14) / rmax, rmax, step };
  drawGrid(ctx, g);
  if (baseline && baseline.re.length) drawCurve(ctx, g, baseline, color, true);
  let marks = 0, labels = [];
  if (curve && curve.re.length) {
    drawCurve(ctx, g, curve, color, false);
    // resonance labels first: they have the say where labels collide
    const placer = new Labels(ctx);
    labels = drawResonances(ctx, g, curve, resonances, placer);
    marks = drawSpeedMarks(ctx, g, curve, color, placer);
  }
  const info = { points: curve ? curve.re.length : 0, baseline_points: baseline ? baseline.re.length : 0, marks, resonances: labels,
    rmax_um: rmax, px_per_um: g.k };
  Object.assign(canvas.dataset, { points: String(info.points), baselinePoints: String(info.baseline_points), marks: String(marks),
    resonances: labels.join('; ') });
  return info;
}
