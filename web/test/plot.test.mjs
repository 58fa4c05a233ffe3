// `cpdip plot` and `cpdip simulate --out` as users meet them: the SVG parses
// and renders in a real browser (Debian's chromium) with one curve (one
// gnuplot group holding one path) per column, each with as many vertices as
// the min/max decimation of the CSV keeps (decimate.mjs, from the
// description); the PNG decodes (pngjs) and shows each curve's colour; an
// exported runtime log plots; bad input exits 2 naming what was wrong.
//
// env: CPDIP_CLI, OUT (a scratch folder), CHROMIUM (default /usr/bin/chromium)
import { PNG } from 'pngjs';
import { spawnSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import { decimate } from './decimate.mjs';
import { setup, launchChromium } from './harness.mjs';

const { cli, out, check, finish } = setup('plot-test');
const cpdip = (...args) => spawnSync(cli, args, { encoding: 'utf8', timeout: 120000 });

function readCsv(file) {
  const lines = fs.readFileSync(file, 'utf8').trim().split('\n');
  const header = lines[0].split(',');
  const cols = Object.fromEntries(header.map((h) => [h, []]));
  for (const line of lines.slice(1)) line.split(',').forEach((v, i) => cols[header[i]].push(v === '' ? NaN : parseFloat(v)));
  return cols;
}

const browser = await launchChromium();
const tab = await browser.newPage();

// the curves of an SVG figure, as the browser parsed it
async function svgCurves(file) {
  const errors = [];
  tab.removeAllListeners('pageerror');
  tab.on('pageerror', (e) => errors.push(e.message));
  await tab.goto(pathToFileURL(file).href);
  return tab.evaluate(() => {
    const root = document.documentElement;
    const groups = [...document.querySelectorAll('g[id^="gnuplot_plot_"]')];
    return {
      root: root.nodeName, parserError: document.getElementsByTagName('parsererror').length,
      width: root.getBoundingClientRect().width,
      curves: groups.map((g) => {
        const paths = [...g.querySelectorAll('path')];
        const d = paths.map((p) => p.getAttribute('d')).join(' ');
        // gnuplot draws the key's sample first ("M.. L.."), then the curve
        const vertices = (d.match(/[ML]\s*[-\d.]+,[-\d.]+/g) || []).length - 2;
        const xs = (d.match(/[ML]\s*([-\d.]+),/g) || []).slice(2).map((m) => parseFloat(m.slice(1)));
        return { id: g.id, title: g.querySelector('text')?.textContent, paths: paths.length, vertices,
                 stroke: paths[0]?.getAttribute('stroke'), first: xs[0], last: xs[xs.length - 1] };
      }),
    };
  });
}

function checkSvg(file, csvFile, columns, what) {
  return svgCurves(file).then((s) => {
    check(s.root === 'svg' && s.parserError === 0 && s.width > 100, `${what}: parses and renders as SVG (${Math.round(s.width)} px wide)`);
    check(s.curves.length === columns.length, `${what}: ${s.curves.length} curves for ${columns.length} columns`);
    const cols = readCsv(csvFile);
    const rows = cols.t.map((_, i) => i).filter((i) => columns.every((c) => Number.isFinite(cols[c][i])));
    const keep = decimate(rows.map((i) => cols.t[i]), columns.map((c) => rows.map((i) => cols[c][i])), 1000);
    s.curves.forEach((c, k) => {
      check(c.paths === 1 && c.title && c.title.startsWith(columns[k]),
        `${what}: curve ${k + 1} is one path titled ${c.title} (column ${columns[k]})`);
      check(c.vertices === keep.length, `${what}: ${columns[k]} has ${c.vertices} vertices, the decimated CSV ${keep.length} rows (of ${rows.length})`);
      check(c.first < c.last, `${what}: ${columns[k]} runs left to right`);
    });
    return s;
  });
}

// 1. simulate --out writes trajectory.svg beside trajectory.csv
const sim = path.join(out, 'fig6');
let r = cpdip('simulate', '--preset', 'fig6', '--duration', '5', '--out', sim);
check(r.status === 0 && fs.existsSync(path.join(sim, 'trajectory.svg')), `simulate --out wrote trajectory.svg (${r.stderr.trim()})`);
const svgOfSim = await checkSvg(path.join(sim, 'trajectory.svg'), path.join(sim, 'trajectory.csv'), ['x', 'th1', 'th2', 'u'], 'simulate --out');

// 2. cpdip plot: SVG with chosen columns, and PNG
r = cpdip('plot', path.join(sim, 'trajectory.csv'), '--out', path.join(out, 'est.svg'), '--columns', 'x_est,th1_est,th2_est', '--json');
check(r.status === 0, `plot --columns exit 0 (${r.stderr.trim()})`);
const info = JSON.parse(r.stdout || '{}');
check(JSON.stringify(info.columns) === JSON.stringify(['x_est', 'th1_est', 'th2_est']) && info.panels.length === 2,
  `plot --json: columns ${info.columns}, panels ${info.panels} (m, rad)`);
await checkSvg(path.join(out, 'est.svg'), path.join(sim, 'trajectory.csv'), ['x_est', 'th1_est', 'th2_est'], 'plot --columns');

r = cpdip('plot', path.join(sim, 'trajectory.csv'), '--out', path.join(out, 'fig6.png'));
check(r.status === 0, `plot --out fig6.png exit 0 (${r.stderr.trim()})`);
const png = PNG.sync.read(fs.readFileSync(path.join(out, 'fig6.png')));
check(png.width >= 900 && png.height >= 600, `PNG decodes: ${png.width}x${png.height}`);
// each curve's stroke colour from the SVG of the same columns, counted in the raster
for (const c of svgOfSim.curves) {
  const m = /rgb\(\s*(\d+),\s*(\d+),\s*(\d+)\)/.exec(c.stroke || '');
  let n = 0;
  if (m) {
    const [R, G, B] = m.slice(1).map(Number);
    for (let i = 0; i < png.data.length; i += 4) {
      if (Math.abs(png.data[i] - R) < 24 && Math.abs(png.data[i + 1] - G) < 24 && Math.abs(png.data[i + 2] - B) < 24) n++;
    }
  }
  // a curve across the plot is hundreds of pixels of its colour; the key's
  // sample alone is some 40
  check(n > 200, `PNG shows ${c.title} in ${c.stroke}: ${n} pixels`);
}

// 3. an exported runtime log plots (its extra columns, empty cells and all)
const log = path.join(out, 'run.log');
r = cpdip('run', '--preset', 'fig6', '--plant', 'sim', '--duration', '1', '--no-rt', '--log', log);
check(r.status === 0, `run --log exit 0 (${r.stderr.trim()})`);
r = cpdip('log', 'export', log, '--csv', path.join(out, 'run.csv'));
check(r.status === 0, `log export exit 0 (${r.stderr.trim()})`);
r = cpdip('plot', path.join(out, 'run.csv'), '--columns', 'u,latency_us,compute_us', '--out', path.join(out, 'run.svg'));
check(r.status === 0, `plot of an exported log exit 0 (${r.stderr.trim()})`);
await checkSvg(path.join(out, 'run.svg'), path.join(out, 'run.csv'), ['u', 'latency_us', 'compute_us'], 'exported log');

// 4. bad input: exit 2 and a message naming the problem
fs.writeFileSync(path.join(out, 'bad.csv'), 't,x\n0,1\n0.001,oops\n');
const bad = [
  [['plot', path.join(sim, 'trajectory.csv'), '--columns', 'nope'], /no column 'nope'.*th1/],
  [['plot', path.join(sim, 'trajectory.csv'), '--out', path.join(out, 'f.pdf')], /expected a file name ending \.svg or \.png/],
  [['plot', path.join(out, 'bad.csv')], /bad\.csv:3: column 'x': 'oops' is not a finite number/],
  [['plot', path.join(out, 'missing.csv')], /missing\.csv: cannot open/],
  [['plot', path.join(sim, 'trajectory.csv'), '--columns', 'x,,u'], /an empty column name/],
];
for (const [args, re] of bad) {
  const b = cpdip(...args);
  check(b.status === 2 && re.test(b.stderr), `${args.slice(1).map((a) => path.basename(a)).join(' ')}: exit ${b.status}, "${b.stderr.trim()}"`);
}

await browser.close();
finish();
