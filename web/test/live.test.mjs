// The live view's protocol with real clients: `cpdip simulate --live` on
// loopback, a Foxglove client (@foxglove/ws-protocol's FoxgloveClient over
// `ws`) that gets serverInfo and the four channels, subscribes to
// /cpdip/state and checks its messages against the run's trajectory.csv;
// a second at the full rate (?rate=1000); and the bad input of the issue,
// each answered by a status message or a closed connection and counted,
// while the first client keeps receiving and the run's trajectory stays
// byte for byte that of the same run without a live view.
//
// env: CPDIP_CLI, OUT (a scratch folder)
import wsProtocol from '@foxglove/ws-protocol';  // CommonJS: its default export
import WebSocket from 'ws';

const { FoxgloveClient } = wsProtocol;
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import { setup, sleep, withTimeout, track } from './harness.mjs';

const { cli, out, check, finish } = setup('live-test');

// 1. the run, waiting for a viewer of /cpdip/state
const duration = 4;
const proc = spawn(cli, ['simulate', '--preset', 'fig6', '--duration', String(duration), '--live', '127.0.0.1:0',
  '--live-wait', '30', '--out', path.join(out, 'live'), '--json'], { stdio: ['ignore', 'pipe', 'pipe'] });
// (on any failure the harness prints how the run ended)
const run = track(proc, 'cpdip simulate --live');
const exited = run.exited;
const port = await withTimeout(new Promise((resolve) => {
  proc.stderr.on('data', () => {
    const m = /live: http:\/\/127\.0\.0\.1:(\d+)\//.exec(run.stderr);
    if (m) resolve(Number(m[1]));
  });
}), 20000, 'the live address on stderr');
check(port > 0, `simulate --live serves on port ${port} (${run.stderr.trim()})`);
const url = `ws://127.0.0.1:${port}`;

