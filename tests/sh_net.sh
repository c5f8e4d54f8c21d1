#!/bin/sh
# sh_net.sh -- `sublift serve` / `sublift fetch` end to end over loopback (127.0.0.1, ephemeral ports only):
# the fetched mesh equals `sublift decode`, throttled levels arrive in order, --level stops early, and a
# truncated or corrupted stream, a refused connection and a stalled server each fail with one line.
SUBLIFT=${SUBLIFT:-build/release/sublift}
case $SUBLIFT in /*) ;; *) SUBLIFT=$(pwd)/$SUBLIFT ;; esac
pass=0; fail=0
ok()  { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "sh_net: CHECK failed: $*"; }
T=$(mktemp -d "${TMPDIR:-/tmp}/sh_net.XXXXXX") || exit 1
pids=
cleanup() { for p in $pids; do kill "$p" 2>/dev/null; done; rm -rf "$T"; }
trap cleanup EXIT
trap 'exit 1' INT TERM
cd "$T" || exit 1
# every client run is bounded too (the tool has its own timeouts; this is the safety net)
fetch() { timeout 20 "$SUBLIFT" fetch "$@"; }

# serve FILE ARGS...: start `sublift serve FILE --port 0 ARGS` in the background; sets SPID and PORT
serve() {
  f=$1; shift
  rm -f srv.out srv.err # else the loop below may read the previous server's port before the shell truncates
  "$SUBLIFT" serve "$f" --port 0 "$@" >srv.out 2>srv.err &
  SPID=$!; pids="$pids $SPID"; PORT=; i=0
  while [ $i -lt 100 ]; do
    PORT=$(sed -n 's/^listening on 127\.0\.0\.1:\([0-9][0-9]*\)$/\1/p' srv.out 2>/dev/null)
    [ -n "$PORT" ] && return 0
    kill -0 "$SPID" 2>/dev/null || break
    sleep 0.05; i=$((i + 1))
  done
  bad "serve $f $*: no 'listening on' line: $(head -1 srv.err)"; PORT=1; return 1
}
# reap: wait (at most 5 s) for the server to exit by itself; SRC = its status
reap() {
  i=0
  while kill -0 "$SPID" 2>/dev/null && [ $i -lt 100 ]; do sleep 0.05; i=$((i + 1)); done
  if kill -0 "$SPID" 2>/dev/null; then bad "server $SPID still running"; kill "$SPID"; fi
  wait "$SPID"; SRC=$?
}
# fails WORD ARGS...: fetch exits 1 with exactly one stderr line "sublift fetch: ...WORD..." and no output
fails() {
  word=$1; shift
  rm -f x.ply
  fetch "$@" -o x.ply >f.out 2>f.err; rc=$?
  if [ "$rc" -eq 1 ] && [ "$(wc -l <f.err)" -eq 1 ] && grep -q "^sublift fetch: .*$word" f.err && [ ! -e x.ply ]; then ok
  else bad "fetch $* (want '$word'): exit $rc: $(head -2 f.err)"; fi
}

"$SUBLIFT" remesh --preset two-blobs --levels 4 -o tb.ply >/dev/null 2>&1 || bad "remesh"
"$SUBLIFT" encode tb.ply -o tb.slift -q || bad "encode"
"$SUBLIFT" decode tb.slift -o dec.ply || bad "decode"
"$SUBLIFT" decode tb.slift --level 1 -o dec1.ply || bad "decode --level 1"
size=$(wc -c <tb.slift)
levels=$("$SUBLIFT" info tb.slift | sed -n 's/^topology: .*, \([0-9]*\) levels.*/\1/p')
[ "$levels" = 4 ] && ok || bad "stream has '$levels' levels, want 4"

for c in serve fetch; do
  if "$SUBLIFT" $c --help | grep -q "^usage: sublift $c"; then ok; else bad "$c --help"; fi
done

# 1. full speed: the fetched mesh is exactly what decode writes, the server exits after one client
serve tb.slift --once
if fetch "127.0.0.1:$PORT" -o f.ply >f.out 2>f.err; then ok; else bad "fetch: $(head -1 f.err)"; fi
cmp -s f.ply dec.ply && ok || bad "fetched mesh differs from decode's"
"$SUBLIFT" verify tb.ply tb.slift >/dev/null && "$SUBLIFT" verify f.ply tb.slift >/dev/null && ok || bad "verify f.ply"
[ "$(grep -c '^level [0-9]*: ' f.out)" -eq 5 ] && ok || bad "want 5 level lines: $(cat f.out)"
grep -qx "complete: 4 levels, $size bytes in .* ms" f.out && ok || bad "no complete line: $(tail -1 f.out)"
reap
[ "$SRC" -eq 0 ] && ok || bad "serve --once exit $SRC: $(cat srv.err)"
grep -q "sent $size bytes" srv.err && ok || bad "server log: $(cat srv.err)"

