// The live page in headless Chromium against `cpdip run --plant sim --live`:
// it loads with no console error, the animation moves, the stop button with
// a wrong token changes nothing (403, the run goes on), with the printed
// token it ends the run (exit 0, stopped_by "page"). A screenshot goes to
// OUT/live.png.
//
// env: CPDIP_CLI, OUT (a scratch folder), CHROMIUM (default /usr/bin/chromium)
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { setup, sleep, launchChromium, track } from './harness.mjs';

const { cli, out, check, finish } = setup('live-page-test');

// real time where permitted, and the limits the test needs: it is of the
// page, not of this machine's timing. A loaded machine may stall the loop
// long enough (a virtual CPU descheduled, at SCHED_FIFO too) for the
// simulated links to fall on a held command: without a trip on the angle
// window or the cart's travel, and none on overruns, nothing but the page's
// stop ends the run (or its 120 s), whatever the machine does
const scenario = path.join(out, 'page.toml');
fs.writeFileSync(scenario, [
  'preset = "fig6"',
  '[supervisor]',
  'cart_travel = inf',
  'angle_window_deg = inf',
  ''].join('\n'));
const proc = spawn(cli, ['run', scenario, '--plant', 'sim', '--duration', '120',
  '--max-overruns', '1000000000', '--live', '127.0.0.1:0', '--json'], { stdio: ['ignore', 'pipe', 'pipe'] });
// (on any failure the harness prints how the run ended: its exit, its trip, its stderr)
const run = track(proc, 'cpdip run --live');
const exited = run.exited;
const { port, token } = await Promise.race([
  new Promise((resolve) => proc.stderr.on('data', () => {
    const m = /live: http:\/\/127\.0\.0\.1:(\d+)\/ \(Foxglove: ws:\/\/127\.0\.0\.1:\d+\) token ([0-9a-f]{32})/.exec(run.stderr);
    if (m) resolve({ port: Number(m[1]), token: m[2] });
  })),
  sleep(20000).then(() => { throw new Error('no live address'); }),
]);
check(port > 0 && token.length === 32, `run --live serves on ${port} with a 128-bit token`);

const browser = await launchChromium();
const tab = await browser.newPage({ viewport: { width: 1100, height: 1000 } });
const consoleErrors = [];
tab.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') consoleErrors.push(m.text()); });
tab.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
await tab.goto(`http://127.0.0.1:${port}/`);
await tab.waitForFunction(() => window.cpdipLive && window.cpdipLive.connected && (window.cpdipLive.counts['/cpdip/state'] || 0) > 10, null, { timeout: 60000 });
const s0 = await tab.evaluate(() => ({ frames: window.cpdipLive.frames, t: window.cpdipLive.state.t, scene: window.cpdipLive.scene }));
// the animation moves: ten frames more and half a second of the run later
// (waited for, up to 30 s: how soon is this machine's business)
await tab.waitForFunction(([f, t]) => window.cpdipLive.frames > f + 10 && window.cpdipLive.state.t > t + 0.5,
  [s0.frames, s0.t], { timeout: 30000 }).catch(() => {});
const s1 = await tab.evaluate(() => ({ frames: window.cpdipLive.frames, t: window.cpdipLive.state.t, scene: window.cpdipLive.scene,
  counts: window.cpdipLive.counts, supervisor: window.cpdipLive.supervisor, errors: window.cpdipLive.errors }));
check(consoleErrors.length === 0, `the page loaded with no console error or warning (${consoleErrors.join('; ')})`);
check(s1.frames > s0.frames + 10 && s1.t > s0.t + 0.5, `the animation moves: ${s1.frames - s0.frames} frames, t ${s0.t.toFixed(3)} -> ${s1.t.toFixed(3)} s`);
check(['/cpdip/state', '/cpdip/measurement', '/cpdip/supervisor', '/cpdip/timing'].every((t) => s1.counts[t] > 0), `all four channels arrive: ${JSON.stringify(s1.counts)}`);
check(s1.supervisor && s1.supervisor.state === 'running', `the supervisor shows ${s1.supervisor?.state}`);
check(s1.errors.length === 0, `no status error reached the page (${s1.errors.join('; ')})`);
await tab.screenshot({ path: path.join(out, 'live.png'), fullPage: true });

// the stop button without the token: nothing happens
check(await tab.isVisible('#stop'), 'a run offers the stop button');
await tab.fill('#token', 'not-the-token');
await tab.click('#stop');
await tab.waitForFunction(() => window.cpdipLive.stop !== null, null, { timeout: 30000 });
const refused = await tab.evaluate(() => window.cpdipLive.stop);
// the run goes on: its time moves past where it was (waited for, up to 30 s)
await tab.waitForFunction((t) => window.cpdipLive.state.t > t + 0.2, s1.t, { timeout: 30000 }).catch(() => {});
const still = await tab.evaluate(() => ({ t: window.cpdipLive.state.t, connected: window.cpdipLive.connected }));
check(refused.status === 403 && run.code === null && still.connected && still.t > s1.t,
  `a wrong token: ${refused.status} "${refused.text}", the run goes on (t = ${still.t.toFixed(2)} s)`);

// with the token: the run ends
await tab.evaluate(() => (window.cpdipLive.stop = null));
await tab.fill('#token', token);
await tab.click('#stop');
await tab.waitForFunction(() => window.cpdipLive.stop !== null, null, { timeout: 30000 });
const accepted = await tab.evaluate(() => window.cpdipLive.stop);
check(accepted.status === 200, `the token: ${accepted.status} "${accepted.text}"`);
const code = await Promise.race([exited, sleep(30000).then(() => 'still running')]);
check(code === 0, `the run ended: exit ${code}`);
const summary = JSON.parse(run.stdout || '{}');
check(summary.stopped_by === 'page' && summary.live && summary.live.stop_refused >= 1 && summary.live.stop_accepted === 1,
  `stopped_by ${summary.stopped_by}, stop refused ${summary.live?.stop_refused}, accepted ${summary.live?.stop_accepted}`);
check(summary.cycles < 120000, `it ended before its 120 s: ${summary.cycles} cycles`);
await tab.waitForFunction(() => window.cpdipLive.closed, null, { timeout: 30000 }).catch(() => {});
check(await tab.evaluate(() => window.cpdipLive.closed), 'the page says the run has ended');

await browser.close();
if (run.code === null) proc.kill('SIGKILL');
finish(`screenshot ${path.join(out, 'live.png')}`);
