// The live page of a swing-up (`cpdip simulate --preset swingup --live`) in
// headless Chromium: the scene has room below the rail (a 520-high view),
// the links are drawn hanging below it at the start and above it once
// caught, with no console error. A screenshot goes to OUT/live-swingup.png.
//
// env: CPDIP_CLI, OUT (a scratch folder), CHROMIUM (default /usr/bin/chromium)
import { spawn } from 'node:child_process';
import path from 'node:path';
import { setup, sleep, launchChromium, track } from './harness.mjs';

const { cli, out, check, finish } = setup('live-swingup-test');

// the simulation paced at half real time (18 s for 4 s of plan and 5 s
// after, so that a slow start of the page still sees the first half second); it waits
// (up to 60 s) for the page to subscribe before it starts, so the page sees
// the links hanging
const proc = spawn(cli, ['simulate', '--preset', 'swingup', '--live', '127.0.0.1:0',
  '--live-wait', '60', '--speed', '0.5', '--json'], { stdio: ['ignore', 'pipe', 'pipe'] });
// (what the page drew, frame by frame, is kept by a script of the test's:
// a look at one moment would depend on when this machine gets to it)
// (on any failure the harness prints how the run ended)
const run = track(proc, 'cpdip simulate --live');
const exited = run.exited;
const port = await Promise.race([
  new Promise((resolve) => proc.stderr.on('data', () => {
    const m = /live: http:\/\/127\.0\.0\.1:(\d+)\//.exec(run.stderr);
    if (m) resolve(Number(m[1]));
  })),
  sleep(30000).then(() => { throw new Error('no live address'); }),
]);

const browser = await launchChromium();
const tab = await browser.newPage({ viewport: { width: 1100, height: 1100 } });
await tab.addInitScript(() => {
  window.seen = [];
  const look = () => {
    const L = window.cpdipLive;
    if (L && L.scene && L.state) window.seen.push({ t: L.state.t, tipY: L.scene.tipY });
    requestAnimationFrame(look);
  };
  requestAnimationFrame(look);
});
const consoleErrors = [];
tab.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') consoleErrors.push(m.text()); });
tab.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
await tab.goto(`http://127.0.0.1:${port}/`);
await tab.waitForFunction(() => window.cpdipLive && window.cpdipLive.scene && window.cpdipLive.state, null, { timeout: 60000 });
const viewBox = await tab.$eval('#scene', (e) => e.getAttribute('viewBox'));
check(viewBox === '0 0 800 520', `the scene has room below the rail: viewBox ${viewBox}`);
// the rail's line is drawn at the ground's y + 14 (ground 260): hanging, the
// tip is far below it; caught, far above
await tab.waitForFunction(() => window.cpdipLive.state.t > 7.5, null, { timeout: 60000 }).catch(() => {});
const seen = await tab.evaluate(() => window.seen);
const early = seen.filter((s) => s.t < 0.5), late = seen.filter((s) => s.t > 6.0);
check(early.length > 0 && early.every((s) => s.tipY > 400),
  `before 0.5 s the links hang below the rail: ${early.length} frames, tip y ${early.length ? Math.min(...early.map((s) => s.tipY)).toFixed(0) : '-'} and more`);
check(late.length > 0 && late.every((s) => s.tipY < 100),
  `after 6 s they stand above it: ${late.length} frames, tip y ${late.length ? Math.max(...late.map((s) => s.tipY)).toFixed(0) : '-'} at most`);
check(consoleErrors.length === 0, `no console error or warning (${consoleErrors.join('; ')})`);
await tab.screenshot({ path: path.join(out, 'live-swingup.png'), fullPage: true });
await browser.close();
const code = await Promise.race([exited, sleep(60000).then(() => 'still running')]);
check(code === 0, `the simulation ended: exit ${code}`);
finish(`screenshot ${path.join(out, 'live-swingup.png')}`);
