// A measurement, not a test: the loop's wake-up latency and compute time
// (cpdip run --plant sim, real time) without a live view, then with --live
// and four Foxglove clients subscribed to all four channels at the full
// 1 kHz, alternately, ROUNDS times each. Prints the figures and their ratio.
//
//   CPDIP_CLI=build/apps/cpdip/cpdip node web/test/live_latency.mjs [SECONDS] [ROUNDS]
import wsProtocol from '@foxglove/ws-protocol';  // CommonJS: its default export
import WebSocket from 'ws';

const { FoxgloveClient } = wsProtocol;
import { spawn } from 'node:child_process';

const cli = process.env.CPDIP_CLI;
const seconds = Number(process.argv[2] || 10), rounds = Number(process.argv[3] || 2);

function run(live) {
  return new Promise((resolve, reject) => {
    const args = ['run', '--preset', 'fig6', '--plant', 'sim', '--duration', String(seconds), '--json'];
    if (live) args.push('--live', '127.0.0.1:0', '--live-wait', '20');
    const p = spawn(cli, args, { stdio: ['ignore', 'pipe', 'pipe'] });
    let out = '', err = '';
    const clients = [];
    p.stdout.on('data', (d) => (out += d));
    p.stderr.on('data', (d) => {
      err += d;
      const m = /live: http:\/\/127\.0\.0\.1:(\d+)\//.exec(err);
      if (m && clients.length === 0) {
        for (let i = 0; i < 4; i++) {
          const c = new FoxgloveClient({ ws: new WebSocket(`ws://127.0.0.1:${m[1]}/?rate=1000`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
          c.messages = 0;
          c.on('advertise', (ch) => ch.forEach((x) => c.subscribe(x.id)));
          c.on('message', () => c.messages++);
          clients.push(c);
        }
      }
    });
    p.on('exit', (code) => {
      clients.forEach((c) => c.close());
      if (code !== 0) return reject(new Error(`exit ${code}: ${err}`));
      const j = JSON.parse(out);
      resolve({ latency: j.latency_us, compute: j.compute_us, messages: clients.map((c) => c.messages), sent: j.live?.messages_sent, dropped: j.live?.dropped_slow });
    });
  });
}

const rows = [];
for (let r = 0; r < rounds; r++) {
  for (const live of [false, true]) {
    const x = await run(live);
    rows.push({ live, ...x });
    console.log(`${live ? 'live, 4 clients' : 'no live view   '}: latency p50 ${x.latency.p50} p99 ${x.latency.p99} max ${x.latency.max} us; compute p99 ${x.compute.p99} us${live ? `; messages per client ${x.messages.join(', ')}; dropped ${x.dropped}` : ''}`);
  }
}
const med = (a) => a.sort((p, q) => p - q)[Math.floor(a.length / 2)];
const p99 = (live) => med(rows.filter((r) => r.live === live).map((r) => r.latency.p99));
console.log(`median p99 latency: ${p99(false)} us without, ${p99(true)} us with four clients; ratio ${(p99(true) / p99(false)).toFixed(2)}`);