# 2. a slow link (1000 B/s in 50-byte chunks, about 2.5 s): levels in order, byte counts and times
# increasing, level 0 early, and the whole transfer no faster than the rate allows (less one chunk)
serve tb.slift --once --rate 1000
if fetch "127.0.0.1:$PORT" -o f.ply >f.out 2>f.err; then ok; else bad "throttled fetch: $(head -1 f.err)"; fi
cmp -s f.ply dec.ply && ok || bad "throttled: fetched mesh differs from decode's"
sed -n 's/^level \([0-9]*\): [0-9]* vertices, [0-9]* faces, \([0-9]*\) bytes, \([0-9.]*\) ms$/\1 \2 \3/p' f.out >lv.txt
if awk -v size="$size" 'BEGIN { k = 0; pb = 0; pt = -1 }
  { if ($1 != k || $2 <= pb || $3 <= pt) exit 1; k++; pb = $2; pt = $3; if (NR == 1) b0 = $2 }
  END { exit !(k == 5 && b0 < size && pb == size && pt >= (size - 50) * 0.9) }' lv.txt; then ok
else bad "throttled levels not in order / increasing / early: $(tr '\n' ';' <lv.txt)"; fi
reap
[ "$SRC" -eq 0 ] && ok || bad "throttled serve exit $SRC"

# 3. --level 1 closes early and writes level 1's preview, like decode --level 1
serve tb.slift --once --rate 2000
if fetch "127.0.0.1:$PORT" --level 1 -o f1.ply >f.out 2>f.err; then ok; else bad "fetch --level 1: $(head -1 f.err)"; fi
cmp -s f1.ply dec1.ply && ok || bad "fetch --level 1 differs from decode --level 1"
[ "$(grep -c '^level [0-9]*: ' f.out)" -eq 2 ] && ok || bad "--level 1: want 2 level lines: $(cat f.out)"
got=$(sed -n 's/^stopped after level 1: \([0-9]*\) bytes.*/\1/p' f.out)
[ -n "$got" ] && [ "$got" -lt "$size" ] && ok || bad "--level 1 did not stop early: $(tail -1 f.out)"
reap
[ "$SRC" -eq 0 ] && ok || bad "serve after an early close: exit $SRC"
grep -q "closed by the client after [0-9]* of $size bytes" srv.err && ok || bad "server log: $(cat srv.err)"

# 4. --level beyond the finest: the whole stream
serve tb.slift --once
fetch "127.0.0.1:$PORT" --level 9 -o f.ply >f.out 2>f.err && cmp -s f.ply dec.ply && ok || bad "--level 9: $(head -1 f.err)"
reap

# 5. a truncated stream (server closes early) and a corrupted one
head -c $((size * 6 / 10)) tb.slift >cut.slift
serve cut.slift --once
fails truncated "127.0.0.1:$PORT"
reap
serve cut.slift --once # without -o: the streaming decoder itself must notice
fetch "127.0.0.1:$PORT" >f.out 2>f.err; rc=$?
[ $rc -eq 1 ] && grep -q "^sublift fetch: .*truncated stream after $((size * 6 / 10)) bytes" f.err && ok || bad "truncated, no -o: exit $rc: $(cat f.err)"
reap
off=$((size / 2))
b=$(od -An -tu1 -j $off -N1 tb.slift | tr -d ' ')
cp tb.slift bad.slift
printf "\\$(printf %o $(((b + 128) % 256)))" | dd of=bad.slift bs=1 seek=$off conv=notrunc 2>/dev/null
cmp -s bad.slift tb.slift && bad "corruption did not change the file"
serve bad.slift --once
fails corrupt "127.0.0.1:$PORT"
reap
cat tb.slift tb.slift >two.slift
serve two.slift --once
fails trailing "127.0.0.1:$PORT"
reap
serve two.slift --once
fetch "127.0.0.1:$PORT" >f.out 2>f.err; rc=$?
[ $rc -eq 1 ] && grep -q "^sublift fetch: .*trailing" f.err && ok || bad "trailing, no -o: exit $rc: $(cat f.err)"
reap

# 6. refused: the port of a server that has exited; bounded retries
fails refused "127.0.0.1:$PORT" --retries 1
# 7. a stalled link (1 byte/s) against a 0.3 s timeout
serve tb.slift --once --rate 1
fails "no data for 300 ms" "127.0.0.1:$PORT" --timeout 0.3
reap

# 8. two clients at once on one server (not --once), then stop it
serve tb.slift --rate 4000 --max-clients 2
fetch "127.0.0.1:$PORT" -o c1.ply >c1.out 2>c1.err & c1=$!
fetch "127.0.0.1:$PORT" -o c2.ply >c2.out 2>c2.err & c2=$!
wait $c1 && wait $c2 && cmp -s c1.ply dec.ply && cmp -s c2.ply dec.ply && ok || bad "two clients: $(cat c1.err c2.err)"
kill "$SPID"; wait "$SPID" 2>/dev/null
[ "$(grep -c "sent $size bytes" srv.err)" -eq 2 ] && ok || bad "two clients: server log $(cat srv.err)"

# 9. usage and input errors
"$SUBLIFT" fetch >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "fetch without address"
"$SUBLIFT" fetch nohost >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "fetch nohost"
"$SUBLIFT" fetch 127.0.0.1:99999 >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "fetch bad port"
"$SUBLIFT" serve missing.slift --port 0 >/dev/null 2>f.err; [ $? -eq 1 ] && [ "$(wc -l <f.err)" -eq 1 ] && ok || bad "serve missing file"
"$SUBLIFT" serve tb.ply --port 0 >/dev/null 2>f.err; [ $? -eq 1 ] && grep -q "not a sublift stream" f.err && ok || bad "serve a PLY: $(cat f.err)"
"$SUBLIFT" serve tb.slift --rate 0 >/dev/null 2>&1; [ $? -eq 2 ] && ok || bad "serve --rate 0"

echo "sh_net: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
