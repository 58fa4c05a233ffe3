// The report page in a real browser (Debian's chromium, driven by
// playwright-core): `cpdip report` writes it, the page loads offline with no
// console error and no request, every figure is drawn and non-empty, the
// animation moves when played, and each time-series figure's data equals
// the CSV beside the page after the documented min/max decimation,
// re-implemented here from its description (report.hpp). A screenshot of
// every section goes to OUT/screens/.
//
// env: CPDIP_CLI (the cpdip program), OUT (a scratch folder),
//      CHROMIUM (default /usr/bin/chromium)
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import assert from 'node:assert/strict';
import { decimate } from './decimate.mjs';
import { setup, launchChromium } from './harness.mjs';

const { cli, out, check, finish } = setup('report-test');

// 1. the report, as a user writes it, with a calibration's section: a run
// simulated on a rig whose drive is 0.8 N/V with a 2 ms dead time (the
// built-in rig's controller, a chirp added), its gain and dead time fitted
// back from the built-in rig
const scenario = path.join(out, 'excite.toml'), trueRig = path.join(out, 'true.toml');
fs.mkdirSync(out, { recursive: true });
fs.writeFileSync(scenario, 'preset = "fig6"\nduration = 4.0\n[estimator]\nkind = "kalman"\n' +
  '[excitation]\nkind = "chirp"\namplitude_v = 3.0\nband_hz = [0.5, 2.0]\nstart_s = 0.5\nduration_s = 3.5\n');
{
  const params = spawnSync(cli, ['params'], { encoding: 'utf8' });
  assert.equal(params.status, 0, params.stderr);
  fs.writeFileSync(trueRig, params.stdout.replace('newton_per_volt = 1.0', 'newton_per_volt = 0.8').replace('delay_s = 0.0', 'delay_s = 0.002'));
  const sim = spawnSync(cli, ['simulate', scenario, '--params', trueRig, '--out', path.join(out, 'excited')], { encoding: 'utf8', timeout: 120000 });
  assert.equal(sim.status, 0, `cpdip simulate failed: ${sim.stderr}`);
}
const run = spawnSync(cli, ['report', '--out', out, '--json', '--calibration-csv', path.join(out, 'excited', 'trajectory.csv'),
  '--fit', 'actuator.newton_per_volt,actuator.delay_s', '--max-delay', '4', '--scenario', scenario], { encoding: 'utf8', timeout: 300000 });
