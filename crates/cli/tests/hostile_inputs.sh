#!/usr/bin/env bash
# The reproducing inputs of issue 11 ("Hostile input") against a shareguard binary (default: the
# release build): per item the exit code, wall seconds and peak resident kB (GNU time), the number
# of stderr lines and the message. Usage: crates/cli/tests/hostile_inputs.sh [BINARY]
ROOT="$(cd "$(dirname "$0")/../../.." && pwd)"
B="$(realpath "${1:-$ROOT/target/release/shareguard}")"
W="$(mktemp -d)"; trap 'rm -rf "$W"' EXIT; cd "$W"
rm -rf w && mkdir w && cd w
F='[systems.t]
num=[1.0]
den=[0.5,1.0]
delay=0.05
[systems.s]
num=[1.0]
den=[0.2,1.0]
[analyze]
target="t"'
echo "$F" > F.toml
C=$(cat "$ROOT/examples/certify.toml")
cfg() { printf '%s\n' "$C" | sed "s/^seed = 0/seed = 0\n$1/" > "$2"; }
S=$(cat "$ROOT/examples/study.toml")
run() { local item="$1"; shift
  /usr/bin/time -f "%e %M" -o .t timeout -s KILL 60 "$@" >/dev/null 2>.err; local rc=$?
  printf '%-4s rc=%-3s %-14s lines=%s %s\n' "$item" "$rc" "$(tail -1 .t)" "$(wc -l <.err)" "$(head -c 150 .err)"
  rm -f .t .err; }
run 1 $B analyze F.toml --band 1e200:1e201
printf '%s\n[[trajectories]]\nexpression="sin(t)"\nduration=1e9\n' "$F" > f2.toml; run 2 $B analyze f2.toml
printf '%s\nsample_period=1e-12\n[[trajectories]]\nexpression="sin(t)"\nduration=10\n' "$F" > f2b.toml; run 2b $B analyze f2b.toml
cfg "min_settle = 1e9" c3.toml; run 3 $B certify c3.toml
cfg "sample_period = 1e-9" c3b.toml; run 3b $B certify c3b.toml
run 4 $B analyze F.toml --trajectory "sin(t)" --duration 1e6
run 4b $B analyze F.toml --trajectory "sin(t)" --sample-period 1e-8
cfg "grid_points = 1000000000" c5.toml; run 5 $B certify c5.toml
printf '%s\n' "$C" | sed 's/^band = .*/band = [1e-6, 2e-6]/' > c6.toml; run 6 $B certify c6.toml
echo "$S" > s.toml; printf '[duration]\nmin_settle_s=5.0\nsettle_periods=1.0\nperiods=3.0\nmin_window_s=5.0\nsample_period_s=1e-9\n' >> s.toml
run 7 $B study new s7.db --config s.toml
echo "$S" > s0.toml; $B study new ok.db --config s0.toml >/dev/null 2>&1
run 7b $B study next ok.db --out d --rate 1e9
run 8 $B transfer --module /dev/zero --robot t --trajectory paper-1
run 8b $B analyze /dev/zero
run 8c $B certify /dev/zero
python3 -c "
print('''$F''')
print('[[trajectories]]')
print('expression=\"' + ' + '.join('0.001*sin(%d*t)'%k for k in range(1,200001)) + '\"')
print('duration=10')" > f9.toml; run 9 $B analyze f9.toml
python3 -c "import sqlite3; c=sqlite3.connect('o.db'); c.execute('create table foo(x)'); c.commit()"; run 10 $B study status o.db
touch empty.db; run 10b $B study status empty.db
run 11 $B study import ok.db --from o.db --robot s1
printf '%s\n' "$S" | sed 's/^axes = .*/axes = ["x", "x"]/' > s12.toml; run 12 $B study new s12.db --config s12.toml
printf '[systems."x/../../../escape"]\nnum=[1.0]\nden=[0.5,1.0]\n[systems.s]\nnum=[1.0]\nden=[0.2,1.0]\n' > f14.toml; run 14 $B analyze f14.toml --plot plots
printf '%s\n' "$S" | sed 's/^target = .*/target = "..\/..\/escape2"/; s/envelope.t.x/envelope."..\/..\/escape2".x/' > s14.toml; run 14b $B study new s14.db --config s14.toml
sed "s/^noise_std = .*/noise_std = 100.0/" "$ROOT/examples/certify.toml" > c15.toml; run 15 $B certify c15.toml
sed "s/^noise_std = .*/noise_std = 1e300/" "$ROOT/examples/certify.toml" > c21.toml; run 21 $B certify c21.toml
printf '%s\n' "$F" | sed 's/^num=\[1.0\]$/num=[0.0]/' > f20.toml; run 20 $B analyze f20.toml
printf '[systems.t]\nnum=[1e300]\nden=[1e-300,1.0]\n[systems.s]\nnum=[1.0]\nden=[0.2,1.0]\n[analyze]\ntarget="t"\n' > f18.toml; run 18 $B analyze f18.toml
printf '[systems.t]\nnum=[1.0]\nden=[0.5,1.0]\ndelay=1e300\n[systems.s]\nnum=[1.0]\nden=[0.2,1.0]\n[analyze]\ntarget="t"\n' > f18b.toml; run 18b $B analyze f18b.toml
run 18c $B analyze F.toml --trajectory "1e200*sin(t)"
run 22 $B analyze F.toml --trajectory "1e308*sin(t)+1e308*sin(t)"
python3 -c "
from math import comb
c=[float(comb(100,k)) for k in range(101)]
print('[systems.t]\nnum=[1.0]\nden=%s\n[systems.s]\nnum=[1.0]\nden=%s\n[analyze]\ntarget=\"t\"' % (c, c))" > f19.toml; run 19 $B analyze f19.toml
python3 -c "
from math import comb
c=[float(comb(30,k)) for k in range(31)]
print('[systems.t]\nnum=[1.0]\nden=%s\n[systems.s]\nnum=[1.0]\nden=%s\n[analyze]\ntarget=\"t\"' % (c, c))" > f19b.toml; run 19b $B analyze f19b.toml
printf '%s\npade_order=0\n' "$F" > f24.toml; run 24 $B analyze f24.toml
printf '%s\nband=[1,2,3]\n' "$F" > f26.toml; run 26 $B analyze f26.toml
printf '%s\nsources=["t"]\n' "$F" > f26b.toml; run 26b $B analyze f26b.toml
printf '%s\n' "$C" | sed 's/^sources = .*/sources = ["light", "light"]/' > c26.toml; run 26c $B certify c26.toml
cfg "min_iterations = 30" c27.toml; run 27 $B certify c27.toml
run 27b $B analyze F.toml --duration 5
run 27c $B study next ok.db --rate 1
run 27d $B study import ok.db --from ok.db --robot s1