// a raw WebSocket client for the bad input: the text messages it gets
function raw(u = url, protocols = [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) {
  const ws = new WebSocket(u, protocols);
  const texts = [];
  ws.on('message', (d, binary) => { if (!binary) texts.push(JSON.parse(d.toString())); });
  const open = new Promise((resolve, reject) => { ws.on('open', resolve); ws.on('error', reject); ws.on('unexpected-response', (_, res) => reject(new Error(`HTTP ${res.statusCode}`))); });
  const closed = new Promise((resolve) => ws.on('close', (code) => resolve(code)));
  return { ws, texts, open, closed };
}
const statusAfter = async (c, n) => { for (let i = 0; i < 100 && c.texts.filter((m) => m.op === 'status').length < n; i++) await sleep(20); return c.texts.filter((m) => m.op === 'status'); };

// 2. bad input, before the run starts
const bad = raw();
await withTimeout(bad.open, 5000, 'open');
bad.ws.send('{not json');
let st = await statusAfter(bad, 1);
check(st.length === 1 && st[0].level === 2 && /malformed/.test(st[0].message), `malformed JSON: status error "${st[0]?.message}"`);
bad.ws.send(JSON.stringify({ op: 'fly' }));
st = await statusAfter(bad, 2);
check(st.length === 2 && st[1].level === 2 && /unknown op "fly"/.test(st[1].message), `unknown op: "${st[1]?.message}"`);
bad.ws.send(JSON.stringify({ op: 'subscribe', subscriptions: [{ id: 7, channelId: 99 }] }));
st = await statusAfter(bad, 3);
check(st.length === 3 && /no channel 99/.test(st[2].message), `subscribe to channel 99: "${st[2]?.message}"`);
bad.ws.send(JSON.stringify({ op: 'getParameters', parameterNames: [] }));
st = await statusAfter(bad, 4);
check(st.length === 4 && /not a capability/.test(st[3].message), `an op this server does not offer: "${st[3]?.message}"`);
bad.ws.send(Buffer.from([1, 0, 0, 0, 0]));
st = await statusAfter(bad, 5);
check(st.length === 5 && /clientPublish/.test(st[4].message), `a binary client message: "${st[4]?.message}"`);
check(bad.texts[0]?.op === 'serverInfo' && bad.texts[1]?.op === 'advertise', 'the connection is still served after each');
const big = raw();
await withTimeout(big.open, 5000, 'open');
big.ws.send('x'.repeat(200 * 1024));
const bigCode = await withTimeout(big.closed, 5000, 'close after an oversized frame');
check(bigCode === 1009, `an oversized frame (200 KiB) closes the connection: code ${bigCode}`);
const noProto = raw(url, []);
let refusedHandshake = '';
try { await noProto.open; } catch (e) { refusedHandshake = e.message; }
check(refusedHandshake === 'HTTP 400', `a WebSocket without the Foxglove subprotocol is refused: ${refusedHandshake}`);
bad.ws.close();

// 3. the Foxglove client: serverInfo, advertise, subscribe to /cpdip/state
function foxglove(u) {
  const client = new FoxgloveClient({ ws: new WebSocket(u, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  const got = { info: null, channels: null, messages: [], statuses: [] };
  client.on('serverInfo', (i) => (got.info = i));
  client.on('status', (s) => got.statuses.push(s));
  const decoder = new TextDecoder();
  client.on('message', ({ timestamp, data }) => got.messages.push({ timestamp, value: JSON.parse(decoder.decode(data)) }));
  const advertised = new Promise((resolve) => client.on('advertise', (channels) => { got.channels = channels; resolve(channels); }));
  return { client, got, advertised };
}
const a = foxglove(url);
const channels = await withTimeout(a.advertised, 5000, 'advertise');
check(a.got.info && a.got.info.name === 'cpdip' && Array.isArray(a.got.info.capabilities), `serverInfo from ${a.got.info?.name}`);
const topics = channels.map((c) => c.topic).sort();
check(JSON.stringify(topics) === JSON.stringify(['/cpdip/measurement', '/cpdip/state', '/cpdip/supervisor', '/cpdip/timing']), `advertise: ${topics.join(', ')}`);
check(channels.every((c) => c.encoding === 'json' && c.schemaEncoding === 'jsonschema' && JSON.parse(c.schema).type === 'object'), 'each channel JSON with a JSON Schema');
const stateChannel = channels.find((c) => c.topic === '/cpdip/state');
const b = foxglove(`${url}/?rate=1000`);
const bChannels = await withTimeout(b.advertised, 5000, 'advertise (full rate)');
b.client.subscribe(bChannels.find((c) => c.topic === '/cpdip/state').id);
await sleep(50);
a.client.subscribe(stateChannel.id);  // the run starts now (--live-wait)

// 4. a flood of connections while the run goes on: 40 requests begun and
// never ended, of which the server serves 16 at once and answers the rest
// 503. Each socket waits for its answer or its close (up to 10 s: a loaded
// machine may be slow to give one, and the 16 served get none), so the count
// does not depend on how fast this machine is.
await sleep(800);
const before = a.got.messages.length;
const sockets = await Promise.all(Array.from({ length: 40 }, () => new Promise((resolve) => {
  const s = net.connect(port, '127.0.0.1');
  let data = '';
  const timer = setTimeout(() => resolve({ s, data }), 10000);
  s.on('data', (d) => { data += d; if (/503/.test(data)) { clearTimeout(timer); resolve({ s, data }); } });
  s.on('connect', () => s.write('GET / HTTP/1.1\r\nHost: x\r\n\r\n'.slice(0, 10)));  // a request begun, never ended
  s.on('error', () => { clearTimeout(timer); resolve({ s, data: 'error' }); });
  s.on('close', () => { clearTimeout(timer); resolve({ s, data }); });
})));
const refusedNow = sockets.filter((x) => /503/.test(x.data)).length;
check(refusedNow >= 20, `a flood of 40 half-open connections: ${refusedNow} answered 503 (16 at once are served)`);
// the subscribed client went on receiving through the flood (how many a
// second is this machine's: step 5 checks that none went missing)
const during = a.got.messages.length - before;
check(during > 0, `the subscribed client kept receiving during the flood: ${during} messages`);
for (const x of sockets) x.s.destroy();

const code = await withTimeout(exited, 60000, 'simulate to end');
check(code === 0, `simulate --live exit ${code}`);
const summary = JSON.parse(run.stdout || '{}');
const live = summary.live || {};
console.log('live counters:', JSON.stringify(live));
for (const k of ['bad_json', 'unknown_op', 'bad_channel', 'unsupported_op', 'binary_refused', 'oversized', 'bad_handshake']) {
  check(live[k] >= 1, `counted: ${k} = ${live[k]}`);
}
check(live.refused >= 20, `counted: refused = ${live.refused}`);

// 5. the messages against trajectory.csv
const lines = fs.readFileSync(path.join(out, 'live', 'trajectory.csv'), 'utf8').trim().split('\n');
const header = lines[0].split(',');
const rows = lines.slice(1).map((l) => l.split(',').map(Number));
const col = Object.fromEntries(header.map((h, i) => [h, i]));
for (const [name, got, every] of [['50 Hz', a.got, 20], ['1000 Hz', b.got, 1]]) {
  const m = got.messages;
  const dropped = every === 1 ? (live.dropped_slow || 0) : 0;
  check(m.length + dropped >= (every === 1 ? 2000 : 100), `${name}: ${m.length} state messages${dropped ? ` (and ${dropped} dropped for a slow client)` : ''}`);
  let increasing = true, equal = true, whole = true, spaced = true, first = null;
  for (let i = 0; i < m.length; i++) {
    const v = m[i].value;
    if (i > 0 && !(m[i].timestamp > m[i - 1].timestamp)) increasing = false;
    const k = Math.round(v.t / 1e-3);
    if (k % every !== 0) whole = false;
    if (i > 0 && Math.round(m[i].value.t / 1e-3) - Math.round(m[i - 1].value.t / 1e-3) !== every) spaced = false;
    const row = rows[k];
    if (!row || Math.abs(row[col.t] - v.t) > 5e-7 ||
        ['x', 'th1', 'th2', 'xd', 'th1d', 'th2d', 'u'].some((c) => row[col[c]] !== v[c])) {
      if (equal) console.log('first mismatch', JSON.stringify(v), row && row.slice(0, 8));
      equal = false;
    }
    if (first === null) first = m[i];
    // the timestamp is the sample's own time from the run's start
    const dt = Number(m[i].timestamp - first.timestamp) * 1e-9 - (v.t - first.value.t);
    if (Math.abs(dt) > 2e-9) increasing = false;
  }
  check(increasing, `${name}: timestamps increase with the samples' own times`);
  check(whole, `${name}: whole samples, every ${every}th period`);
  // a client that cannot keep up loses its oldest queued messages, counted
  // (live.dropped_slow, past 1024 queued: a loaded machine may starve this
  // process for a second); those, and only those, may be missing
  const missing = m.length < 2 ? 0 : Math.round(m[m.length - 1].value.t / 1e-3 / every) - Math.round(m[0].value.t / 1e-3 / every) + 1 - m.length;
  check(spaced || missing <= (live.dropped_slow || 0),
    `${name}: none missing between the first and the last${spaced ? '' : ` but the ${missing} the server dropped for a slow client (dropped_slow ${live.dropped_slow})`}`);
  check(equal, `${name}: every value equals trajectory.csv's at that time`);
}

// 6. the loop is not disturbed: the same run without a live view
const plain = spawnSync(cli, ['simulate', '--preset', 'fig6', '--duration', String(duration), '--out', path.join(out, 'plain')], { encoding: 'utf8' });
check(plain.status === 0, 'the same run without --live');
const same = fs.readFileSync(path.join(out, 'plain', 'trajectory.csv'), 'utf8') === fs.readFileSync(path.join(out, 'live', 'trajectory.csv'), 'utf8');
check(same, 'trajectory.csv with --live equals it without, byte for byte');

// 7. a port in use: a clear error, exit 2
const holder = net.createServer();
await new Promise((r) => holder.listen(0, '127.0.0.1', r));
const busy = holder.address().port;
const taken = spawnSync(cli, ['simulate', '--preset', 'fig6', '--duration', '0.1', '--live', `127.0.0.1:${busy}`], { encoding: 'utf8', timeout: 10000 });
check(taken.status === 2 && new RegExp(`--live 127\\.0\\.0\\.1:${busy}: cannot listen there`).test(taken.stderr), `a port in use: exit ${taken.status}, "${taken.stderr.trim()}"`);
holder.close();
const badAddr = spawnSync(cli, ['simulate', '--live', 'nowhere.invalid:x'], { encoding: 'utf8', timeout: 10000 });
check(badAddr.status === 2 && /--live/.test(badAddr.stderr), `a bad --live address: exit ${badAddr.status}, "${badAddr.stderr.trim()}"`);

a.client.close();
b.client.close();
finish();
