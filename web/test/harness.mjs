// What every web test shares: the program and a fresh scratch folder from
// the environment (CPDIP_CLI, OUT), checks that print and are counted, the
// closing verdict, and Debian's chromium launched the way this machine
// allows (headless, no sandbox as root, no background network).
import fs from 'node:fs';
import path from 'node:path';
import assert from 'node:assert/strict';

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
  // prints the verdict and exits: 1 if any check failed
  const finish = (note = '') => {
    if (failures.length) {
      console.log(`\n${failures.length} check(s) failed:\n  ${failures.join('\n  ')}`);
      process.exit(1);
    }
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
