// cpdip live page: speaks the Foxglove WebSocket protocol to the server that
// served it (subscribing to its four channels), animates the cart and links,
// and scrolls the last 10 s of x, th1, th2, u and the loop's timing. The stop
// button posts the token the command printed; without it the page only views.
//
// With a run that can be tuned (serverInfo's `parameters` capability) a
// panel sets the gain, the cart's reference and the test signal through
// POST /parameters with the token (docs/tuning.md), and shows a refusal's
// reason.
//
// window.cpdipLive holds what the browser test reads: counts per topic, the
// last state, frames drawn, connected, the stop answer, the parameters in
// force and the last tuning answer, errors.
(function () {
  'use strict';
  const L = (window.cpdipLive = { counts: {}, state: null, supervisor: null, frames: 0, connected: false, closed: false, stop: null, errors: [], paused: false, parameters: null, tune: null });
  const $ = (id) => document.getElementById(id);
  const params = new URLSearchParams(location.search);
  const WINDOW_S = 10;
  const COLORS = ['#1f77b4', '#d62728', '#2ca02c', '#9467bd'];
  const SVGNS = 'http://www.w3.org/2000/svg';
  const deg = 180 / Math.PI;
  const buf = { t: [], x: [], th1: [], th2: [], u: [] };
  const tim = { t: [], latency: [], compute: [] };
  let geometry = { link1: 0.32, link2: 0.3, rail: 0.5, below: false };
  let dirty = false;

  // ---- charts ----
  const holder = $('charts');
  const width = () => Math.max(320, Math.min(1000, holder.clientWidth || 900));
  function chart(title, label, series) {
    const div = document.createElement('div');
    holder.append(div);
    return new uPlot({
      title, width: width(), height: 170,
      scales: { x: { time: false } },
      axes: [{ label: 't (s)' }, { label, size: 60 }],
      series: [{ label: 't (s)' }, ...series.map((s, i) => ({ label: s, stroke: COLORS[i], width: 1.5, points: { show: false } }))],
      legend: { live: false },
    }, [[], ...series.map(() => [])], div);
  }
  const charts = {
    x: chart('cart x', 'mm', ['x']),
    th: chart('link angles', 'deg', ['th1', 'th2']),
    u: chart('command', 'V', ['u']),
    timing: chart("the loop's timing", 'us', ['wake-up latency', 'compute']),
  };

  // ---- scene ----
  const scene = $('scene');
  const mk = (tag, attrs) => {
    const e = document.createElementNS(SVGNS, tag);
    for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
    scene.append(e);
    return e;
  };
  let X, ppm, ground = 260;
  const parts = {};
  function buildScene() {
    scene.textContent = '';
    // a swing-up starts hanging: room below the rail as well as above it
    scene.setAttribute('viewBox', `0 0 800 ${geometry.below ? 520 : 300}`);
    ppm = Math.min(800 / (2.4 * geometry.rail), 230 / (geometry.link1 + geometry.link2) / 1.05);
    X = (x) => 400 + x * ppm;
    mk('line', { x1: X(-geometry.rail), y1: ground + 14, x2: X(geometry.rail), y2: ground + 14, class: 'rail' });
    for (const e of [-geometry.rail, geometry.rail]) mk('line', { x1: X(e), y1: ground + 4, x2: X(e), y2: ground + 24, class: 'railend' });
    parts.cart = mk('rect', { width: 60, height: 24, class: 'cart', id: 'cart' });
    parts.link1 = mk('line', { class: 'link1', id: 'link1' });
    parts.link2 = mk('line', { class: 'link2', id: 'link2' });
    parts.j0 = mk('circle', { r: 4, class: 'joint' });
    parts.j1 = mk('circle', { r: 4, class: 'joint' });
  }
  buildScene();
  function drawScene(s) {
    const px = X(s.x), py = ground, a = s.th1, b = s.th1 + s.th2;
    const ex = px - geometry.link1 * Math.sin(a) * ppm, ey = py - geometry.link1 * Math.cos(a) * ppm;
    const tx = ex - geometry.link2 * Math.sin(b) * ppm, ty = ey - geometry.link2 * Math.cos(b) * ppm;
    parts.cart.setAttribute('x', px - 30); parts.cart.setAttribute('y', py - 12);
    for (const [el, x1, y1, x2, y2] of [[parts.link1, px, py, ex, ey], [parts.link2, ex, ey, tx, ty]]) {
      el.setAttribute('x1', x1); el.setAttribute('y1', y1); el.setAttribute('x2', x2); el.setAttribute('y2', y2);
    }
    parts.j0.setAttribute('cx', px); parts.j0.setAttribute('cy', py);
    parts.j1.setAttribute('cx', ex); parts.j1.setAttribute('cy', ey);
    L.scene = { cartX: px, tipX: tx, tipY: ty };
  }

  function trim(b) {
    const last = b.t[b.t.length - 1];
    let k = 0;
    while (k < b.t.length && b.t[k] < last - WINDOW_S) k++;
    if (k > 0) for (const key of Object.keys(b)) b[key].splice(0, k);
  }
  function render() {
    if (!L.paused && dirty && L.state) {
      dirty = false;
      drawScene(L.state);
      charts.x.setData([buf.t, buf.x.map((v) => v * 1000)]);
      charts.th.setData([buf.t, buf.th1.map((v) => v * deg), buf.th2.map((v) => v * deg)]);
      charts.u.setData([buf.t, buf.u]);
      charts.timing.setData([tim.t, tim.latency, tim.compute]);
      $('clock').textContent = `t = ${L.state.t.toFixed(3)} s`;
      L.frames++;
    }
    requestAnimationFrame(render);
  }
  requestAnimationFrame(render);

  // ---- the Foxglove WebSocket protocol ----
  const topics = {};  // subscription id -> topic
  const decoder = new TextDecoder();
  const query = new URLSearchParams(location.search);
  query.set('client', 'page');
  const ws = new WebSocket(`ws://${location.host}/?${query}`, ['foxglove.websocket.v1']);
  ws.binaryType = 'arraybuffer';
  ws.onopen = () => {
    L.connected = true;
    $('link').textContent = 'connected';
    $('link').className = 'badge ok';
  };
  ws.onclose = () => {
    L.connected = false;
    L.closed = true;
    $('link').textContent = 'the run has ended (disconnected)';
    $('link').className = 'badge warn';
  };
  ws.onerror = () => L.errors.push('websocket error');
  ws.onmessage = (ev) => {
    if (typeof ev.data === 'string') {
      const m = JSON.parse(ev.data);
      if (m.op === 'serverInfo') {
        const md = m.metadata || {};
        $('title').textContent = `cpdip live: ${md.command || m.name}`;
        if (md.link1_length_m) geometry = { link1: +md.link1_length_m, link2: +md.link2_length_m, rail: +md.rail_limit_m, below: md.swingup === 'true' };
        buildScene();
        if (md.control === 'true') {
          $('control').hidden = false;
          $('token').value = params.get('token') || '';
        }
        $('note').textContent = md.note || '';
        if ((m.capabilities || []).includes('parameters') && md.tunable === 'true') {
          $('tune').hidden = false;
          ws.send(JSON.stringify({ op: 'getParameters', parameterNames: [], id: 'page' }));
          ws.send(JSON.stringify({ op: 'subscribeParameterUpdates', parameterNames: [] }));
        }
      } else if (m.op === 'advertise') {
        const subscriptions = m.channels.map((c, i) => ({ id: i + 1, channelId: c.id }));
        m.channels.forEach((c, i) => (topics[i + 1] = c.topic));
        ws.send(JSON.stringify({ op: 'subscribe', subscriptions }));
      } else if (m.op === 'parameterValues') {
        showParameters(m.parameters);
      } else if (m.op === 'status') {
        L.errors.push(`status ${m.level}: ${m.message}`);
      }
      return;
    }
    const v = new DataView(ev.data);
    if (v.getUint8(0) !== 1) return;
    const topic = topics[v.getUint32(1, true)];
    const msg = JSON.parse(decoder.decode(new Uint8Array(ev.data, 13)));
    L.counts[topic] = (L.counts[topic] || 0) + 1;
    if (topic === '/cpdip/state') {
      L.state = msg;
      buf.t.push(msg.t); buf.x.push(msg.x); buf.th1.push(msg.th1); buf.th2.push(msg.th2); buf.u.push(msg.u);
      trim(buf);
      dirty = true;
    } else if (topic === '/cpdip/timing') {
      tim.t.push(msg.t); tim.latency.push(msg.latency_us); tim.compute.push(msg.compute_us);
      trim(tim);
    } else if (topic === '/cpdip/supervisor') {
      L.supervisor = msg;
      const e = $('supervisor');
      e.textContent = `supervisor: ${msg.state}${msg.trip && msg.trip !== 'none' ? ` (${msg.trip})` : ''}`;
      e.className = 'badge ' + (msg.state === 'running' ? 'ok' : msg.state === 'tripped' ? 'bad' : 'warn');
    }
  };

  // ---- tuning ----
  const K = '/cpdip/controller/K', XREF = '/cpdip/controller/x_ref';
  const ENABLED = '/cpdip/test_signal/enabled', AMPLITUDE = '/cpdip/test_signal/amplitude_v';
  function showParameters(list) {
    L.parameters = Object.assign(L.parameters || {}, Object.fromEntries(list.map((p) => [p.name, p.value])));
    const v = L.parameters;
    if (v[K]) v[K].forEach((k, i) => ($(`k${i}`).value = k));
    if (v[XREF]) $('xref').value = v[XREF][0];
    if (v[ENABLED] !== undefined) $('impulses').checked = v[ENABLED];
    if (v[AMPLITUDE] !== undefined) $('amplitude').value = v[AMPLITUDE];
  }
  // what the panel holds that differs from the values in force, as one set
  function changes() {
    const v = L.parameters || {};
    const set = [];
    const k = [0, 1, 2, 3, 4, 5].map((i) => Number($(`k${i}`).value));
    if (v[K] && k.some((x, i) => x !== v[K][i])) set.push({ name: K, value: k });
    const x = Number($('xref').value);
    if (v[XREF] && x !== v[XREF][0]) set.push({ name: XREF, value: [x, ...v[XREF].slice(1)] });
    if ($('impulses').checked !== v[ENABLED]) set.push({ name: ENABLED, value: $('impulses').checked });
    const a = Number($('amplitude').value);
    if (a !== v[AMPLITUDE]) set.push({ name: AMPLITUDE, value: a });
    return set;
  }
  $('apply').addEventListener('click', async () => {
    const set = changes();
    const out = $('tune-result');
    if (set.length === 0) {
      out.textContent = 'nothing changed';
      out.className = '';
      return;
    }
    try {
      const r = await fetch('/parameters', {
        method: 'POST',
        headers: { 'X-Cpdip-Token': $('token').value, 'X-Cpdip-Client': 'page', 'Content-Type': 'application/json' },
        body: JSON.stringify({ parameters: set }),
      });
      L.tune = await r.json();
    } catch (e) {
      L.tune = { accepted: false, message: String(e) };
    }
    if (L.tune.accepted) {
      showParameters(L.tune.parameters);
      out.textContent = `accepted (request ${L.tune.request}): ${set.map((p) => p.name.replace('/cpdip/', '')).join(', ')}`;
      out.className = 'ok';
    } else {
      showParameters(Object.entries(L.parameters || {}).map(([name, value]) => ({ name, value })));
      out.textContent = `refused (${L.tune.reason || 'error'}): ${L.tune.message}`;
      out.className = 'bad';
    }
  });

  // ---- controls ----
  $('pause').addEventListener('click', () => {
    L.paused = !L.paused;
    $('pause').textContent = L.paused ? 'Resume view' : 'Pause view';
    dirty = true;
  });
  $('stop').addEventListener('click', async () => {
    try {
      const r = await fetch('/stop', { method: 'POST', headers: { 'X-Cpdip-Token': $('token').value } });
      L.stop = { status: r.status, text: (await r.text()).trim() };
    } catch (e) {
      L.stop = { status: 0, text: String(e) };
    }
    $('stop-result').textContent = L.stop.text;
  });
})();
