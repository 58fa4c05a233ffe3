// Tuning a running loop through Foxglove's parameters, with a real client
// (@foxglove/ws-protocol's FoxgloveClient over `ws`): `cpdip run --live`
// against the simulated rig; getParameters lists the set with units; a set
// without the token is refused (a status error, the value in force
// answered); a stable gain change is accepted, an unstable one refused with
// its reason; the log says when each took effect (within 2 periods of its
// acceptance) and the run's commands equal, bit for bit, an offline
// `cpdip simulate --param-at` with the same change in the same period
// (the refused one changes nothing: the commands after it are the
// simulation's too) and, on a loaded machine, the periods the run passed over
// (`--skip-at`, read off the log's cycle numbers); `cpdip param set` without
// the token, with a wrong one, with an unknown name and with malformed values
// exits 2 naming each.
//
// env: CPDIP_CLI, OUT (a scratch folder)
import wsProtocol from '@foxglove/ws-protocol';  // CommonJS: its default export
import WebSocket from 'ws';
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { setup, sleep, withTimeout, track } from './harness.mjs';

const { FoxgloveClient } = wsProtocol;
const { cli, out, check, finish } = setup('tuning-test');

function csv(file) {
  const [head, ...rows] = fs.readFileSync(file, 'utf8').trim().split('\n');
  const names = head.split(',');
  return rows.map((r) => Object.fromEntries(r.split(',').map((v, i) => [names[i], v])));
}

// a Foxglove client on the run's URL, its parameterValues and statuses kept
async function connect(url) {
  const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  const got = { info: null, values: [], statuses: [] };
  client.on('serverInfo', (i) => (got.info = i));
  client.on('status', (s) => got.statuses.push(s));
  client.on('parameterValues', (v) => got.values.push(v));
  await withTimeout(new Promise((resolve) => client.on('open', resolve)), 10000, 'the client opens');
  for (let i = 0; i < 200 && !got.info; i++) await sleep(10);
  return { client, got };
}
// the next parameterValues with `id`
async function answer(got, id) {
  for (let i = 0; i < 500; i++) {
    const v = got.values.find((m) => m.id === id);
    if (v) return v;
    await sleep(10);
  }
  throw new Error(`no parameterValues with id ${id}`);
}
const valueOf = (v, name) => v.parameters.find((p) => p.name === name)?.value;