assert.equal(run.status, 0, `cpdip report failed: ${run.stderr}`);
const summary = JSON.parse(run.stdout);
const page = path.join(out, 'report.html');
const bytes = fs.statSync(page).size;
check(bytes === summary.bytes, `report.html is ${bytes} bytes, as the command said`);
// the bound: the built-in rig's report under 10 MB
check(bytes < 10e6, `report.html under 10 MB (${(bytes / 1e6).toFixed(2)} MB)`);
const html = fs.readFileSync(page, 'utf8');
check(!/\b(src|href)\s*=\s*["']?(https?:)?\/\//i.test(html), 'no script, style or link refers to another address');

// 2. the page in chromium, offline
const browser = await launchChromium();
const context = await browser.newContext({ viewport: { width: 1200, height: 900 }, offline: true });
const tab = await context.newPage();
const consoleErrors = [];
const requests = [];
tab.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') consoleErrors.push(`${m.type()}: ${m.text()}`); });
tab.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
const url = pathToFileURL(page).href;
tab.on('request', (r) => { if (r.url() !== url && !r.url().startsWith('data:')) requests.push(r.url()); });
const started = Date.now();
await tab.goto(url, { waitUntil: 'load' });
await tab.waitForFunction(() => window.cpdipReport && window.cpdipReport.ready, null, { timeout: 60000 });
const loadMs = Date.now() - started;
const state = await tab.evaluate(() => ({
  errors: window.cpdipReport.errors, drawMs: window.cpdipReport.drawMs,
  sections: window.cpdipReport.sections,
  nav: performance.getEntriesByType('navigation')[0]?.loadEventEnd,
}));
console.log(`load: ${loadMs} ms from goto to every figure drawn (the page's own script: ${state.drawMs.toFixed(0)} ms; load event at ${state.nav?.toFixed(0)} ms)`);
fs.writeFileSync(path.join(out, 'load.json'), JSON.stringify({ bytes, load_ms: loadMs, script_ms: state.drawMs }, null, 1));
check(state.errors.length === 0, `the page built every section (${state.errors.join('; ')})`);
check(consoleErrors.length === 0, `no console error or warning (${consoleErrors.join('; ')})`);
check(requests.length === 0, `no request left the page (${requests.join(', ')})`);

// 3. sections titled with the paper's figure numbers, each shot
const titles = await tab.$$eval('section h2', (hs) => hs.map((h) => h.textContent));
for (const f of ['Fig. 2', 'Fig. 3', 'Fig. 6', 'Fig. 7', 'Fig. 8', 'Fig. 7 (literal)']) {
  check(titles.some((t) => t.startsWith(f)), `a section titled "${f}..."`);
}
for (const want of ['rig', 'fig2', 'poles', 'frequency', 'fig3', 'fig6', 'fig7', 'fig7-literal', 'fig8', 'swingup', 'basin', 'estimators', 'robustness', 'identification', 'calibration', 'animation']) {
  check(state.sections.includes(want), `section ${want} present`);
}
// the calibration's section: its table is the fit's (the command's JSON),
// its ranges' table the scenario's, its charts checked with the rest below
{
  const rows = await tab.$$eval('#calibration-keys tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
  const fitted = summary.calibration.fitted;
  check(rows.length === Object.keys(fitted).length, `the calibration's table has a row per fitted key (${rows.length})`);
  for (const [key, f] of Object.entries(fitted)) {
    const row = rows.find((r) => r[0] === key);
    check(row && Math.abs(parseFloat(row[2]) - f.value) <= 1e-5 * Math.abs(f.value) && row[3].includes(' .. '),
      `calibration ${key}: the page's ${row ? row[2] : '(no row)'} is the fit's ${f.value}`);
  }
  // (the truth the run was made on: the fit's own tests hold it closer)
  check(Math.abs(fitted['actuator.newton_per_volt'].value - 0.8) < 0.03 * 0.8 && fitted['actuator.delay_s'].value === 0.002,
    `the drive fitted back: ${fitted['actuator.newton_per_volt'].value} N/V, ${fitted['actuator.delay_s'].value} s`);
  const ranges = await tab.$$eval('#calibration-ranges tbody tr', (trs) => trs.map((tr) => tr.children[0].textContent));
  check(ranges.join(',') === 'x_mm,th1_deg,th2_deg', `the calibration's ranges table: ${ranges.join(', ')}`);
  // each cell its range and RMS, the note the draws' spread (the command's 8)
  const cells = await tab.$$eval('#calibration-ranges tbody tr', (trs) => trs.map((tr) => tr.children[3].textContent));
  check(cells.length === 3 && cells.every((c) => /RMS [-0-9.]+ \([+-][0-9.]+%\)/.test(c)), `the fitted rig's cells with their RMS: ${cells.join(' | ')}`);
  const spread = await tab.$eval('#calibration-spread', (e) => e.textContent).catch(() => '');
  check(spread.includes('8 rigs drawn from the fit') && !spread.includes('NaN'), `the calibration's spread: ${spread}`);
  // the gains in the loop with the fitted drive's dead time: the run's gain
  // balanced the true rig in the simulation, so its loop there is stable,
  // and so is the gain designed for it
  const loops = await tab.$eval('#calibration-loops', (e) => e.textContent).catch(() => '');
  check(loops.includes('the new gain stable') && loops.includes("the run's stable"), `the loop with the fitted drive: ${loops}`);
  const ids = await tab.evaluate(() => Object.keys(window.cpdipReport.figures));
  for (const ch of ['x', 'th1', 'th2']) {
    for (const id of [`calibration-${ch}`, `calibration-residual-${ch}`]) check(ids.includes(id), `figure ${id} drawn`);
  }
}
// the robustness section's fig6 column: the scores and strips of `cpdip
// robustness --preset fig6`, run here on its own
{
  const rob = spawnSync(cli, ['robustness', '--preset', 'fig6', '--json'], { encoding: 'utf8', timeout: 300000 });
  assert.equal(rob.status, 0, `cpdip robustness failed: ${rob.stderr}`);
  const want = JSON.parse(rob.stdout);
  const cells = await tab.$$eval('section#robustness table tbody tr', (trs) => trs.map((tr) => [...tr.children].map((td) => td.textContent)));
  const heads = await tab.$$eval('section#robustness table thead th', (ths) => ths.map((th) => th.textContent));
  const col = heads.findIndex((h) => h.startsWith('fig6'));
  check(col > 0, `the robustness table has a fig6 column (${heads.join(' | ')})`);
  for (const c of want.criteria) {
    const row = cells.find((r) => r[1] === c.name);
    const strip = c.caught.map((v) => (v === null ? ' ' : v ? '#' : '.')).join('');
    check(row && row[col].endsWith(strip) && Math.abs(parseFloat(row[col]) - c.score) < 5e-4,
      `robustness ${c.name}: the page's fig6 ${row ? row[col] : '(no row)'} is robustness's ${c.score.toFixed(3)} ${strip}`);
  }
  const overall = cells.find((r) => r[1] === 'overall');
  check(overall && Math.abs(parseFloat(overall[col]) - want.overall) < 5e-4, `robustness overall: ${overall ? overall[col] : '-'} against ${want.overall}`);
}
fs.mkdirSync(path.join(out, 'screens'), { recursive: true });
for (const id of state.sections) {
  await tab.locator(`section#${id}`).screenshot({ path: path.join(out, 'screens', `${id}.png`) });
}

// 4. every figure present and non-empty: drawn pixels, not a blank canvas
const figures = await tab.evaluate(() => {
  const out = [];
  for (const f of document.querySelectorAll('[data-figure]')) {
    const id = f.getAttribute('data-figure');
    const rec = window.cpdipReport.figures[id];
    let inked = 0;
    const canvas = f.querySelector('canvas');
    if (canvas) {
      const ctx = canvas.getContext('2d');
      const img = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
      // pixels in colour: the curves and markers (axes, grid, and the
      // reference lines are grey or black)
      for (let i = 0; i < img.length; i += 4) {
        const hi = Math.max(img[i], img[i + 1], img[i + 2]), lo = Math.min(img[i], img[i + 1], img[i + 2]);
        if (img[i + 3] > 0 && hi - lo > 40) inked++;
      }
    } else {
      inked = f.querySelectorAll('svg line, svg path, svg rect, svg circle').length;
    }
    const box = f.getBoundingClientRect();
    out.push({ id, points: rec ? rec.points : 0, inked, canvas: !!canvas, w: box.width, h: box.height });
  }
  return out;
});
check(figures.length >= 30, `${figures.length} figures on the page`);
for (const f of figures) {
  // a chart: over 50 coloured pixels on its canvas; a drawing: over 5 SVG shapes
  check(f.points > 0 && f.inked > (f.canvas ? 50 : 5) && f.w > 100 && f.h > 80,
    `figure ${f.id}: ${f.points} points, ${f.inked} inked pixels/elements, ${Math.round(f.w)}x${Math.round(f.h)}`);
}
for (const [which, names] of [['paper', ['L1', 'L2', 'L3', 'C1', 'C2', 'C3', 'R1', 'R2', 'R3', 'm12', 'm13', 'm23']],
  ['exact', ['L1', 'L2', 'L3', 'C1', 'C2', 'C3', 'R1', 'R2', 'R3', 'R4', 'm12', 'm13', 'm23']]]) {
  // each label's own text (without its hover title)
  const labels = await tab.$$eval(`#fig-circuit-${which} text`, (ts) => ts.map((t) => t.firstChild ? t.firstChild.textContent : ''));
  for (const e of names) {
    check(labels.some((t) => t === e || t.startsWith(e + ' =')), `${which} circuit labels ${e}`);
  }
}
const activeLabels = await tab.$$eval('#fig-circuit-exact text.active', (ts) => ts.map((t) => t.firstChild.textContent));
check(activeLabels.some((t) => t.startsWith('C2')) && activeLabels.some((t) => t.startsWith('C3')),
  `the exact circuit marks its negative C2 and C3 active (${activeLabels.join(', ')})`);
const paperActive = await tab.$$eval('#fig-circuit-paper text.active', (ts) => ts.length);
check(paperActive === 0, "the paper's circuit (all elements positive) marks none active");

// 5. the animation moves when played, stops when paused, follows the slider
const frame0 = await tab.evaluate(() => window.cpdipReport.animation.frame);
await tab.click('#anim-play');
// (waited for, up to 30 s: how soon the next frames come is the machine's)
await tab.waitForFunction((f) => window.cpdipReport.animation.frame > f, frame0, { timeout: 30000 }).catch(() => {});
const playing = await tab.evaluate(() => ({ ...window.cpdipReport.animation }));
check(playing.frame > frame0 && playing.playing, `played: frame ${frame0} -> ${playing.frame}`);
await tab.click('#anim-play');
const paused = await tab.evaluate(() => window.cpdipReport.animation.frame);
await tab.waitForTimeout(300);
const still = await tab.evaluate(() => ({ ...window.cpdipReport.animation }));
check(paused === still.frame && !still.playing, `paused: stays at frame ${still.frame}`);
await tab.$eval('#anim-time', (e) => { e.value = '500'; e.dispatchEvent(new Event('input')); });
const moved = await tab.evaluate(() => ({ ...window.cpdipReport.animation }));
const half = Math.round(0.5 * (moved.frames - 1));
check(moved.frame === half && moved.cartX !== still.cartX, `slider at half: frame ${moved.frame} of ${moved.frames} (${moved.run}), t = ${moved.time} s`);
await tab.selectOption('#anim-run', { index: 0 });
const other = await tab.evaluate(() => ({ ...window.cpdipReport.animation }));
check(other.frame === 0 && other.run !== moved.run, `another trajectory chosen: ${other.run}`);
check(consoleErrors.length === 0, `still no console error after the animation (${consoleErrors.join('; ')})`);

// the bands' legends: the paper's measured range where it has one (Fig 6),
// the rail's ends on the swing-up (the paper has no swing-up)
const legends = await tab.evaluate(() => Object.fromEntries(Object.entries(window.cpdipReport.figures)
  .filter(([, f]) => f.kind === 'time').map(([id, f]) => [id, f.chart.series.map((s) => s.label)])));
check(legends['fig6-x'].includes('paper, measured (max)'), `fig6's band: ${legends['fig6-x'].join(', ')}`);
check(!legends['swingup-x'].some((l) => l.includes('paper')) && legends['swingup-x'].includes("rail's end (+)"),
  `the swing-up's band: ${legends['swingup-x'].join(', ')}`);

// 6. data read back equals the CSV after the documented decimation
const sources = await tab.evaluate(() => {
  const out = [];
  for (const [id, f] of Object.entries(window.cpdipReport.figures)) {
    if (f.kind !== 'time') continue;
    // the chart's own data: x and each series, as uPlot holds them
    const d = f.chart.data;
    f.sources.forEach((s, i) => out.push({ id, csv: s.csv, column: s.column, scale: s.scale, t: s.t, y: s.y,
      plottedT: d[0].filter((_, k) => d[i + 1][k] != null), plottedY: d[i + 1].filter((v) => v != null) }));
  }
  return out;
});
const csvCache = new Map();
function readCsv(name) {
  if (!csvCache.has(name)) {
    const lines = fs.readFileSync(path.join(out, name), 'utf8').trim().split('\n');
    const header = lines[0].split(',');
    const cols = Object.fromEntries(header.map((h) => [h, []]));
    for (const line of lines.slice(1)) line.split(',').forEach((v, i) => cols[header[i]].push(parseFloat(v)));
    csvCache.set(name, cols);
  }
  return csvCache.get(name);
}
const plottedColumns = new Map();
for (const s of sources) plottedColumns.set(s.csv, [...new Set([...(plottedColumns.get(s.csv) || []), s.column])]);
const buckets = summary.decimation.buckets;
for (const s of sources) {
  const cols = readCsv(s.csv);
  const keep = decimate(cols.t, plottedColumns.get(s.csv).map((c) => cols[c]), buckets);
  const t = keep.map((i) => cols.t[i]);
  const y = keep.map((i) => cols[s.column][i]);
  const same = t.length === s.t.length && t.every((v, i) => v === s.t[i]) && y.every((v, i) => v === s.y[i]);
  // the chart holds y times the display scale (mm, deg): the same product here
  const scaled = s.plottedY.length === y.length && y.every((v, i) => v * s.scale === s.plottedY[i]) &&
    s.plottedT.every((v, i) => v === t[i]);
  check(same && scaled, `figure ${s.id}: ${s.column} of ${s.csv}: ${s.t.length} points of ${cols.t.length} rows equal the decimated CSV`);
  // the decimation keeps every peak: the plotted extremes are the CSV's
  const max = (a) => a.reduce((m, v) => Math.max(m, v), -Infinity), min = (a) => a.reduce((m, v) => Math.min(m, v), Infinity);
  check(max(s.y) === max(cols[s.column]) && min(s.y) === min(cols[s.column]), `figure ${s.id}: ${s.column}'s extremes kept`);
}

await browser.close();
finish(`screenshots in ${path.join(out, 'screens')}`);
