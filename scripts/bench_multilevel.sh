#!/usr/bin/env bash
# Cost of the multilevel method (engine/multilevel.h) against the single-level sweep, one process
# per run so that peak_rss_mb (getrusage) is that run's own: `vantage solve --stats` on the
# default city, on assets/scenes/sphere_box.json and on the shipped terrain
# (assets/scenes/heightfield_terrain.json, a heightfield occluder; tags terrain: its observer 20 m
# above the ground, terrainhigh: raised to 344 m, --observer 5100,5100,700), grids N^3. Multilevel for N = 128 .. 1024,
# the single level (phi sampled on every node + the sweep) for N = 128 .. 512. Prints a table and
# the log-log fit of the multilevel cost (solve_ms, nodes touched, peak RSS) against N, compared
# with N^2 log N and N^3.
#
#   scripts/bench_multilevel.sh [BUILD_DIR] [OUT_DIR]     (default build-bench, /tmp/vantage-ml)
#   NS_ML="128 256 512 1024" NS_SINGLE="128 256 512" THREADS=2 SCENES="city terrain" scripts/bench_multilevel.sh
#   (NS_SINGLE=" " skips the single level; an empty value means the default)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build-bench}
out=${2:-/tmp/vantage-ml}
ns_ml=${NS_ML:-128 256 512 1024}
ns_single=${NS_SINGLE:-128 256 512}
scenes=${SCENES:-city spherebox terrain terrainhigh}
threads=${THREADS:-2}
mkdir -p "$out"
vantage=$build/bin/vantage

sceneArgs() {  # tag -> the scene arguments of vantage solve
    case $1 in
        city) echo "" ;;
        spherebox) echo "$root/assets/scenes/sphere_box.json" ;;
        terrain) echo "$root/assets/scenes/heightfield_terrain.json" ;;
        terrainhigh) echo "$root/assets/scenes/heightfield_terrain.json --observer 5100,5100,700" ;;
        *) echo "unknown scene tag $1" >&2; exit 2 ;;
    esac
}

run() {  # tag method N
    local tag=$1 method=$2 n=$3
    local stats=$out/${tag}_${method}_${n}.json
    # shellcheck disable=SC2046
    "$vantage" solve $(sceneArgs "$tag") --resolution "$n" --method "$method" --threads "$threads" --stats "$stats" >/dev/null
}

for n in $ns_ml; do
    for tag in $scenes; do run "$tag" multilevel "$n"; done
done
for n in $ns_single; do
    for tag in $scenes; do run "$tag" sweep "$n"; done
done

python3 - "$out" <<'EOF'
import json, math, os, sys
out = sys.argv[1]
rows = {}
for f in sorted(os.listdir(out)):
    if not f.endswith('.json'): continue
    tag, method, n = f[:-5].split('_')
    s = json.load(open(os.path.join(out, f)))
    rows[(tag, method, int(n))] = s
def fit(xs, ys):
    lx = [math.log(x) for x in xs]; ly = [math.log(y) for y in ys]
    mx = sum(lx) / len(lx); my = sum(ly) / len(ly)
    b = sum((a - mx) * (c - my) for a, c in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)
    return b
def resid(xs, ys, model):  # relative rms deviation from the best multiple of model(N)
    r = [math.log(y / model(x)) for x, y in zip(xs, ys)]
    m = sum(r) / len(r)
    return math.sqrt(sum((v - m) ** 2 for v in r) / len(r))
for tag in sorted({t for (t, _, _) in rows}):
    print(f'== {tag}')
    print(f'{"N":>5} {"method":>10} {"levels":>6} {"phi_ms":>10} {"solve_ms":>10} {"total":>10} {"rss_mb":>8} {"touched":>12} {"hidden":>7}')
    for (t, method, n), s in sorted(rows.items(), key=lambda kv: (kv[0][2], kv[0][1])):
        if t != tag: continue
        tot = s['phi_ms'] + s['solve_ms']
        print(f'{n:>5} {method:>10} {s.get("levels", 1):>6} {s["phi_ms"]:>10.0f} {s["solve_ms"]:>10.0f} {tot:>10.0f} '
              f'{s["peak_rss_mb"]:>8.0f} {s.get("nodes_touched", s["nodes"]):>12} {s["hidden_fraction"]:>7.4f}')
    ml = sorted((n, s) for (t, m, n), s in rows.items() if t == tag and m == 'multilevel')
    sw = {n: s for (t, m, n), s in rows.items() if t == tag and m == 'sweep'}
    for n, s in ml:
        if n in sw:
            a = sw[n]
            print(f'  N={n}: single/multilevel time (phi+sweep vs all) {(a["phi_ms"] + a["solve_ms"]) / s["solve_ms"]:.1f}x, '
                  f'sweep alone / multilevel {a["solve_ms"] / s["solve_ms"]:.2f}x, memory {a["peak_rss_mb"] / s["peak_rss_mb"]:.1f}x')
    if len(ml) >= 3:
        xs = [n for n, _ in ml]
        for key in ('solve_ms', 'nodes_touched', 'peak_rss_mb'):
            ys = [s[key] for _, s in ml]
            print(f'  fit {key}: slope {fit(xs, ys):.2f} (N^2 log N over this range: {fit(xs, [x*x*math.log(x) for x in xs]):.2f}, N^3: 3); '
                  f'rms log-residual vs N^2 log N {resid(xs, ys, lambda x: x*x*math.log(x)):.3f}, vs N^3 {resid(xs, ys, lambda x: x**3):.3f}')
EOF
