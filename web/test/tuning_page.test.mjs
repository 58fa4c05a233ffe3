// The live page's tuning panel in headless Chromium against `cpdip run
// --live` on the simulated rig: the panel shows the parameters in force,
// sets the cart's reference (the cart then moves by that distance, within
// one count of its encoder, 0.05 m / 4096 = 12.2 um), and a gain of 0 is
// refused with its reason shown, nothing applied. The loop is the ideal one
// (the exact state, no rounding): the paper's loop behind the encoders hunts
// by a few mm about its rest (docs/tuning.md), which no count could bound.
// A screenshot goes to OUT/tuning.png.
//
// env: CPDIP_CLI, OUT (a scratch folder), CHROMIUM (default /usr/bin/chromium)
import { spawn, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { setup, sleep, launchChromium, track } from './harness.mjs';

const { cli, out, check, finish } = setup('tuning-page-test');

// no trip on overruns: a loaded machine's stall leaves the rig moving on a
// held command, which the ideal loop then catches, and the test is of the
// page (the move is judged on the log's true state)
const scenario = path.join(out, 'tune.toml');
fs.writeFileSync(scenario, ['preset = "fig6"', 'ideal = true', ''].join('\n'));
const log = path.join(out, 'run.log');
const duration = 24;
const proc = spawn(cli, ['run', scenario, '--plant', 'sim', '--duration', String(duration), '--max-overruns', '1000000000',
  '--live', '127.0.0.1:0', '--live-wait', '60', '--log', log, '--json'], { stdio: ['ignore', 'pipe', 'pipe'] });
const run = track(proc, 'cpdip run --live');
const { port, token } = await Promise.race([
  new Promise((resolve) => proc.stderr.on('data', () => {
    const m = /live: http:\/\/127\.0\.0\.1:(\d+)\/ \(Foxglove: ws:\/\/127\.0\.0\.1:\d+\) token ([0-9a-f]{32})/.exec(run.stderr);
    if (m) resolve({ port: Number(m[1]), token: m[2] });
  })),
  sleep(30000).then(() => { throw new Error('no live address'); }),
]);

const browser = await launchChromium();
const tab = await browser.newPage({ viewport: { width: 1100, height: 1100 } });
const consoleErrors = [];
tab.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') consoleErrors.push(m.text()); });
tab.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
await tab.goto(`http://127.0.0.1:${port}/?token=${token}`);
await tab.waitForFunction(() => window.cpdipLive && window.cpdipLive.parameters && !document.getElementById('tune').hidden,
  null, { timeout: 60000 });
const shown = await tab.evaluate(() => ({ k0: document.getElementById('k0').value, xref: document.getElementById('xref').value }));
check(Math.abs(Number(shown.k0) - 31.6228) < 1e-9 && Number(shown.xref) === 0, `the panel shows the gain and reference in force: K_x ${shown.k0}, x_ref ${shown.xref}`);

// the rig settles from its lifted start, then the reference moves 10 cm
await tab.waitForFunction(() => (window.cpdipLive.state?.t || 0) > 6, null, { timeout: 60000 });
await tab.fill('#xref', '0.1');
await tab.click('#apply');
await tab.waitForFunction(() => window.cpdipLive.tune, null, { timeout: 20000 });
const accepted = await tab.evaluate(() => ({ tune: window.cpdipLive.tune, text: document.getElementById('tune-result').textContent }));
check(accepted.tune.accepted === true && /accepted/.test(accepted.text), `the reference is accepted: "${accepted.text}"`);

// a gain of 0 (no feedback: the upright rig falls) is refused with its reason
await tab.evaluate(() => { window.cpdipLive.tune = null; });
for (let i = 0; i < 6; i++) await tab.fill(`#k${i}`, '0');
await tab.click('#apply');
await tab.waitForFunction(() => window.cpdipLive.tune, null, { timeout: 20000 });
const refused = await tab.evaluate(() => ({ tune: window.cpdipLive.tune, text: document.getElementById('tune-result').textContent,
  k0: document.getElementById('k0').value }));
check(refused.tune.accepted === false && /refused \(unstable\)/.test(refused.text) && /largest \|z\|/.test(refused.text),
  `a gain of 0 is refused and the page says why: "${refused.text}"`);
check(Math.abs(Number(refused.k0) - 31.6228) < 1e-9, `... and shows the gain still in force (${refused.k0})`);
await tab.screenshot({ path: path.join(out, 'tuning.png'), fullPage: true });
check(consoleErrors.length === 0, `no console error or warning (${consoleErrors.join('; ')})`);
await browser.close();

const code = await Promise.race([run.exited, sleep((duration + 60) * 1000).then(() => 'timeout')]);
check(code === 0, `the run ends at its duration (exit ${code})`);

// the move, from the log: the true x before the change against its end
const exp = spawnSync(cli, ['log', 'export', log, '--csv', path.join(out, 'run.csv')], { encoding: 'utf8' });
check(exp.status === 0, `log export: ${exp.stderr.trim()}`);
const [head, ...rows] = fs.readFileSync(path.join(out, 'run.csv'), 'utf8').trim().split('\n');
const col = head.split(',');
const X = col.indexOf('x'), T = col.indexOf('t');
const events = fs.readFileSync(path.join(out, 'run.events.csv'), 'utf8').trim().split('\n').slice(1).map((r) => r.split(','));
const applied = events.find((e) => e[2] === 'param' && e[6] === 'applied');
check(applied && applied[5] === 'page', `the change was the page's: ${applied?.join(',')}`);
const appliedAt = Number(applied?.[0]);
const before = rows.filter((r) => Number(r.split(',')[T]) < appliedAt).map((r) => Number(r.split(',')[X])).at(-1);
const end = Number(rows.at(-1).split(',')[X]);
const count = 0.05 / 4096;
check(Math.abs(end - before - 0.1) < count,
  `the cart moved ${((end - before) * 1e3).toFixed(4)} mm for the 100 mm asked (within one count, ${(count * 1e6).toFixed(1)} um)`);
check(!events.some((e) => e[2] === 'param' && e[6] === 'applied' && e[4] === '/cpdip/controller/K'), 'no gain was applied');
finish();
