#!/usr/bin/env bash
# Issue 15: batch, roa, montecarlo and tune draw a progress bar on stderr when
# it is a terminal (here a pseudo-terminal from util-linux's `script`), and
# nothing extra when it is not or with --json; Ctrl-C (SIGINT) stops them with
# the partial answer marked partial and exit status 130.
#   progress_and_stop.sh CPDIP OUT_DIR
set -euo pipefail
cli=$1 out=$2
mkdir -p "$out"
fail=0
say() { echo "$@"; }
bad() { echo "FAIL: $*"; fail=1; }

mc=(montecarlo --preset fig6 --samples 64 --horizon 1 --uncertainty cart.mass=0.2)
# 1. a terminal: the bar, with done/total, the rate and the time left
script -qfec "$cli ${mc[*]} >$out/tty.out" "$out/tty.log" >/dev/null
if grep -aq "runs/s" "$out/tty.log" && grep -aqE "[0-9]+/[0-9]+ runs" "$out/tty.log" &&
   grep -aq "s left" "$out/tty.log"; then
  say "ok: a terminal shows the bar"
else
  bad "no progress bar on a terminal:"; cat -v "$out/tty.log" | head -5
fi
for cmd in "batch --th1 -0.05:0.05:4 --th2 -0.05:0.05:4 --duration 2" "roa --preset fig3 --ideal --horizon 2" \
           "tune --preset fig6 --budget 2 --ray=0,-0.3,0.5,0,0,0 --horizon 1 --tolerance 0.1"; do
  script -qfec "$cli $cmd >$out/tty2.out" "$out/tty2.log" >/dev/null
  if grep -aq "runs/s" "$out/tty2.log"; then say "ok: ${cmd%% *} shows the bar"; else bad "${cmd%% *}: no bar"; fi
done
# 2. --json on a terminal, and a plain pipe: nothing on stderr
script -qfec "$cli ${mc[*]} --json 2>$out/json.err >$out/json.out" "$out/json.log" >/dev/null
[ -s "$out/json.err" ] && bad "--json wrote to stderr: $(head -c 200 "$out/json.err")" || say "ok: --json: stderr empty"
"$cli" "${mc[@]}" >"$out/pipe.out" 2>"$out/pipe.err"
[ -s "$out/pipe.err" ] && bad "not a terminal, yet stderr: $(head -c 200 "$out/pipe.err")" || say "ok: not a terminal: stderr empty"

# 3. Ctrl-C: a Monte Carlo far too long to end by itself (20 000 rigs of 100 s
# each: minutes on any machine) stopped after 4 s; it ends after the groups
# of runs under way (16 lanes of 100 s: half a second, or seconds under the
# sanitizers; more than two minutes is a failure). Its handler is set before
# the first run; a process not even that far by then (a loaded machine, the
# sanitizers) dies of the signal with no answer on stdout: that is said, and
# the stop tried once more, after 20 s
stop_after() {
  set +e
  "$cli" montecarlo --preset fig6 --samples 20000 --horizon 100 --uncertainty cart.mass=0.2 --json \
    >"$out/stop.json" 2>"$out/stop.err" &
  pid=$!
  sleep "$1"
  kill -INT $pid
  timeout 120 tail --pid=$pid -f /dev/null || { echo "FAIL: still running 120 s after Ctrl-C"; kill -KILL $pid; }
  wait $pid
  code=$?
  set -e
}
stop_after 4
if [ $code = 130 ] && [ ! -s "$out/stop.json" ]; then
  echo "[ RETRY    ] once, because the machine's timing explains the first run's end: the signal came before montecarlo's handler"
  stop_after 20
fi
if [ $code = 130 ]; then say "ok: Ctrl-C: exit 130"; else bad "Ctrl-C: exit $code, expected 130"; fi
if node -e '
  const j = JSON.parse(require("fs").readFileSync(process.argv[1], "utf8"));
  if (j.partial !== true || !(j.ran >= 0) || !(j.ran < 20000)) { console.log(JSON.stringify({partial: j.partial, ran: j.ran})); process.exit(1); }
  console.log(`ok: partial answer: ${j.ran} of ${j.samples} samples, rate ${j.success_rate}`);
' "$out/stop.json" 2>/dev/null || python3 -c '
import json, sys
j = json.load(open(sys.argv[1]))
assert j["partial"] is True and 0 <= j["ran"] < 20000, (j["partial"], j["ran"])
print("ok: partial answer: %d of %d samples" % (j["ran"], j["samples"]))
' "$out/stop.json"; then :; else bad "the stopped answer is not a partial JSON answer"; head -c 300 "$out/stop.json"; fi
grep -q "partial" "$out/stop.err" && say "ok: stderr says it is partial" || bad "stderr does not say partial"
exit $fail
