// cpdip report page: builds every section from the JSON that `cpdip report`
// inlined (#cpdip-data), drawing the charts with uPlot on load. Nothing is
// fetched: the page's Content-Security-Policy forbids it.
//
// window.cpdipReport exposes what the browser tests read back:
//   figures[id] = {kind, chart, sources: [{csv, column, scale, t, y}]}
//     (t, y: the arrays the chart was given, before any unit scaling of y
//     by `scale`), sections: [id], ready (all drawn), drawMs, errors.
(function () {
  'use strict';
  const data = JSON.parse(document.getElementById('cpdip-data').textContent);
  const R = (window.cpdipReport = { figures: {}, sections: [], ready: false, errors: [], data });
  const t0 = performance.now();

  const DISPLAY = {
    x: { scale: 1000, unit: 'mm', name: 'cart x' },
    th1: { scale: 180 / Math.PI, unit: 'deg', name: 'th1 (bottom link, from upright)' },
    th2: { scale: 180 / Math.PI, unit: 'deg', name: 'th2 (top link, relative)' },
    u: { scale: 1, unit: 'V', name: 'u (command)' },
  };
  const COLORS = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd', '#ff7f0e', '#8c564b', '#17becf'];
  const SVGNS = 'http://www.w3.org/2000/svg';

  // ---- small DOM helpers ----
  function el(tag, attrs, ...children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) {
      if (k === 'class') e.className = v;
      else if (k === 'text') e.textContent = v;
      else e.setAttribute(k, v);
    }
    for (const c of children) if (c != null) e.append(c);
    return e;
  }
  function svg(tag, attrs, text) {
    const e = document.createElementNS(SVGNS, tag);
    for (const [k, v] of Object.entries(attrs || {})) e.setAttribute(k, v);
    if (text != null) e.textContent = text;
    return e;
  }
  function num(v, digits = 4) {
    if (v === null || v === undefined) return '-';
    if (typeof v !== 'number') return String(v);
    if (v === 0) return '0';
    const a = Math.abs(v);
    return a >= 1e5 || a < 1e-3 ? v.toExponential(digits - 1) : String(+v.toPrecision(digits));
  }
  function table(headers, rows, cls) {
    const t = el('table', { class: cls || 'data' });
    t.append(el('thead', {}, el('tr', {}, ...headers.map((h) => el('th', { text: h })))));
    const b = el('tbody');
    for (const r of rows) b.append(el('tr', {}, ...r.map((c) => el('td', { text: c }))));
    t.append(b);
    return t;
  }
  const main = document.getElementById('report');
  const toc = el('ol', { class: 'toc' });
  function section(id, title, lead) {
    const s = el('section', { id, class: 'section' });
    s.append(el('h2', { text: title }));
    if (lead) s.append(el('p', { class: 'lead', text: lead }));
    main.append(s);
    toc.append(el('li', {}, el('a', { href: '#' + id, text: title })));
    R.sections.push(id);
    return s;
  }
  function figureBox(parent, id, caption) {
    const f = el('figure', { class: 'figure', id: 'fig-' + id, 'data-figure': id });
    const holder = el('div', { class: 'plot' });
    f.append(holder);
    if (caption) f.append(el('figcaption', { text: caption }));
    parent.append(f);
    return holder;
  }
  function width(holder, max) {
    const w = holder.parentElement.parentElement.clientWidth || 900;
    return Math.max(320, Math.min(max || 900, w - 24));
  }

  // ---- charts (uPlot) ----
  // y against t for several runs (each its own decimated time axis, joined)
  function timeChart(parent, id, opts) {
    const holder = figureBox(parent, id, opts.caption);
    const runs = opts.runs;
    const joined = uPlot.join(runs.map((r) => [r.t, r.y.map((v) => v * opts.scale)]));
    const series = [{ label: 't (s)' }];
    runs.forEach((r, i) =>
      series.push({ label: r.label, stroke: COLORS[i % COLORS.length], width: 1.5, spanGaps: true }),
    );
    const bands = [];
    if (opts.band) {
      const n = joined[0].length;
      joined.push(new Array(n).fill(opts.band[1] * opts.scale));
      joined.push(new Array(n).fill(opts.band[0] * opts.scale));
      const hi = series.length;
      const [upper, lower] = opts.bandLabels || ['band (max)', 'band (min)'];
      series.push({ label: upper, stroke: '#999', width: 1, dash: [4, 4] });
      series.push({ label: lower, stroke: '#999', width: 1, dash: [4, 4] });
      bands.push({ series: [hi, hi + 1], fill: 'rgba(120,120,120,0.15)' });
    }
    // events on the time axis (a tuned run's changes, its arms and trips):
    // a vertical line each, drawn over the plot
    const markers = opts.markers || [];
    const MARK = { applied: '#2e7d32', refused: '#f9a825', reverted: '#c62828', trip: '#c62828', arm: '#1565c0' };
    const drawMarkers = (u) => {
      const ctx = u.ctx;
      ctx.save();
      ctx.lineWidth = 1.5 * devicePixelRatio;
      for (const m of markers) {
        const x = u.valToPos(m.t, 'x', true);
        if (x < u.bbox.left || x > u.bbox.left + u.bbox.width) continue;
        ctx.strokeStyle = MARK[m.kind] || '#555';
        ctx.setLineDash(m.kind === 'refused' ? [3 * devicePixelRatio, 3 * devicePixelRatio] : []);
        ctx.beginPath();
        ctx.moveTo(x, u.bbox.top);
        ctx.lineTo(x, u.bbox.top + u.bbox.height);
        ctx.stroke();
      }
      ctx.restore();
    };
    const chart = new uPlot(
      {
        title: opts.title,
        width: width(holder),
        height: opts.height || 200,
        scales: { x: { time: false } },
        axes: [{ label: 't (s)' }, { label: opts.yLabel, size: 60 }],
        series,
        bands,
        cursor: { sync: { key: opts.sync || id } },
        legend: { live: false },
        hooks: markers.length ? { draw: [drawMarkers] } : {},
      },
      joined,
      holder,
    );
    R.figures[id] = {
      kind: 'time',
      chart,
      points: joined[0].length,
      sources: runs.map((r) => ({ csv: r.csv, column: r.column, scale: opts.scale, t: r.t, y: r.y })),
      markers,
    };
    if (markers.length) {
      holder.append(el('p', { class: 'note', text: `Marked: ${markers.map((m) => `${num(m.t, 4)} s ${m.text}`).join('; ')}.` }));
    }
    return chart;
  }

  // markers for uPlot's paths hook: a square or a disc of `size` CSS pixels at
  // every (x, y) of the series, in canvas pixels
  function markerPaths(size, square) {
    return (u, si) => {
      const [xs, ys] = u.data[si];
      const p = new Path2D();
      const r = (size * (window.devicePixelRatio || 1)) / 2;
      for (let i = 0; i < xs.length; i++) {
        const cx = u.valToPos(xs[i], 'x', true), cy = u.valToPos(ys[i], 'y', true);
        if (square) p.rect(cx - r, cy - r, 2 * r, 2 * r);
        else {
          p.moveTo(cx + r, cy);
          p.arc(cx, cy, r, 0, 2 * Math.PI);
        }
      }
      return { stroke: p, fill: p, clip: null, band: null, gaps: null, flags: 0 };
    };
  }

  // points or lines in the plane: uPlot's mode 2, each group its own x and y
  function xyChart(parent, id, opts) {
    const holder = figureBox(parent, id, opts.caption);
    const series = [{}];
    const d = [null];
    opts.groups.forEach((g, i) => {
      const color = g.color || COLORS[i % COLORS.length];
      const s = { label: g.label, stroke: color, fill: g.lines ? undefined : color, width: g.width || 1.5 };
      if (!g.lines) {
        s.paths = markerPaths(g.size || 8, !!g.square);
        s.points = { show: false };
      } else {
        s.points = { show: false };
        if (g.dash) s.dash = g.dash;
      }
      series.push(s);
      d.push([g.x, g.y]);
    });
    const scales = { x: { time: false } };
    if (opts.xRange) scales.x.range = opts.xRange;
    if (opts.yRange) scales.y = { range: opts.yRange };
    if (opts.xLog) scales.x.distr = 3;
    const chart = new uPlot(
      {
        mode: 2,
        title: opts.title,
        width: opts.width || width(holder, opts.maxWidth),
        height: opts.height || 320,
        scales,
        axes: [{ label: opts.xLabel }, { label: opts.yLabel, size: 60 }],
        series,
        legend: { live: false },
        cursor: { drag: { x: false, y: false } },
      },
      d,
      holder,
    );
    R.figures[id] = { kind: 'xy', chart, points: opts.groups.reduce((n, g) => n + g.x.length, 0), sources: [] };
    return chart;
  }

  // ---- the rig ----
  function rigSection() {
    const rig = data.reproduce.stages.rig;
    const s = section('rig', 'The rig and its assumptions', rig.name);
    const rows = Object.entries(rig.values).map(([k, v]) => {
      const f = data.rig_fields[k] || {};
      return [k, f.symbol || '', num(v, 6), f.unit || ''];
    });
    const wrap = el('div', { class: 'columns' });
    wrap.append(table(['key', 'symbol', 'value', 'unit'], rows));
    const a = el('div');
    a.append(el('h3', { text: 'Assumptions' }));
    a.append(el('p', { text: 'friction model: ' + rig.friction_model }));
    const ul = el('ul');
    for (const x of rig.assumptions.length ? rig.assumptions : ['(none stated in the rig file)'])
      ul.append(el('li', { text: x }));
    a.append(ul);
    wrap.append(a);
    s.append(wrap);
  }

  // ---- Fig. 2: the circuits, drawn ----
  function drawCircuit(c, title) {
    const E = Object.fromEntries(c.elements.map((e) => [e.name, e]));
    const W = 790, H = 370;
    const g = svg('svg', { viewBox: `0 0 ${W} ${H}`, class: 'circuit', role: 'img', 'aria-label': title });
    g.append(svg('text', { x: 10, y: 20, class: 'ctitle' }, title));
    const label = (e) => {
      if (!e) return '';
      const v = e.value === null ? '\u221e' : num(e.value, 4);
      return `${e.name} = ${v} ${e.value === null ? '' : e.unit}`;
    };
    const wire = (x1, y1, x2, y2) => g.append(svg('line', { x1, y1, x2, y2, class: 'wire' }));
    const tag = (e, x, y, anchor) => {
      const t = svg('text', { x, y, 'text-anchor': anchor || 'middle', class: e && e.active ? 'active' : 'elabel' }, label(e));
      g.append(t);
      if (e && e.active) g.append(svg('text', { x, y: y + 13, 'text-anchor': anchor || 'middle', class: 'active small' }, 'active (negative)'));
      if (e) t.append(svg('title', {}, `${e.expression}: ${e.meaning}`));
    };
    // a two-line label: the name, then the value and unit
    const tag2 = (e, x, y, anchor) => {
      if (!e) return;
      const cls = e.active ? 'active' : 'elabel';
      const t = svg('text', { x, y: y - 3, 'text-anchor': anchor, class: cls }, e.name);
      t.append(svg('title', {}, `${e.expression}: ${e.meaning}`));
      g.append(t);
      g.append(svg('text', { x, y: y + 11, 'text-anchor': anchor, class: cls + ' small' }, `${e.value === null ? '\u221e' : num(e.value, 4)} ${e.unit}`));
    };
    // element symbols along horizontal (h) or vertical (v) edges centred at (x, y)
    const inductor = (x, y, e) => {
      let d = `M${x - 30},${y}`;
      for (let k = 0; k < 4; k++) d += ` a7.5,7.5 0 0 1 15,0`;
      g.append(svg('path', { d, class: 'elem' + (e && e.active ? ' activeel' : '') }));
    };
    const resistorV = (x, y, e) => {
      let d = `M${x},${y - 24}`;
      for (let k = 0; k < 6; k++) d += ` l${k % 2 ? -8 : 8},8`;
      g.append(svg('path', { d: d + ` l0,0`, class: 'elem' + (e && e.active ? ' activeel' : '') }));
    };
    const capacitorH = (x, y, e) => {
      if (!e || e.value === null) {
        wire(x - 20, y, x + 20, y);
        return;
      }
      const cls = 'plate' + (e.active ? ' activeel' : '');
      g.append(svg('rect', { x: x - 6, y: y - 14, width: 12, height: 28, class: 'gap' }));
      g.append(svg('line', { x1: x - 5, y1: y - 14, x2: x - 5, y2: y + 14, class: cls }));
      g.append(svg('line', { x1: x + 5, y1: y - 14, x2: x + 5, y2: y + 14, class: cls }));
    };
    const source = (x, y) => {
      g.append(svg('circle', { cx: x, cy: y, r: 16, class: 'src' }));
      g.append(svg('text', { x, y: y - 3, 'text-anchor': 'middle', class: 'small' }, '+'));
      g.append(svg('text', { x, y: y + 11, 'text-anchor': 'middle', class: 'small' }, '\u2212'));
    };
    const top = 110, bot = 270, mid = (top + bot) / 2;
    const shared = c.shared_resistor;
    // mesh boxes: [left, right]
    const boxes = shared ? [[30, 250], [300, 520], [520, 740]] : [[30, 250], [280, 500], [530, 750]];
    boxes.forEach(([l, r], j) => {
      const cx = (l + r) / 2;
      // top edge: the inductor
      wire(l, top, cx - 30, top);
      inductor(cx, top, E['L' + (j + 1)]);
      wire(cx + 30, top, r, top);
      tag(E['L' + (j + 1)], cx, top - 14);
      // bottom edge: the capacitor
      wire(l, bot, cx - 6, bot);
      wire(cx + 6, bot, r, bot);
      capacitorH(cx, bot, E['C' + (j + 1)]);
      const ce = E['C' + (j + 1)];
      tag(ce, cx, bot + 30);
      if (ce && ce.value === null) g.append(svg('text', { x: cx, y: bot + 16, 'text-anchor': 'middle', class: 'small' }, 'no capacitor: a short'));
      // mesh current
      g.append(svg('text', { x: cx, y: mid + 50, 'text-anchor': 'middle', class: 'mesh' }, `i${j + 1} \u21bb`));
    });
    // left and right edges
    const vwire = (x) => wire(x, top, x, bot);
    // side: 1 a mesh's right-hand edge, -1 its left-hand edge
    const vres = (x, e, side) => {
      wire(x, top, x, mid - 24);
      resistorV(x, mid, e);
      wire(x, mid + 24, x, bot);
      // inside the mesh: to the left of a right-hand edge, right of a left-hand one
      tag2(e, x + (side > 0 ? -14 : 14), mid, side > 0 ? 'end' : 'start');
    };
    // mesh 1: the source on the left, R1 on the right
    wire(30, top, 30, mid - 16);
    source(30, mid);
    wire(30, mid + 16, 30, bot);
    g.append(svg('text', { x: 52, y: mid - 4, class: 'elabel' }, 'E = F'));
    g.append(svg('text', { x: 52, y: mid + 10, class: 'small' }, c.source_sign < 0 ? '(reversed: eq 23)' : '(1 V = 1 N)'));
    vres(250, E.R1, 1);
    if (shared) {
      // mesh 2: R2 alone on its left, R3 shared with mesh 3, R4 mesh 3 alone
      vres(300, E.R2, -1);
      vres(520, E.R3, 1);
      vres(740, E.R4, 1);
    } else {
      vwire(280);
      vres(500, E.R2, 1);
      vwire(530);
      vres(750, E.R3, 1);
    }
    // mutual inductances
    const cxs = boxes.map(([l, r]) => (l + r) / 2);
    const arc = (a, b, lift, name) => {
      const e = E[name];
      g.append(svg('path', { d: `M${cxs[a]},${top - 30} Q${(cxs[a] + cxs[b]) / 2},${top - 30 - lift} ${cxs[b]},${top - 30}`, class: 'mutual' }));
      const t = svg('text', { x: (cxs[a] + cxs[b]) / 2, y: top - 30 - lift / 2 - 4, 'text-anchor': 'middle', class: 'elabel' }, label(e));
      if (e) t.append(svg('title', {}, `${e.expression}: ${e.meaning}`));
      g.append(t);
    };
    arc(0, 1, 14, 'm12');
    arc(1, 2, 14, 'm23');
    arc(0, 2, 44, 'm13');
    return g;
  }

  function circuitSection() {
    const s = section('fig2', 'Fig. 2: the equivalent circuit (Table 2)',
      "Three meshes, one per body: currents are velocities, charges positions, coupled inductors the mass matrix, capacitors gravity's stiffness, resistors friction. First the paper's circuit with Table 2's values from this rig, then the exact circuit whose linear dynamics equal the mechanical linearisation upright (charges x, th1, th1 + th2). Active elements (negative capacitors: the unstable equilibrium) are red. Hover an element for its formula.");
    const wrap = el('div', { class: 'circuits' });
    for (const [key, title] of [['paper', "the paper's circuit (Table 2, eqs 22-23)"], ['exact', 'the exact circuit (upright)']]) {
      const f = el('figure', { class: 'figure circuitfig', id: 'fig-circuit-' + key, 'data-figure': 'circuit-' + key });
      f.append(drawCircuit(data.circuits[key], title));
      const w = data.circuits[key].warnings;
      // one line a warning (each is a sentence of its own)
      if (w.length) f.append(el('figcaption', {}, el('ul', { class: 'warnings' }, ...w.map((t) => el('li', { text: t })))));
      wrap.append(f);
      R.figures['circuit-' + key] = { kind: 'svg', points: data.circuits[key].elements.length, sources: [] };
    }
    s.append(wrap);
    const t2 = data.reproduce.stages.circuit.table2;
    s.append(el('h3', { text: 'Table 2 beside its printed values and the exact circuit' }));
    s.append(table(['element', 'from the rig (paper)', 'printed', 'exact circuit'],
      t2.map((r) => [r.element, num(r.paper, 6), String(r.printed), num(r.exact, 6)])));
  }

  // ---- pole maps ----
  function poleGroups(map, size) {
    return Object.entries(map).map(([label, ev]) => ({ label, x: ev.map((p) => p.re), y: ev.map((p) => p.im), size }));
  }
  function polesSection() {
    const s = section('poles', 'Pole maps', 'Open-loop eigenvalues of the linearisation at the four equilibria, and closed-loop eigenvalues of A - BK for each gain of the LQR stage on each model (1/s).');
    const lin = data.reproduce.stages.linearization;
    xyChart(s, 'poles-open', { title: 'open loop at the four equilibria', xLabel: 'Re (1/s)', yLabel: 'Im (1/s)', groups: poleGroups(lin.poles, 9) });
    const cl = data.reproduce.stages.controller.closed_loops;
    for (const [model, title] of [['el', 'closed loop on the mechanical model (= the exact circuit)'], ['paper_circuit', "closed loop on the paper's circuit (eqs 22-23)"]]) {
      const m = {};
      for (const [k, v] of Object.entries(cl)) m[k] = v[model];
      xyChart(s, 'poles-closed-' + model, { title, xLabel: 'Re (1/s)', yLabel: 'Im (1/s)', groups: poleGroups(m, 8) });
    }
    const gains = data.reproduce.stages.controller.gains;
    s.append(table(['gain', 'K (x, th1, th2, xd, th1d, th2d)'], Object.entries(gains).map(([k, v]) => [k, v.map((x) => num(x, 5)).join(', ')])));
  }

  // ---- frequency response ----
  function frequencySection() {
    const f = data.frequency;
    const m = f.margins;
    const s = section('frequency', 'Loop transfer function at the plant input: Bode and Nyquist (eq 31 gains)',
      'L(s) = K (sI - A)^-1 B on the mechanical linearisation upright, broken at the force input, K of eq 31. The open loop has two unstable poles, so the closed loop is stable when the Nyquist curve encircles -1 twice counter-clockwise; gain margins are then a lower and an upper factor.');
    const w = f.omega_rad_s;
    const pc = m.phase_crossovers_rad_s || [];
    const interp = (arr, x) => {
      let i = 1;
      while (i < w.length - 1 && w[i] < x) i++;
      const a = (Math.log(x) - Math.log(w[i - 1])) / (Math.log(w[i]) - Math.log(w[i - 1]));
      return arr[i - 1] + a * (arr[i] - arr[i - 1]);
    };
    const marks = (arr, xs) => ({ x: xs, y: xs.map((x) => interp(arr, x)) });
    const gc = m.gain_crossover_rad_s != null ? [m.gain_crossover_rad_s] : [];
    const magGroups = [
      { label: '|L| (dB)', x: w, y: f.mag_db, lines: true },
      { label: '0 dB', x: [w[0], w[w.length - 1]], y: [0, 0], lines: true, color: '#999', dash: [4, 4], width: 1 },
    ];
    if (pc.length) magGroups.push({ label: 'phase crossovers (gain margins)', ...marks(f.mag_db, pc), color: '#d62728', size: 10 });
    if (gc.length) magGroups.push({ label: 'gain crossover (phase margin)', ...marks(f.mag_db, gc), color: '#2ca02c', size: 10 });
    xyChart(s, 'bode-magnitude', { title: 'Bode magnitude', xLabel: 'omega (rad/s)', yLabel: 'dB', xLog: true, groups: magGroups, height: 260 });
    const phGroups = [{ label: 'arg L (deg)', x: w, y: f.phase_deg, lines: true }];
    if (pc.length) phGroups.push({ label: 'phase crossovers', ...marks(f.phase_deg, pc), color: '#d62728', size: 10 });
    if (gc.length) phGroups.push({ label: 'gain crossover', ...marks(f.phase_deg, gc), color: '#2ca02c', size: 10 });
    xyChart(s, 'bode-phase', { title: 'Bode phase (unwrapped)', xLabel: 'omega (rad/s)', yLabel: 'deg', xLog: true, groups: phGroups, height: 260 });
    // Nyquist: w > 0 and its mirror, the unit circle and -1
    const circle = { x: [], y: [] };
    for (let k = 0; k <= 180; k++) {
      circle.x.push(Math.cos((2 * Math.PI * k) / 180));
      circle.y.push(Math.sin((2 * Math.PI * k) / 180));
    }
    // the view: a window around -1 wide enough for the margins' crossings
    // crossings of the negative real axis sit at -1/k for each gain margin k
    const lim = Math.min(50, Math.max(3, m.gain_lower ? 1.3 / m.gain_lower : 0));
    const clip = (xs, ys) => {
      const o = { x: [], y: [] };
      xs.forEach((x, i) => {
        if (Math.abs(x) <= lim * 1.5 && Math.abs(ys[i]) <= lim * 1.5) {
          o.x.push(x);
          o.y.push(ys[i]);
        }
      });
      return o;
    };
    xyChart(s, 'nyquist', {
      title: 'Nyquist (omega > 0 solid, omega < 0 dashed)', xLabel: 'Re L', yLabel: 'Im L', height: 420, maxWidth: 560,
      xRange: [-lim, lim], yRange: [-lim, lim],
      groups: [
        { label: 'L(jw), w > 0', ...clip(f.re, f.im), lines: true },
        { label: 'L(jw), w < 0', ...clip(f.re, f.im.map((v) => -v)), lines: true, dash: [5, 4] },
        { label: 'unit circle', ...circle, lines: true, color: '#bbb', width: 1 },
        { label: '-1', x: [-1], y: [0], color: '#d62728', size: 10 },
      ],
    });
    s.append(table(['margin', 'value'], [
      ['closed loop stable', String(m.closed_loop_stable)],
      ['upper gain margin', m.gain_upper == null ? 'unbounded' : `${num(m.gain_upper)} (${num(20 * Math.log10(m.gain_upper), 3)} dB)`],
      ['lower gain margin', m.gain_lower == null ? 'none' : `${num(m.gain_lower)} (${num(20 * Math.log10(m.gain_lower), 3)} dB)`],
      ['phase margin', m.phase_deg == null ? 'no gain crossover' : `${num(m.phase_deg)} deg at ${num(m.gain_crossover_rad_s)} rad/s`],
      ['phase crossovers', pc.map((x) => num(x) + ' rad/s').join(', ') || 'none'],
      ['min |1 + L| over the grid', num(m.min_return_difference)],
    ]));
  }

  // ---- the experiments ----
  function experimentSections() {
    const ranges = data.reproduce.stages.simulation;
    for (const g of data.experiments) {
      const s = section(g.id, `${g.figure}: ${g.title}`, null);
      const outcome = (r) => (r.fell ? `fell at ${num(r.fell_at_s)} s (${r.fell_reason})` : `balanced ${r.duration_s} s`);
      const swing = (r) => (r.id === 'swingup-plan'
        ? `the plan: ${num(r.duration_s)} s, peak |u| ${num(r.max_abs_u_v)} V, peak |x| ${num(r.max_abs_x_m)} m`
        : `${r.label}: ${r.fell ? outcome(r) : `swung up and ${outcome(r)}`}` +
          (r.tracking_error_max ? `, at most ${num(r.tracking_error_max.x_m)} m, ${num(r.tracking_error_max.th1_rad)} rad (th1) and ${num(r.tracking_error_max.th2_rad)} rad (th2) from the plan` : ''));
      const status = g.runs.map((r) => (g.id === 'swingup' ? swing(r) : `${r.label}: ${outcome(r)}`)).join('; ');
      s.append(el('p', { class: 'lead', text: status + '. Every sample is in ' + g.runs.map((r) => r.csv).join(', ') + ' beside this page.' }));
      for (const col of ['x', 'th1', 'th2', 'u']) {
        const d = DISPLAY[col];
        const band = g.bands[col];
        timeChart(s, `${g.id}-${col}`, {
          title: `${d.name}`,
          yLabel: `${col} (${d.unit})`,
          scale: d.scale,
          band,
          bandLabels: g.band_labels,
          sync: g.id,
          caption: band ? (g.band_caption || 'grey band: the range the paper measured on the rig') : null,
          runs: g.runs.map((r) => ({ label: r.label, csv: r.csv, column: col, t: r.series.t, y: r.series[col] })),
        });
      }
      if (g.id === 'fig3') {
        s.append(table(['run', 'x', 'th1', 'th2', 'as the paper (+, +, -)'],
          g.runs.map((r) => {
            const f = r.first_movement || { x: '-', th1: '-', th2: '-', as_paper: false };
            return [r.label, f.x, f.th1, f.th2, f.as_paper ? 'yes' : 'no'];
          })));
        s.append(el('p', { class: 'note', text: 'The sign of each coordinate\u2019s change after 50 ms. The paper: the cart and th1 move positive, th2 negative.' }));
      } else {
        const r = ranges[g.id];
        if (r) {
          const rg = r.ranges;
          const rows = [['simulated', `${num(rg.x_mm[0])} .. ${num(rg.x_mm[1])}`, `${num(rg.th1_deg[0])} .. ${num(rg.th1_deg[1])}`, `${num(rg.th2_deg[0])} .. ${num(rg.th2_deg[1])}`, `${num(rg.u_v[0])} .. ${num(rg.u_v[1])}`]];
          if (g.bands.x) rows.push(['the paper (rig)', ...['x', 'th1', 'th2'].map((c) => `${num(g.bands[c][0] * DISPLAY[c].scale)} .. ${num(g.bands[c][1] * DISPLAY[c].scale)}`), '-']);
          s.append(table(['', 'x (mm)', 'th1 (deg)', 'th2 (deg)', 'u (V)'], rows));
        }
      }
    }
  }

  // ---- the basin map ----
  function basinSection() {
    const b = data.basin;
    const s = section('basin', 'Basin map: from which initial angles the eq 31 gains catch the links',
      `A grid of ${b.th1.length} x ${b.th2.length} initial (th1, th2), the rest of the state zero, each run ${b.duration_s} s through the ${b.scenario} scenario's full signal chain (cpdip roa --plane th1,th2): caught, standing but not settled, or coloured by the time of the fall. ${num(100 * b.fraction_caught, 3)}% caught (${b.criterion}). Every run is in ${b.csv}.`);
    const bins = [
      { label: 'caught', test: (v, c) => c === 1, color: '#2ca02c' },
      { label: 'standing, not settled', test: (v, c) => v === null && c !== 1, color: '#98df8a' },
      { label: 'fell < 0.25 s', test: (v) => v !== null && v < 0.25, color: '#7f0000' },
      { label: 'fell 0.25-0.5 s', test: (v) => v !== null && v >= 0.25 && v < 0.5, color: '#d62728' },
      { label: 'fell 0.5-1 s', test: (v) => v !== null && v >= 0.5 && v < 1, color: '#ff7f0e' },
      { label: 'fell >= 1 s', test: (v) => v !== null && v >= 1, color: '#f2c200' },
    ];
    const deg = 180 / Math.PI;
    const groups = bins.map((bin) => ({ label: bin.label, x: [], y: [], color: bin.color }));
    b.fell_at_s.forEach((row, i) => row.forEach((v, j) => {
      const k = bins.findIndex((bin) => bin.test(v, b.caught[i][j]));
      groups[k].x.push(b.th1[i] * deg);
      groups[k].y.push(b.th2[j] * deg);
    }));
    const w = Math.min(640, width(s, 640));
    const cell = Math.max(3, Math.floor((w - 90) / b.th1.length));
    groups.forEach((g) => {
      g.size = cell;
      g.square = true;
    });
    const pad = (b.th1[1] - b.th1[0]) * deg;
    xyChart(s, 'basin', {
      title: 'caught or fallen, by initial angle', xLabel: 'th1(0) (deg)', yLabel: 'th2(0) (deg)', width: w, height: w - 40,
      xRange: [b.th1[0] * deg - pad, b.th1[b.th1.length - 1] * deg + pad], yRange: [b.th2[0] * deg - pad, b.th2[b.th2.length - 1] * deg + pad],
      groups,
    });
  }

  // ---- estimators (issue 29) ----
  function estimatorSection() {
    const e = data.estimators;
    const s = section('estimators', "Estimators: eq 32's filters, the Kalman filter and the EKF",
      `The same gain (eq 31) with each estimator of the state (cpdip study estimator; eq 32's filters estimate the rates, the Kalman filters the positions too): Figs 6-8 as the presets run them, and Fig 7 with its noise's standard deviation 3 and 10 times larger (each Kalman filter designed for the noise it meets). On Fig 7 the Kalman filter's RMS command is ${num(e.fig7_rms_u_ratio, 3)} of the filters'.`);
    const colors = { filters: '#1f77b4', kalman: '#d62728', ekf: '#2ca02c' };
    const fig7 = e.cases.filter((c) => c.preset === 'fig7');
    const groups = e.estimators.map((name) => ({
      label: name, color: colors[name] || '#555', size: 9,
      x: fig7.map((c) => c.noise_scale), y: fig7.map((c) => c.results[name].rms_u_v),
    }));
    xyChart(s, 'estimators', {
      title: "Fig 7: RMS of the command against the noise's scale", xLabel: "noise standard deviation (x Fig 7's)", yLabel: 'RMS u (V)',
      width: Math.min(640, width(s, 640)), height: 320, xRange: [0, 11], yRange: [0, 10.5], groups,
    });
    const range = (r) => `${num(r[0], 3)} .. ${num(r[1], 3)}`;
    const rows = [];
    for (const c of e.cases) {
      for (const name of e.estimators) {
        const r = c.results[name];
        rows.push([c.case, name, range(r.ranges.x_mm), range(r.ranges.th1_deg), range(r.ranges.th2_deg), range(r.ranges.u_v), num(r.rms_u_v, 3), r.fell ? `fell at ${num(r.fell_at_s, 3)} s` : 'balanced']);
      }
    }
    s.append(table(['case', 'estimator', 'x (mm)', 'th1 (deg)', 'th2 (deg)', 'u (V)', 'RMS u (V)', 'outcome'], rows));
    const b = e.basin;
    s.append(el('p', { text: `The basin along Fig 3's ray [${b.ray.join(', ')}] (the largest scale caught; ${b.criterion}): ` +
      e.estimators.map((name) => `${name} ${num(b.results[name].radius, 3)}`).join(', ') + '.' }));
  }

  // ---- robustness (issue 38) ----
  function robustnessSection() {
    const r = data.robustness;
    if (!r || !r.cases.length) return;
    const s = section('robustness', 'Robustness: one quantity at a time',
      `cpdip robustness: each criterion swept over its range at ${r.points} values with the others nominal (the controller designed for the nominal rig); a criterion's score is the fraction of its runs caught and balanced (${r.cases[0].criterion}). The swing-up of this release beside the one before it (a 4 s plan, R = 1, the cart within 0.15 m of the plan, eq 32's filters throughout), and fig6's balance.`);
    const colors = { swingup: '#1f77b4', 'swingup-before': '#ff7f0e', fig6: '#2ca02c' };
    const names = r.cases[0].criteria.map((c) => c.name);
    const groups = r.cases.map((c) => ({
      label: `${c.label}: overall ${num(c.overall, 3)}`, color: colors[c.id] || '#555', size: 9,
      x: c.criteria.map((_, i) => i + 1), y: c.criteria.map((k) => k.score),
    }));
    xyChart(s, 'robustness', {
      title: 'score per criterion (numbered as in the table below)', xLabel: 'criterion', yLabel: 'score (fraction caught)',
      width: Math.min(760, width(s, 760)), height: 340, xRange: [0, names.length + 1], yRange: [-0.05, 1.05], groups,
    });
    const rows = names.map((name, i) => {
      const k = r.cases[0].criteria[i];
      return [String(i + 1), name, `${num(k.values[0], 3)} .. ${num(k.values[k.values.length - 1], 3)} ${k.unit}`,
        ...r.cases.map((c) => {
          const m = c.criteria.find((x) => x.name === name);
          if (!m) return '-';
          const strip = m.caught.map((v) => (v === null ? ' ' : v ? '#' : '.')).join('');
          return `${num(m.score, 3)}  ${strip}`;
        })];
    });
    rows.push(['', 'overall', '', ...r.cases.map((c) => num(c.overall, 3))]);
    s.append(table(['#', 'criterion', 'range', ...r.cases.map((c) => c.label)], rows, 'data mono'));
  }

  // ---- identification ----
  function identificationSection() {
    const s = section('identification', 'Free-swing identification (Section 2.3, eq 24)',
      "Synthetic records of the paper's two locked-joint swings (its J and b, this rig's geometry and encoders, Fig 7's noise), fitted back by Nelder-Mead: the record, the fitted model and the residual.");
    const rows = [];
    for (const e of data.identification) {
      const sr = e.series;
      timeChart(s, `swing-${e.experiment}`, {
        title: `${e.experiment}: the record and the fitted model`, yLabel: 'theta (deg)', scale: 180 / Math.PI, sync: 'swing-' + e.experiment,
        runs: [
          { label: 'record', csv: e.csv, column: 'measured', t: sr.t, y: sr.measured },
          { label: 'fitted model', csv: e.csv, column: 'fitted', t: sr.t, y: sr.fitted },
        ],
      });
      timeChart(s, `residual-${e.experiment}`, {
        title: `${e.experiment}: residual (record - model)`, yLabel: 'mrad', scale: 1000, height: 160, sync: 'swing-' + e.experiment,
        runs: [{ label: 'residual', csv: e.csv, column: 'residual', t: sr.t, y: sr.residual }],
      });
      rows.push([e.experiment, num(e.paper.J, 6), num(e.J, 6), `${num(e.J_ci[0], 6)} .. ${num(e.J_ci[1], 6)}`, num(e.paper.b, 4), num(e.b, 4), num(e.rms_residual_rad, 3)]);
    }
    s.append(table(['experiment', 'J paper (kg m^2)', 'J fit', '95% interval', 'b paper (N m s/rad)', 'b fit', 'RMS residual (rad)'], rows));
  }

  // ---- calibration (cpdip report --calibration RUN.log --fit KEYS) ----
  function calibrationSection() {
    const c = data.calibration;
    if (!c) return;
    const s = section('calibration', 'Calibration: the rig from its own run',
      `Rig keys fitted to ${c.source} (${c.periods} readings in ${c.windows} windows): the logged readings, as the fitted rig and as the start rig simulate them under the logged commands (each window from its own start, fitted alone on the start rig), and the residual (logged - fitted rig). Readings that came late are left out.`);
    const rows = [];
    for (const [key, f] of Object.entries(c.fitted)) {
      const u = (data.rig_fields[key] || {}).unit || '';
      rows.push([key, num(f.start, 6), num(f.value, 6), `${num(f.ci95[0], 6)} .. ${num(f.ci95[1], 6)}`, u, f.at_bound ? 'at its lower bound' : '']);
    }
    const keys = table(['key', 'start', 'fitted', '95% interval', 'unit', ''], rows, 'data mono');
    keys.id = 'calibration-keys';
    s.append(keys);
    const ser = c.series;
    for (const ch of ['x', 'th1', 'th2']) {
      const d = DISPLAY[ch];
      timeChart(s, `calibration-${ch}`, {
        title: `${d.name}: logged, fitted rig, start rig`, yLabel: `${ch} (${d.unit})`, scale: d.scale, height: 240, sync: 'calibration',
        markers: ch === 'x' ? (c.events || []) : [],
        runs: [
          { label: 'logged', csv: c.csv, column: ch, t: ser.t, y: ser[ch] },
          { label: 'fitted rig', csv: c.csv, column: `${ch}_fitted`, t: ser.t, y: ser[`${ch}_fitted`] },
          { label: 'start rig', csv: c.csv, column: `${ch}_start`, t: ser.t, y: ser[`${ch}_start`] },
        ],
      });
    }
    for (const ch of ['x', 'th1', 'th2']) {
      const d = DISPLAY[ch];
      const mm = ch === 'x';
      timeChart(s, `calibration-residual-${ch}`, {
        title: `${ch}: residual (logged - fitted rig), RMS ${num(c.residual_rms[ch] * 1000, 3)} ${mm ? 'mm' : 'mrad'}`,
        yLabel: mm ? 'mm' : 'mrad', scale: 1000, height: 170, sync: 'calibration',
        runs: [{ label: 'residual', csv: c.csv, column: `${ch}_residual`, t: ser.t, y: ser[`${ch}_residual`] }],
      });
    }
    s.append(el('p', { class: 'note', text: `The residuals' autocorrelation at one period: x ${num(c.residual_lag1.x, 2)}, th1 ${num(c.residual_lag1.th1, 2)}, th2 ${num(c.residual_lag1.th2, 2)} (0 when white); the intervals widened x${num(c.interval_inflation, 3)} for it.${c.converged ? '' : ' The solver stopped at its iteration limit before converging.'}` }));
    for (const [a, b] of c.indistinguishable) s.append(el('p', { class: 'note', text: `${a} and ${b}: correlated past 0.99, this run cannot tell them apart.` }));
    const cal = c.calibration;
    if (cal) {
      const pct = (v) => ` (${100 * v >= 0 ? '+' : ''}${(100 * v).toFixed(1)}%)`;
      const cell = (which, ch) => {
        if (!cal.ranges[which]) return 'fell before the logged stretch';
        const r = cal.ranges[which][ch];
        const w = which === 'logged' ? '' : pct(cal.width_error[which][ch]);
        const rms = cal.rms && cal.rms[which] ? `; RMS ${num(cal.rms[which][ch], 4)}${which === 'logged' ? '' : pct(cal.rms_error[which][ch])}` : '';
        return `${num(r[0], 4)} .. ${num(r[1], 4)}${w}${rms}`;
      };
      const rr = ['x_mm', 'th1_deg', 'th2_deg'].map((ch) => [ch, cell('logged', ch), cell('start', ch), cell('fitted', ch)]);
      s.append(el('h3', { text: `The run's ranges: logged, and ${cal.scenario} simulated on the start and the fitted rig` }));
      const t = table(['channel', 'logged', 'start rig', 'fitted rig'], rr, 'data mono');
      t.id = 'calibration-ranges';
      s.append(t);
      const sp = cal.spread;
      const spread = sp && sp.draws > 0 && sp.width_error.x_mm ? ` On the fitted rig and ${sp.draws} rigs drawn from the fit's intervals, the widths: ${['x_mm', 'th1_deg', 'th2_deg'].map((ch) => `${ch} ${(100 * sp.width_error[ch][0]).toFixed(1)} .. ${(100 * sp.width_error[ch][1]).toFixed(1)}%`).join(', ')} (a range is a peak: the loop's peaks move with changes of the rig a fit cannot tell).` : '';
      s.append(el('p', { class: 'note', id: 'calibration-spread', text: `The encoders' readings over ${num(cal.window_s[0], 4)} .. ${num(cal.window_s[1], 4)} s of the run. In brackets: the range's width, and the RMS, against the logged.${spread}` }));
      s.append(el('p', { class: 'note', text: `The gain on the fitted rig: K = [${cal.gain.fitted.map((v) => num(v, 5)).join(', ')}] (on the start rig: [${cal.gain.start.map((v) => num(v, 5)).join(', ')}]); ${cal.gain.design}.` }));
      const loops = cal.gain.on_the_fitted_rig;
      if (loops) {
        const say = (w) => `${loops[w].stable ? 'stable' : 'UNSTABLE'} (largest |z| ${num(loops[w].spectral_radius, 6)}, phase margin ${loops[w].phase_margin_deg === null ? 'none' : num(loops[w].phase_margin_deg, 3) + ' deg'})`;
        s.append(el('p', { class: 'note', id: 'calibration-loops', text: `In the sampled loop on the fitted rig, its drive's lag and dead time inside: the new gain ${say('fitted')}, the run's ${say('start')}.` }));
      }
    }
    s.append(el('p', { class: 'note', text: `Method: ${c.method}.` }));
  }

  // ---- animation ----
  function animationSection() {
    const s = section('animation', 'Animation: the cart and both links', 'Any of the trajectories above, drawn to scale (every 10th sample).');
    const runs = [];
    for (const g of data.experiments) {
      for (const r of g.runs) {
        if (!r.frames.t.length) continue;  // a run that fell before its first sample
        const end = r.fell ? `, falls at ${num(r.fell_at_s)} s` : '';
        runs.push({ id: r.id, fell: r.fell, label: `${g.figure}: ${r.label}${end}`, frames: r.frames });
      }
    }
    // start on the first run that balances (a fallen run ends at its fall)
    const first = Math.max(0, runs.findIndex((r) => !r.fell));
    const geo = data.geometry;
    const controls = el('div', { class: 'controls' });
    const select = el('select', { id: 'anim-run', 'aria-label': 'trajectory' });
    runs.forEach((r, i) => select.append(el('option', { value: String(i), text: r.label })));
    select.value = String(first);
    const play = el('button', { id: 'anim-play', type: 'button', text: 'Play' });
    const slider = el('input', { id: 'anim-time', type: 'range', min: '0', max: '1000', value: '0', step: '1', 'aria-label': 'time' });
    const clock = el('span', { id: 'anim-clock', class: 'clock', text: 't = 0.000 s' });
    controls.append(select, play, slider, clock);
    s.append(controls);
    // a run that passes below the rail (a swing-up from hanging) needs room
    // under it as well as over it
    const swings = runs.some((r) => r.frames.th1.some((a) => Math.abs(a) > Math.PI / 2));
    const Wd = 800, Hd = swings ? 560 : 340;
    const scene = svg('svg', { viewBox: `0 0 ${Wd} ${Hd}`, class: 'scene', id: 'anim-scene' });
    const reach = geo.link1_length_m + geo.link2_length_m;
    const ppm = Math.min(Wd / (2.4 * geo.rail_limit_m), (swings ? (Hd - 80) / 2 : Hd - 60) / reach / 1.05);
    const ground = swings ? Hd / 2 : Hd - 40;
    const X = (x) => Wd / 2 + x * ppm;
    scene.append(svg('line', { x1: X(-geo.rail_limit_m), y1: ground + 14, x2: X(geo.rail_limit_m), y2: ground + 14, class: 'rail' }));
    for (const e of [-geo.rail_limit_m, geo.rail_limit_m]) scene.append(svg('line', { x1: X(e), y1: ground + 4, x2: X(e), y2: ground + 24, class: 'railend' }));
    const cart = svg('rect', { width: 60, height: 24, class: 'cart', id: 'anim-cart' });
    const link1 = svg('line', { class: 'link1', id: 'anim-link1' });
    const link2 = svg('line', { class: 'link2', id: 'anim-link2' });
    const joint = svg('circle', { r: 4, class: 'joint' });
    const elbow = svg('circle', { r: 4, class: 'joint' });
    scene.append(cart, link1, link2, joint, elbow);
    const fig = el('figure', { class: 'figure', id: 'fig-animation', 'data-figure': 'animation' });
    fig.append(scene);
    s.append(fig);
    if (!runs.length) {
      s.append(el('p', { class: 'note', text: 'No trajectory has a sample to animate.' }));
      return;
    }
    let run = runs[first], k = 0, playing = false, last = null;
    const A = (R.animation = { frame: 0, time: 0, playing: false, cartX: 0, run: run.id, frames: run.frames.t.length });
    function draw() {
      const f = run.frames, n = f.t.length;
      k = Math.max(0, Math.min(n - 1, k));
      const x = f.x[k], a = f.th1[k], b = f.th1[k] + f.th2[k];
      const px = X(x), py = ground;
      const ex = px - geo.link1_length_m * Math.sin(a) * ppm, ey = py - geo.link1_length_m * Math.cos(a) * ppm;
      const tx = ex - geo.link2_length_m * Math.sin(b) * ppm, ty = ey - geo.link2_length_m * Math.cos(b) * ppm;
      cart.setAttribute('x', px - 30);
      cart.setAttribute('y', py - 12);
      link1.setAttribute('x1', px); link1.setAttribute('y1', py); link1.setAttribute('x2', ex); link1.setAttribute('y2', ey);
      link2.setAttribute('x1', ex); link2.setAttribute('y1', ey); link2.setAttribute('x2', tx); link2.setAttribute('y2', ty);
      joint.setAttribute('cx', px); joint.setAttribute('cy', py);
      elbow.setAttribute('cx', ex); elbow.setAttribute('cy', ey);
      slider.value = String(Math.round((1000 * k) / Math.max(1, n - 1)));
      clock.textContent = `t = ${f.t[k].toFixed(3)} s`;
      A.frame = k; A.time = f.t[k]; A.cartX = px; A.tipX = tx; A.tipY = ty;
    }
    function tick(now) {
      if (!playing) return;
      if (last === null) last = now;
      const f = run.frames;
      const target = f.t[k] + (now - last) / 1000;
      last = now;
      while (k < f.t.length - 1 && f.t[k] < target) k++;
      draw();
      if (k >= f.t.length - 1) setPlaying(false);
      else requestAnimationFrame(tick);
    }
    function setPlaying(on) {
      playing = on;
      A.playing = on;
      play.textContent = on ? 'Pause' : 'Play';
      last = null;
      if (on) {
        if (k >= run.frames.t.length - 1) k = 0;
        requestAnimationFrame(tick);
      }
    }
    play.addEventListener('click', () => setPlaying(!playing));
    slider.addEventListener('input', () => {
      k = Math.round((Number(slider.value) / 1000) * (run.frames.t.length - 1));
      draw();
    });
    select.addEventListener('change', () => {
      run = runs[Number(select.value)];
      A.run = run.id;
      A.frames = run.frames.t.length;
      k = 0;
      draw();
    });
    draw();
    R.figures.animation = { kind: 'svg', points: runs.reduce((n, r) => n + r.frames.t.length, 0), sources: [] };
  }

  function reproduceSection() {
    const s = section('text', 'cpdip reproduce: the whole text', 'The same pipeline as text, as `cpdip reproduce` prints it.');
    const d = el('details');
    d.append(el('summary', { text: 'show' }));
    d.append(el('pre', { text: data.reproduce_text }));
    s.append(d);
    s.append(el('p', { class: 'note', text: data.decimation.description }));
  }

  function build() {
    document.title = data.title;
    const header = document.getElementById('top');
    header.append(el('h1', { text: data.title }));
    header.append(el('p', { class: 'lead', text: `${data.reproduce.paper}. ${data.version}. Figures are numbered as in the paper where it has one.` }));
    header.append(toc);
    main.textContent = '';
    const steps = [rigSection, circuitSection, polesSection, frequencySection, experimentSections, basinSection, estimatorSection, robustnessSection, identificationSection, calibrationSection, animationSection, reproduceSection];
    for (const step of steps) {
      try {
        step();
      } catch (e) {
        R.errors.push(`${step.name}: ${e && e.stack ? e.stack : e}`);
        console.error(step.name, e);
      }
    }
    R.drawMs = performance.now() - t0;
    R.ready = true;
    document.body.setAttribute('data-ready', R.errors.length ? 'error' : 'yes');
  }
  build();
})();
