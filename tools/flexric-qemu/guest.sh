#!/bin/bash
# The scenario, run inside the QEMU guest that run.sh boots (chrooted into
# the host's tree, read-only, with a tmpfs /tmp and the writable output share
# at /tmp/out). The guest's kernel has SCTP; the host's need not.
#
#   1. FlexRIC's nearRT-RIC (its plugins from the FlexRIC build),
#   2. `isac gnb --e2-transport sctp --kpm-only` against it,
#   3. FlexRIC's stock KPM monitor xApp once the RIC accepted the setup,
#   4. after the monitor ends (it subscribes, reads for 10 s, unsubscribes):
#      whether the RIC is still alive, then stop the node and the RIC.
#
# Every log goes to /tmp/out (ric.log, gnb.log, moni.log, e2.pcap); the
# facts run.sh judges go to /tmp/out/result as KEY=VALUE lines.
set -u
out=/tmp/out
# shellcheck source=/dev/null
. "$out/env.sh" # ISAC_BIN FLEXRIC_BUILD SCENARIO GNB_SET GNB_OFFER MONI_TIMEOUT

result() { echo "$1=$2" >>"$out/result"; }
: >"$out/result"
t0=$(date +%s.%N)
elapsed() { awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN{printf "%.1f", b-a}'; }

# Wait up to $2 seconds (wall clock: an emulated guest is slow and uneven)
# for pattern $1 in file $3; give up early when process $4, if given, died.
wait_for() {
  local end=$(($(date +%s) + $2))
  while [ "$(date +%s)" -lt "$end" ]; do
    grep -q -- "$1" "$3" 2>/dev/null && return 0
    [ -n "${4:-}" ] && ! kill -0 "$4" 2>/dev/null && return 1
    sleep 0.2
  done
  grep -q -- "$1" "$3" 2>/dev/null
}

if [ -d /proc/net/sctp ]; then result sctp yes; else result sctp no; fi
ip link set lo up 2>/dev/null || true

conf=/tmp/flexric.conf
printf '[NEAR-RIC]\nNEAR_RIC_IP = 127.0.0.1\n\n[XAPP]\nDB_DIR = /tmp/\n' >"$conf"
libs="$FLEXRIC_BUILD/install/lib/flexric/"

# 1. The RIC. stdbuf: its printf lines reach the log as they happen.
stdbuf -oL -eL "$FLEXRIC_BUILD/examples/ric/nearRT-RIC" -c "$conf" -p "$libs" \
  >"$out/ric.log" 2>&1 &
ric=$!
if wait_for "Initializing Task Manager" 30 "$out/ric.log" "$ric"; then
  result ric_started "$(elapsed)"
else
  result ric_started no
fi
sleep 0.5

# 2. Our node: KPM alone (the stock RIC has no SM-SENS plugin and asserts
# on an unknown RAN function), unless GNB_OFFER=both asks to show that.
offer=--kpm-only
[ "$GNB_OFFER" = both ] && offer=
# shellcheck disable=SC2086
"$ISAC_BIN" gnb "$SCENARIO" --ric 127.0.0.1:36421 --e2-transport sctp $offer \
  --pcap "$out/e2.pcap" -v $GNB_SET >"$out/gnb.log" 2>&1 &
gnb=$!
if wait_for "Accepting RAN function ID" 60 "$out/ric.log" "$ric"; then
  result setup_accepted "$(elapsed)"
else
  result setup_accepted no
fi

# 3. The monitor (ends by itself after its 10 s; bounded in any case),
# only when the RIC took the node: it asserts there is at least one.
if kill -0 "$ric" 2>/dev/null && grep -q "Accepting RAN function ID" "$out/ric.log"; then
  timeout "$MONI_TIMEOUT" stdbuf -oL -eL "$FLEXRIC_BUILD/examples/xApp/c/monitor/xapp_kpm_moni" \
    -c "$conf" -p "$libs" >"$out/moni.log" 2>&1
  result moni_rc $?
else
  : >"$out/moni.log"
  result moni_rc not-run
fi
result moni_done "$(elapsed)"

# 4. Is the RIC still up after all of it?
sleep 1
if kill -0 "$ric" 2>/dev/null; then result ric_alive yes; else result ric_alive no; fi
if kill -0 "$gnb" 2>/dev/null; then
  kill -TERM "$gnb"
  for _ in $(seq 50); do kill -0 "$gnb" 2>/dev/null || break; sleep 0.1; done
fi
wait "$gnb"
result gnb_rc $?
kill -TERM "$ric" 2>/dev/null
for _ in $(seq 30); do kill -0 "$ric" 2>/dev/null || break; sleep 0.1; done
kill -KILL "$ric" 2>/dev/null
wait "$ric"
result ric_rc $?
result end "$(elapsed)"