async function session() {
  const dir = path.join(out, 'run');
  fs.mkdirSync(dir, { recursive: true });
  const log = path.join(dir, 'run.log');
  const duration = 10;
  const proc = spawn(cli, ['run', '--preset', 'fig6', '--duration', String(duration), '--live', '127.0.0.1:0',
    '--live-wait', '30', '--log', log, '--json', '--max-overruns', '1000000'], { stdio: ['ignore', 'pipe', 'pipe'] });
  const run = track(proc, 'cpdip run --live');
  const m = await withTimeout(new Promise((resolve) => {
    proc.stderr.on('data', () => {
      const r = /live: http:\/\/127\.0\.0\.1:(\d+)\/.* token ([0-9a-f]+)/.exec(run.stderr);
      if (r) resolve(r);
    });
  }), 30000, 'the live address and token on stderr');
  const port = Number(m[1]), token = m[2];
  const url = `ws://127.0.0.1:${port}/`;

  // a viewer without the token (it also starts the run: --live-wait)
  const viewer = await connect(url);
  viewer.client.subscribe(1);  // /cpdip/state
  check(viewer.got.info.capabilities.includes('parameters') && viewer.got.info.capabilities.includes('parametersSubscribe'),
    `serverInfo offers ${JSON.stringify(viewer.got.info.capabilities)}`);
  viewer.client.getParameters([], 'all');
  const all = await answer(viewer.got, 'all');
  const names = all.parameters.map((p) => p.name);
  check(names.includes('/cpdip/controller/K') && names.includes('/cpdip/controller/x_ref') &&
    names.includes('/cpdip/test_signal/enabled') && names.includes('/cpdip/test_signal/amplitude_v') &&
    names.includes('/cpdip/limits/slew_v_per_s'), `getParameters lists ${names.length}: ${names.join(' ')}`);
  const K0 = valueOf(all, '/cpdip/controller/K');
  const kParam = all.parameters.find((p) => p.name === '/cpdip/controller/K');
  check(Array.isArray(K0) && K0.length === 6 && kParam.type === 'float64_array' && /V per SI unit/.test(kParam.unit),
    `K: 6 numbers, ${kParam.type}, unit "${kParam.unit}"`);
  check(all.parameters.every((p) => typeof p.unit === 'string'), 'every parameter has its unit');

  // a set without the token: refused, the value in force answered
  viewer.client.setParameters([{ name: '/cpdip/controller/x_ref', value: [0.05, 0, 0, 0, 0, 0] }], 'no-token');
  const refusedAnswer = await answer(viewer.got, 'no-token');
  check(viewer.got.statuses.some((s) => s.level === 2 && /x_ref/.test(s.message) && /token/.test(s.message)),
    `without the token: ${JSON.stringify(viewer.got.statuses.map((s) => s.message))}`);
  check(JSON.stringify(valueOf(refusedAnswer, '/cpdip/controller/x_ref')) === '[0,0,0,0,0,0]',
    `... answered with the value in force ${JSON.stringify(valueOf(refusedAnswer, '/cpdip/controller/x_ref'))}`);

  // cpdip param set: each bad call exits 2 naming the problem, nothing applied
  const param = (...args) => spawnSync(cli, ['param', 'set', '--live', `127.0.0.1:${port}`, ...args], { encoding: 'utf8' });
  for (const [args, says, what] of [
    [['controller/x_ref=0.05,0,0,0,0,0'], /refused \(no token\).*x_ref.*token/, 'without the token'],
    [['--token', 'f00d', 'controller/x_ref=0.05,0,0,0,0,0'], /refused \(wrong token\)/, 'with a wrong token'],
    [['--token', token, 'controller/gain=1'], /refused \(unknown parameter\).*controller\/gain/, 'an unknown name'],
    [['--token', token, 'controller/K=1,2'], /refused \(malformed value\).*expected 6 numbers, got 2/, 'a malformed value (two numbers)'],
    [['--token', token, 'controller/K=1,x,0,0,0,0'], /controller\/K: 'x' is not a number/, 'a malformed value (not a number)'],
  ]) {
    const r = param(...args);
    check(r.status === 2 && says.test(r.stderr), `cpdip param set ${what}: exit ${r.status}, "${r.stderr.trim()}"`);
  }
  const got = spawnSync(cli, ['param', 'get', '--live', `127.0.0.1:${port}`, 'controller/x_ref', '--json'], { encoding: 'utf8' });
  check(got.status === 0 && JSON.stringify(JSON.parse(got.stdout).parameters[0].value) === '[0,0,0,0,0,0]',
    `... and cpdip param get shows nothing applied: ${got.stdout.trim()}`);

  // the operator's client, with the token in the URL
  const op = await connect(`${url}?token=${token}`);
  op.client.subscribeParameterUpdates(['/cpdip/controller/K']);
  viewer.client.subscribeParameterUpdates(['/cpdip/controller/K']);
  await sleep(1500);  // the rig settles first
  const K1 = K0.map((k) => k * 1.1);
  op.client.setParameters([{ name: '/cpdip/controller/K', value: K1 }], 'stable');
  const stable = await answer(op.got, 'stable');
  check(JSON.stringify(valueOf(stable, '/cpdip/controller/K')) === JSON.stringify(K1) && op.got.statuses.length === 0,
    `a stable gain (eq 31 x 1.1) is accepted: ${JSON.stringify(valueOf(stable, '/cpdip/controller/K'))}`);
  for (let i = 0; i < 100 && !viewer.got.values.some((v) => !v.id); i++) await sleep(10);
  check(viewer.got.values.some((v) => !v.id && JSON.stringify(valueOf(v, '/cpdip/controller/K')) === JSON.stringify(K1)),
    'a subscriber of K is told the new value');
  await sleep(1000);
  op.client.setParameters([{ name: '/cpdip/controller/K', value: [0, 0, 0, 0, 0, 0] }], 'unstable');
  const unstable = await answer(op.got, 'unstable');
  const why = op.got.statuses.find((s) => s.level === 2);
  check(why && /\/cpdip\/controller\/K/.test(why.message) && /unstable/.test(why.message),
    `a gain of 0 is refused: "${why?.message}"`);
  check(JSON.stringify(valueOf(unstable, '/cpdip/controller/K')) === JSON.stringify(K1),
    '... answered with the gain still in force');
  const code = await withTimeout(run.exited, (duration + 30) * 1000, 'the run ends');
  op.client.close();
  viewer.client.close();
  check(code === 0, `the run ends at its duration (exit ${code})`);
  const doc = JSON.parse(run.stdout);
  // (refused: the page's two and cpdip param's four; its fifth never left the command)
  check(doc.tuning.accepted === 1 && doc.tuning.refused === 6 && doc.tuning.applied === 1,
    `the run's JSON: accepted ${doc.tuning.accepted}, refused ${doc.tuning.refused}, applied ${doc.tuning.applied}`);

  // the log: when each took effect
  const exp = spawnSync(cli, ['log', 'export', log, '--csv', path.join(dir, 'run.csv')], { encoding: 'utf8' });
  check(exp.status === 0, `log export: ${exp.stdout.trim()} ${exp.stderr.trim()}`);
  const events = csv(path.join(dir, 'run.events.csv')).filter((e) => e.kind === 'param');
  const accepted = events.find((e) => e.verdict === 'accepted');
  const applied = events.find((e) => e.verdict === 'applied');
  const refused = events.filter((e) => e.verdict === 'refused');
  check(accepted && applied && accepted.request === applied.request && refused.length === 6,
    `the log holds the proposals: ${events.map((e) => `${e.cycle} ${e.verdict} ${e.reason} ${e.source}`).join('; ')}`);
  const lag = Number(applied.cycle) - Number(accepted.cycle);
  check(lag >= 0 && lag <= 2, `the change took effect ${lag} period(s) after its acceptance (cycle ${applied.cycle})`);
  check(refused.some((e) => e.reason === 'no token' && e.source === 'foxglove') &&
    refused.some((e) => e.reason === 'no token' && e.source === 'command line') &&
    refused.some((e) => e.reason === 'wrong token') && refused.some((e) => e.reason === 'unknown parameter') &&
    refused.some((e) => e.reason === 'unstable'), 'the refusals are logged with their reasons and sources');
  check(!events.some((e) => e.verdict === 'applied' && e.request !== accepted.request), 'nothing refused was applied');
  const check_ = spawnSync(cli, ['log', 'check', log, '--json'], { encoding: 'utf8' });
  const counts = JSON.parse(check_.stdout).parameter_changes;
  check(counts.accepted === 1 && counts.refused === 6 && counts.applied === 1, `log check counts ${JSON.stringify(counts)}`);

  // the report of the run marks the changes on its time axis (not in the
  // sanitizer build: its fit there takes a minute, and the report's code
  // is the Release build's test; the server's is this one's)
  const sanitized = process.env.CPDIP_SANITIZED === '1';
  const rep = sanitized ? { status: 0, skipped: true, stderr: '' } : spawnSync(cli, ['report', '--calibration', log, '--fit', 'actuator.newton_per_volt', '--basin-grid', '3',
    '--out', path.join(dir, 'report')], { encoding: 'utf8' });
  check(rep.status === 0, `report --calibration: exit ${rep.status} ${rep.stderr.trim().slice(-300)}`);
  if (rep.status === 0 && !rep.skipped) {
    const html = fs.readFileSync(path.join(dir, 'report', 'report.html'), 'utf8');
    const m = /"events":(\[[^\]]*\])/.exec(html);
    const marks = m ? JSON.parse(m[1]) : [];
    const mark = marks.find((e) => e.kind === 'applied');
    check(mark && Math.abs(mark.t - Number(applied.cycle) * 1e-3) < 1e-9 && /controller\/K applied by foxglove/.test(mark.text) &&
      marks.some((e) => e.kind === 'refused' && /unstable/.test(e.text)),
      `the report marks them: ${JSON.stringify(marks)}`);
  }

  // the same change in the same period, offline, with the periods the run
  // passed over (an overrun on a loaded machine: its cycles jump there, and
  // the rig moved on the held command) replayed by --skip-at
  const k = Number(applied.cycle);
  const rows = csv(path.join(dir, 'run.csv'));
  const skipAt = [];
  let gaps = 0;
  for (let i = 1; i < rows.length; i++) {
    const a = Number(rows[i - 1].cycle), b = Number(rows[i].cycle);
    if (b !== a + 1) {
      skipAt.push('--skip-at', `${a}:${b - a - 1}`);
      gaps += b - a - 1;
    }
  }
  // an overrun in the last periods passes over the rest of the run: no jump
  // in the log shows it, but the run's end does
  const last = rows.length > 0 ? Number(rows[rows.length - 1].cycle) : 0;
  const periods = Math.round(duration * 1000);
  if (rows.length > 0 && last + 1 < periods) {
    skipAt.push('--skip-at', `${last}:${periods - last - 1}`);
    gaps += periods - last - 1;
  }
  check(Number(rows[0].cycle) === 0 && gaps === doc.skipped,
    `the log's cycles jump by the run's ${doc.skipped} period(s) passed over, and only there or at the end (${gaps}: ${skipAt.filter((x) => x !== '--skip-at').join(' ')})`);
  const sim = spawnSync(cli, ['simulate', '--preset', 'fig6', '--duration', String(duration), '--out', path.join(dir, 'sim'),
    '--param-at', `${k}:controller/K=${K1.map(String).join(',')}`, ...skipAt], { encoding: 'utf8' });
  check(sim.status === 0, `simulate --param-at ${k}:controller/K=... ${skipAt.join(' ')}: exit ${sim.status} ${sim.stderr.trim()}`);
  const simU = new Map(csv(path.join(dir, 'sim', 'trajectory.csv')).map((r) => [Math.round(Number(r.t) * 1000), r.u]));
  let differ = 0;
  for (const r of rows) if (Number(r.u) !== Number(simU.get(Number(r.cycle)))) differ++;
  check(rows.length === doc.executed && rows.length + doc.skipped === 10000 && rows.length > 0,
    `the log holds every period run: ${rows.length} rows, ${doc.executed} run, ${doc.skipped} passed over`);
  check(differ === 0, `the run's commands are the simulation's with the same change at period ${k}, bit for bit: ${differ} of ${rows.length} differ`);
}

await session();
finish();
