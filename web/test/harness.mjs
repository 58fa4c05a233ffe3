// What every web test shares: the program and a fresh scratch folder from
// the environment (CPDIP_CLI, OUT), checks that print and are counted, the
// closing verdict, and Debian's chromium launched the way this machine
// allows (headless, no sandbox as root, no background network).
import fs from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';

// the processes a test started (track()), told on a failure how each ended
// and killed if still running, so that none outlives the test (a real-time
// run left behind would hold its core through the next test)
const runs = [];

// what a tracked run said: its exit, why it stopped (the summary's JSON when
// it printed one), and the end of its stderr
function describeRun(r) {
  let why = '';
  try {
    const j = JSON.parse(r.stdout);
    why = ` stopped_by ${j.stopped_by}${j.tripped ? `, tripped: ${j.trip_reason} (${j.trip_detail})` : ''}` +
      `${j.cycles !== undefined ? `, ${j.cycles} cycles, overruns ${j.overruns}, skipped ${j.skipped}` : ''}` +
      `${j.realtime ? `, realtime ${JSON.stringify(j.realtime)}` : ''}${j.fell ? `, fell: ${j.fell_reason}` : ''}`;
  } catch {
    why = r.stdout ? ` stdout: ${r.stdout.slice(-2000)}` : ' (no output yet)';
  }
  return `${r.label}: ${r.code === null ? 'still running' : `exit ${r.code}${r.signal ? ` (${r.signal})` : ''}`};${why}\n  its stderr: ${r.stderr.slice(-2000)}`;
}

function endRuns() {
  for (const r of runs) {
    console.log(`the run ${describeRun(r)}`);
    if (r.code === null && r.signal === null) r.proc.kill('SIGKILL');
  }
}

// a failure outside the checks (a timeout, a page that never loads) says how
// every run ended too, then fails the test
for (const event of ['uncaughtException', 'unhandledRejection']) {
  process.on(event, (e) => {
    console.log(`FAIL ${e && e.stack ? e.stack : e}`);
    endRuns();
    process.exit(1);
  });
}

// a spawned process watched: its stdout, stderr and end
export function track(proc, label) {
  const r = { proc, label, stdout: '', stderr: '', code: null, signal: null };
  proc.stdout?.on('data', (d) => (r.stdout += d));
  proc.stderr?.on('data', (d) => (r.stderr += d));
  r.exited = new Promise((resolve) => proc.on('exit', (code, signal) => {
    r.code = code;
    r.signal = signal;
    resolve(code);
  }));
  runs.push(r);
  return r;
}

export function setup(defaultOut) {
  const cli = process.env.CPDIP_CLI;
  assert.ok(cli, 'set CPDIP_CLI to the cpdip program');
  const out = path.resolve(process.env.OUT || defaultOut);
  fs.rmSync(out, { recursive: true, force: true });
  fs.mkdirSync(out, { recursive: true });
  const failures = [];
  const check = (ok, what) => {
    if (!ok) failures.push(what);
    console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  };
  // prints the verdict and exits: 1 if any check failed, with how every
  // tracked run ended
  const finish = (note = '') => {
    if (failures.length) {
      console.log(`\n${failures.length} check(s) failed:\n  ${failures.join('\n  ')}`);
      endRuns();
      process.exit(1);
    }
    for (const r of runs) if (r.code === null && r.signal === null) r.proc.kill('SIGKILL');
    console.log(`\nall checks passed${note ? `; ${note}` : ''}`);
    process.exit(0);
  };
  return { cli, out, check, finish };
}

export const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
export const withTimeout = (p, ms, what) =>
  Promise.race([p, sleep(ms).then(() => { throw new Error(`timed out: ${what}`); })]);

export async function launchChromium() {
  const { chromium } = await import('playwright-core');
  return chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
           '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  });
}
