#!/usr/bin/env bash
# Reruns the og_sim runs behind the README's outcome tables ("Reproducing the
# paper", "The robust model") and writes one Markdown file of tables made from
# the runs' own output (sweep.csv of a seed sweep, summary.json of a single
# episode): results generated, not typed.
#
#   deploy/report.sh                  every run, 20 seeds per sweep -> deploy/results.md
#   deploy/report.sh --quick          E1/E2/E3 paper and robust and three cars robust, 4 seeds
#   deploy/report.sh --only e2_paper,e2_robust --seeds 8 --out /tmp/r.md
#
# Options:
#   --out FILE     where to write the Markdown (default deploy/results.md)
#   --quick        a subset (the runs marked quick in --list) with 4 seeds
#   --seeds N      seeds per sweep (default 20, 4 with --quick)
#   --steps N      steps per episode (default 200, og_sim's sweep default)
#   --only IDS     only these runs (comma-separated ids, see --list)
#   --jobs N       og_sim --jobs for the sweeps (default: og_sim's, one per core)
#   --bin DIR      where the binaries are (default $OG_BUILD_DIR or build/)
#   --keep DIR     keep every run's og_sim output and log in DIR
#   --list         print the runs (id, quick or not, what it is) and exit
#   -h, --help     print this and exit
#
# A run is either a sweep (og_sim --seeds N: seeds 1..N; its sweep.csv) or,
# where the scenario has no seeded input (symmetry.sigma 0, no start_sigma, no
# --neutral), one episode (its summary.json, written out as a one-row sweep.csv
# so both are read the same way): every seed of such a sweep would be the same
# run. Scenario variants (car 1 on L0, start_sigma, the standardised value
# bias) are sed copies of the shipped files in a temporary directory; the script
# checks each edit took. Exits 1 if a run failed (the file is written anyway,
# the run's row saying so, and its output is kept), 2 on bad arguments.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${OG_BUILD_DIR:-$root/build}"
scen="$root/deploy/scenarios"
out="$root/deploy/results.md"
quick=0 seeds="" steps="" only="" jobs="" keep="" list=0

usage() { sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"; }
die() { echo "report: $*" >&2; exit 2; }
posint() { [[ "$2" =~ ^[1-9][0-9]{0,5}$ ]] || die "$1 needs a positive integer, got '$2'"; }

while [ $# -gt 0 ]; do
  case "$1" in
    -h|--help) usage; exit 0 ;;
    --quick) quick=1; shift ;;
    --list) list=1; shift ;;
    --out|--seeds|--steps|--only|--jobs|--bin|--keep)
      [ $# -ge 2 ] || die "$1 needs a value"
      case "$1" in
        --out) out="$2" ;;
        --seeds) posint "$1" "$2"; seeds="$2" ;;
        --steps) posint "$1" "$2"; steps="$2" ;;
        --only) only="$2" ;;
        --jobs) posint "$1" "$2"; jobs="$2" ;;
        --bin) bin="$2" ;;
        --keep) keep="$2" ;;
      esac
      shift 2 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done

# The runs: id | quick (q or -) | section | run | model | scenario file |
# variants (comma list: l0 = car 1's policy L0, ss=X = symmetry.start_sigma X,
# std = ginod.value_bias_form standardised, allgames = planner.reachable_games
# false, steps=N = N steps instead of
# --steps: a scenario whose last cars need longer) | og_sim flags (a fixed
# word list).
RUNS=(
  "e1_paper|q|two|E1|paper|e1_homogeneous.yaml||"
  "e1_robust|q|two|E1|robust|e1_homogeneous_robust.yaml||"
  "e1_neutral_paper|-|two|E1 \`--neutral\`|paper|e1_homogeneous.yaml||--neutral"
  "e1_neutral_robust|-|two|E1 \`--neutral\`|robust|e1_homogeneous_robust.yaml||--neutral"
  "e2_paper|q|two|E2|paper|e2_heterogeneous.yaml||"
  "e2_robust|q|two|E2|robust|e2_heterogeneous_robust.yaml||"
  "e3_paper|q|two|E3|paper|e3_l1_vs_l0.yaml||"
  "e3_robust|q|two|E3|robust|e3_l1_vs_l0_robust.yaml||"
  "three_paper|-|more|three cars|paper|three_cars.yaml||"
  "three_robust|q|more|three cars|robust|three_cars_robust.yaml||"
  "three_robust_std|-|more|three cars|robust with \`value_bias_form: standardised\`|three_cars_robust.yaml|std|"
  "three_neutral_robust|-|more|three cars \`--neutral\`|robust|three_cars_robust.yaml||--neutral"
  "four_paper|-|more|four cars|paper|four_cars.yaml||"
  "four_robust|-|more|four cars|robust|four_cars_robust.yaml||"
  "five_paper|-|more|five cars|paper|five_cars.yaml||"
  "five_robust|-|more|five cars|robust|five_cars_robust.yaml||"
  "contested_l1|-|contested|contested, car 1 on L1|robust|contested_robust.yaml||"
  "contested_l0|-|contested|contested, car 1 on L0|robust|contested_robust.yaml|l0|"
  "contested_ss01_l1|-|contested|contested, car 1 on L1, start_sigma 0.1 m|robust|contested_robust.yaml|ss=0.1|"
  "contested_ss01_l0|-|contested|contested, car 1 on L0, start_sigma 0.1 m|robust|contested_robust.yaml|l0,ss=0.1|"
  "e1_robust_ss1|-|starts|E1, start_sigma 1 m|robust|e1_homogeneous_robust.yaml|ss=1.0|"
  "e1_robust_ss2|-|starts|E1, start_sigma 2 m|robust|e1_homogeneous_robust.yaml|ss=2.0|"
  "e3_robust_ss1|-|starts|E3, start_sigma 1 m|robust|e3_l1_vs_l0_robust.yaml|ss=1.0|"
  "e3_robust_ss2|-|starts|E3, start_sigma 2 m|robust|e3_l1_vs_l0_robust.yaml|ss=2.0|"
  "three_robust_ss1|-|starts|three cars, start_sigma 1 m|robust|three_cars_robust.yaml|ss=1.0|"
  "three_robust_ss2|-|starts|three cars, start_sigma 2 m|robust|three_cars_robust.yaml|ss=2.0|"
  "level_robust|q|level|two cars level and converging|robust|level_converging_robust.yaml||"
  "level_robust_ss05|-|level|two cars level and converging, start_sigma 0.5 m|robust|level_converging_robust.yaml|ss=0.5|"
  "eight_four_robust|-|traffic|eight cars in two waves, four booths|robust|eight_cars_four_booths_robust.yaml|steps=220|"
  "eight_four_robust_ss1|-|traffic|eight cars in two waves, four booths, start_sigma 1 m|robust|eight_cars_four_booths_robust.yaml|ss=1.0,steps=220|"
  "sixteen_four_robust|-|traffic|sixteen cars as a stream, four booths|robust|sixteen_cars_four_booths_robust.yaml|steps=300|"
  "sixteen_four_robust_ss1|-|traffic|sixteen cars as a stream, four booths, start_sigma 1 m|robust|sixteen_cars_four_booths_robust.yaml|ss=1.0,steps=300|"
  "eight_every_robust|-|traffic|eight cars, every booth an option of every car|robust|eight_cars_every_booth_robust.yaml|steps=220|"
  "eight_every_robust_ss1|-|traffic|eight cars, every booth an option of every car, start_sigma 1 m|robust|eight_cars_every_booth_robust.yaml|ss=1.0,steps=220|"
  "eight_every_allgames_ss1|-|traffic|eight cars, every booth an option of every car, start_sigma 1 m|robust with \`reachable_games: false\`|eight_cars_every_booth_robust.yaml|allgames,ss=1.0,steps=220|"
)
SECTIONS=(two more contested starts level traffic)
declare -A TITLE=(
  [two]="E1, E2 and E3"
  [more]="Three, four and five cars"
  [contested]="The contested case (both cars prefer booth 2, level start)"
  [starts]="Other starts: symmetry.start_sigma"
  [level]="Level and converging: nobody is obliged to go first"
  [traffic]="Traffic: four booths, eight and sixteen cars in interaction groups"
)

if [ "$list" = 1 ]; then
  for r in "${RUNS[@]}"; do
    IFS='|' read -r id q sec label model file var flags <<<"$r"
    printf '%-22s %-5s %s, %s (%s%s%s)\n' "$id" "$([ "$q" = q ] && echo quick || echo full)" \
      "$label" "$model" "$file" "${var:+; $var}" "${flags:+; $flags}"
  done
  exit 0
fi

# which runs
declare -A want=()
if [ -n "$only" ]; then
  IFS=',' read -r -a ids <<<"$only"
  for id in "${ids[@]}"; do
    found=0
    for r in "${RUNS[@]}"; do [ "${r%%|*}" = "$id" ] && found=1; done
    [ "$found" = 1 ] || die "--only: no run '$id' (see --list)"
    want[$id]=1
  done
else
  for r in "${RUNS[@]}"; do
    IFS='|' read -r id q _ <<<"$r"
    if [ "$quick" = 0 ] || [ "$q" = q ]; then want[$id]=1; fi
  done
fi
[ -n "$seeds" ] || { [ "$quick" = 1 ] && seeds=4 || seeds=20; }
steps="${steps:-200}"

command -v awk >/dev/null || die "awk not found"
[ -d "$bin" ] || die "--bin '$bin': no such directory (build first: deploy/build.sh)"
sim=$(find "$bin" -maxdepth 2 -name og_sim -type f -perm -u+x | head -n 1)
[ -n "$sim" ] || die "og_sim not found under $bin: build first (deploy/build.sh)"
outdir="$(dirname -- "$out")"
[ -d "$outdir" ] || die "--out '$out': directory '$outdir' does not exist"
if [ -n "$keep" ]; then
  mkdir -p -- "$keep"
  work="$(cd -- "$keep" && pwd)"
else
  work="$(mktemp -d "${TMPDIR:-/tmp}/og-report.XXXXXX")"
fi
failed=0
cleanup() {
  rm -f -- "$out.tmp.$$"
  if [ -z "$keep" ]; then
    if [ "$failed" = 0 ]; then rm -rf -- "$work"; else echo "report: run output kept in $work" >&2; fi
  fi
}
trap cleanup EXIT

# variant FILE VARIANT: edit the copy FILE in place; fails unless the edit took
variant() {
  local f="$1" v="$2" x
  case "$v" in
    l0)
      [ "$(grep -c '^    policy: L1$' "$f")" -eq 1 ] || { echo "not exactly one car on L1 in the file"; return 1; }
      sed -i 's/^    policy: L1$/    policy: L0/' "$f"
      ! grep -q '^    policy: L1$' "$f" || { echo "the L0 copy still has a car on L1"; return 1; } ;;
    ss=*)
      x="${v#ss=}"
      [[ "$x" =~ ^[0-9]+(\.[0-9]+)?$ ]] || { echo "bad start_sigma '$x'"; return 1; }
      [ "$(grep -c '^  sigma: ' "$f")" -eq 1 ] || { echo "not exactly one 'symmetry.sigma' line"; return 1; }
      ! grep -q '^  start_sigma:' "$f" || { echo "the file sets start_sigma already"; return 1; }
      sed -i -E "s/^  sigma: (.*)\$/  sigma: \\1\\n  start_sigma: $x/" "$f"
      [ "$(grep -c "^  start_sigma: $x\$" "$f")" -eq 1 ] || { echo "start_sigma not set"; return 1; } ;;
    std)
      [ "$(grep -c '^  value_bias_form: best_rival$' "$f")" -eq 1 ] ||
        { echo "no 'value_bias_form: best_rival' line to change"; return 1; }
      sed -i 's/^  value_bias_form: best_rival$/  value_bias_form: standardised/' "$f" ;;
    allgames)
      [ "$(grep -c '^  reachable_games: true' "$f")" -eq 1 ] ||
        { echo "no 'reachable_games: true' line to change"; return 1; }
      sed -i 's/^  reachable_games: true/  reachable_games: false/' "$f" ;;
    *) echo "unknown variant '$v'"; return 1 ;;
  esac
}
variant_words() {
  case "$1" in
    l0) echo "car 1's \`policy: L1\` changed to \`L0\`" ;;
    ss=*) echo "\`symmetry.start_sigma: ${1#ss=}\` added" ;;
    std) echo "\`ginod.value_bias_form: best_rival\` changed to \`standardised\`" ;;
    allgames) echo "\`planner.reachable_games: true\` changed to \`false\`" ;;
  esac
}

# seeded FILE: does the scenario have a seeded input (sigma > 0 or start_sigma)?
seeded() {
  ! grep -Eq '^  sigma: 0(\.0*)?([eE][-+]?[0-9]+)?[[:space:]]*(#.*)?$' "$1" || grep -q '^  start_sigma:' "$1"
}

# json_row SUMMARY: summary.json of one episode as a sweep.csv (header and one
# row, seed "-"); summary.json is nlohmann's dump with a 2-space indent
json_row() {
  awk '
    function val(l) { sub(/^[^:]*: */, "", l); sub(/,[[:space:]]*$/, "", l); return l }
    function b01(v) { return v == "true" ? 1 : 0 }
    function opt(v) { return v == "null" ? "" : v }
    /^  "collision": / { coll = b01(val($0)); seen++ }
    /^  "min_distance": / { md = val($0) + 0; seen++ }
    /^  "obstacle_entered": / { obs = b01(val($0)); seen++ }
    /^  "road_departure": / { road = b01(val($0)); seen++ }
    /^  "passed_all": / { pall = b01(val($0)); seen++ }
    /^  "fallbacks": / { fb = val($0) + 0; seen++ }
    /^  "opinion_formed_step": \[/ { inf = 1; next }
    inf && /^  \]/ { inf = 0; next }
    inf { v = $0; gsub(/[[:space:],]/, "", v); formed[++nf] = opt(v); next }
    /^  "vehicles": \[/ { inv = 1; next }
    inv && /^  \]/ { inv = 0; next }
    inv && /^    \{/ { nv++ }
    inv && /^      "booth": / { booth[nv] = opt(val($0)) }
    inv && /^      "passed_step": / { passed[nv] = opt(val($0)) }
    END {
      if (seen != 6 || nv == 0 || nf != nv) { print "summary.json: unexpected layout" > "/dev/stderr"; exit 1 }
      h = "seed"; r = "-"
      for (k = 1; k <= nv; k++) { h = h ",booth_" k; r = r "," booth[k] }
      h = h ",min_distance,collision,obstacle_entered,road_departure,passed_all"
      r = r "," sprintf("%.6f", md) "," coll "," obs "," road "," pall
      for (k = 1; k <= nv; k++) { h = h ",formed_" k; r = r "," formed[k] }
      for (k = 1; k <= nv; k++) { h = h ",passed_" k; r = r "," passed[k] }
      print h ",fallbacks"; print r "," fb
    }' "$1"
}

# summary_cells CSV: the Markdown cells of a run from its sweep.csv: seeds,
# booths, collisions, station, road, stalled, decision steps, min distance,
# fallbacks. Columns are found by name (common/sim/sweep.cpp writes them).
summary_cells() {
  awk -F, '
    NR == 1 {
      for (i = 1; i <= NF; i++) { col[$i] = i; if ($i ~ /^booth_[0-9]+$/) n++ }
      split("seed min_distance collision obstacle_entered road_departure passed_all fallbacks", need, " ")
      for (i in need) if (!(need[i] in col)) { print "sweep.csv: no column " need[i] > "/dev/stderr"; bad = 1; exit 1 }
      for (k = 1; k <= n; k++)
        if (!(("formed_" k) in col) || !(("passed_" k) in col)) { print "sweep.csv: no formed/passed column of car " k > "/dev/stderr"; bad = 1; exit 1 }
      next
    }
    {
      rows++
      t = "("
      for (k = 1; k <= n; k++) { b = $(col["booth_" k]); t = t (k > 1 ? "," : "") (b == "" ? "-" : b) }
      t = t ")"
      if (!(t in cnt)) keys[++nk] = t
      cnt[t]++
      coll += $(col["collision"]); obs += $(col["obstacle_entered"]); road += $(col["road_departure"])
      fb += $(col["fallbacks"])
      if ($(col["passed_all"]) != 1) stalled++
      for (k = 1; k <= n; k++) {
        if ($(col["passed_" k]) == "") carstall[k]++
        f = $(col["formed_" k])
        if (f == "") never[k]++
        else {
          f += 0
          if (!(k in fmin) || f < fmin[k]) fmin[k] = f
          if (!(k in fmax) || f > fmax[k]) fmax[k] = f
        }
      }
      md = $(col["min_distance"]) + 0
      if (rows == 1 || md < mdmin) { mdmin = md; mdseed = $(col["seed"]) }
    }
    END {
      if (bad) exit 1
      if (rows == 0) { print "sweep.csv: no rows" > "/dev/stderr"; exit 1 }
      # booth tuples by count, most frequent first (ties in the order first seen)
      for (i = 1; i <= nk; i++) order[i] = keys[i]
      for (i = 2; i <= nk; i++) {
        x = order[i]
        for (j = i - 1; j >= 1 && cnt[order[j]] < cnt[x]; j--) order[j + 1] = order[j]
        order[j + 1] = x
      }
      booths = ""
      for (i = 1; i <= nk; i++) booths = booths (i > 1 ? ", " : "") order[i] " " cnt[order[i]]
      st = stalled + 0
      if (st > 0) {
        d = ""
        for (k = 1; k <= n; k++) if (carstall[k] > 0) d = d (d == "" ? "" : ", ") "car " k " in " carstall[k]
        st = st " (" d ")"
      }
      dec = ""
      for (k = 1; k <= n; k++) {
        if (!(k in fmin)) c = "never"
        else {
          c = (fmin[k] == fmax[k]) ? fmin[k] : fmin[k] "-" fmax[k]
          if (never[k] > 0) c = c " (never in " never[k] ")"
        }
        dec = dec (k > 1 ? ", " : "") c
      }
      mdc = sprintf("%.2f m", mdmin)
      if (rows > 1) mdc = mdc " (seed " mdseed ")"
      printf "%d | %s | %d | %d | %d | %s | %s | %s | %d\n", rows, booths, coll, obs, road, st, dec, mdc, fb
    }' "$1"
}

# seed_rows CSV: a Markdown row per seed
seed_rows() {
  awk -F, '
    NR == 1 { for (i = 1; i <= NF; i++) { col[$i] = i; if ($i ~ /^booth_[0-9]+$/) n++ } next }
    {
      t = ""; f = ""; p = ""
      for (k = 1; k <= n; k++) {
        b = $(col["booth_" k]); t = t (k > 1 ? "," : "") (b == "" ? "-" : b)
        x = $(col["formed_" k]); f = f (k > 1 ? ", " : "") (x == "" ? "never" : x)
        x = $(col["passed_" k]); p = p (k > 1 ? ", " : "") (x == "" ? "not past" : x)
      }
      printf "| %s | (%s) | %.2f | %s | %s | %s | %s | %s | %d |\n", $(col["seed"]), t, $(col["min_distance"]),
        $(col["collision"]) == 1 ? "YES" : "no", $(col["obstacle_entered"]) == 1 ? "YES" : "no",
        $(col["road_departure"]) == 1 ? "YES" : "no", f, p, $(col["fallbacks"])
    }' "$1"
}

selected=0
for r in "${RUNS[@]}"; do [ -n "${want[${r%%|*}]:-}" ] && selected=$((selected + 1)); done
echo "report: $selected runs, $seeds seeds per sweep, $steps steps, og_sim $sim, output in $work" >&2

mkdir -p -- "$work/scenarios"
declare -A CELLS=() KIND=() CMD=() NOTE=() WALL=()
t_all=$(date +%s)
i=0
for r in "${RUNS[@]}"; do
  IFS='|' read -r id q sec label model file var flags <<<"$r"
  [ -n "${want[$id]:-}" ] || continue
  i=$((i + 1))
  src="$scen/$file"
  dir="$work/$id"
  rm -rf -- "$dir"
  read -r -a fl <<<"$flags"
  f="$src" note="" err="" run_steps="$steps" copied=""
  if [ ! -f "$src" ]; then
    err="scenario $file not found"
  elif [ -n "$var" ]; then
    f="$work/scenarios/$id.yaml"
    cp -- "$src" "$f"
    IFS=',' read -r -a vs <<<"$var"
    words=()
    for v in "${vs[@]}"; do
      if [[ "$v" =~ ^steps=[1-9][0-9]{0,5}$ ]]; then run_steps="${v#steps=}"; continue; fi
      if ! e=$(variant "$f" "$v"); then err="variant $v of $file: $e"; break; fi
      words+=("$(variant_words "$v")")
    done
    if [ ${#words[@]} -gt 0 ]; then
      note="a copy of \`$file\` with $(IFS=';'; echo "${words[*]}" | sed 's/;/ and /g')"
      copied=1
    else
      f="$src"  # only steps=N: the shipped file itself
    fi
  fi
  kind=sweep
  if [ -z "$err" ] && [ -z "$flags" ] && ! seeded "$f"; then kind=one; fi
  if [ "$kind" = one ]; then
    args=(--scenario "$f" --steps "$run_steps" --out "$dir" --quiet)
  else
    args=(--scenario "$f" --seeds "$seeds" --steps "$run_steps" --out "$dir" --quiet ${jobs:+--jobs "$jobs"} "${fl[@]}")
  fi
  shown="og_sim --scenario ${copied:+<copy of }deploy/scenarios/$file${copied:+>}"
  [ "$kind" = one ] && shown="$shown --steps $run_steps" || shown="$shown --seeds $seeds --steps $run_steps${flags:+ $flags}"
  CMD[$id]="$shown" NOTE[$id]="$note" KIND[$id]="$kind"
  printf 'report: [%d/%d] %s (%s) ... ' "$i" "$selected" "$id" \
    "$([ "$kind" = one ] && echo "one episode" || echo "$seeds seeds")" >&2
  t0=$(date +%s)
  csv="$work/$id.csv"
  if [ -z "$err" ]; then
    set +e
    "$sim" "${args[@]}" >"$work/$id.log" 2>&1
    rc=$?
    set -e
    if [ $rc -ne 0 ]; then
      err="og_sim exited with $rc"
    elif [ "$kind" = one ]; then
      json_row "$dir/summary.json" >"$csv" 2>>"$work/$id.log" || err="cannot read $id/summary.json"
    else
      cp -- "$dir/sweep.csv" "$csv" 2>>"$work/$id.log" || err="no sweep.csv"
      if [ -z "$err" ] && [ $(($(wc -l <"$csv") - 1)) -ne "$seeds" ]; then
        err="sweep.csv holds $(($(wc -l <"$csv") - 1)) seeds, expected $seeds"
      fi
    fi
  fi
  if [ -z "$err" ] && ! CELLS[$id]=$(summary_cells "$csv" 2>>"$work/$id.log"); then err="cannot read $id.csv"; fi
  WALL[$id]=$(($(date +%s) - t0))
  if [ -n "$err" ]; then
    failed=1
    CELLS[$id]="FAILED: $err"
    echo "FAILED: $err (${WALL[$id]} s)" >&2
    [ -f "$work/$id.log" ] && tail -n 5 "$work/$id.log" >&2
  else
    echo "${WALL[$id]} s" >&2
  fi
done
t_all=$(($(date +%s) - t_all))

# the header's facts
rev="unknown" dirty=""
if git -C "$root" rev-parse --verify -q HEAD >/dev/null 2>&1; then
  rev=$(git -C "$root" rev-parse --short HEAD)
  if [ -n "$(git -C "$root" status --porcelain -- common world agents idl CMakeLists.txt deploy/scenarios 2>/dev/null)" ]; then
    dirty=" (with uncommitted changes to the sources or scenarios)"
  fi
fi
when=$(date -u '+%Y-%m-%d %H:%M UTC')
machine="$(nproc) cores (nproc), $(uname -sm)"
if [ -n "$only" ]; then what="runs ${only//,/, }"; elif [ "$quick" = 1 ]; then what="the --quick subset"; else what="every run"; fi

tmp="$out.tmp.$$"
{
  echo "# opinion-game: outcome tables"
  echo
  echo "<!-- generated by deploy/report.sh: do not edit by hand; rerun the script -->"
  echo "Generated by \`deploy/report.sh\` on $when at commit $rev$dirty, $machine: $what,"
  echo "$seeds seeds per sweep, $steps steps per episode, $t_all s in all. Do not edit by hand."
  echo
  echo "Each row is one og_sim run: a seed sweep (\`--seeds N\`, seeds 1..N; read from its sweep.csv)"
  echo "or, where the scenario has no seeded input (\`symmetry.sigma\` 0, no \`start_sigma\`, no"
  echo "\`--neutral\`), one episode (its summary.json), since every seed would give the same run."
  echo "Columns:"
  echo "- booths: how many seeds gave each (car 1, car 2, ...) booth tuple, the booth each car was in"
  echo "  while crossing the station's x range (- for none);"
  echo "- collisions, station entered (a car more than 0.25 m inside a station circle), road left:"
  echo "  seeds in which it happened;"
  echo "- stalled: seeds in which a car did not get past the station (\`passed_all\`), and which cars"
  echo "  (\`passed_N\` empty);"
  echo "- decision steps: per car, the first step at which the agent's max softmax(z) exceeded the"
  echo "  scenario's \`formed_threshold\` (0.9), its range over the seeds;"
  echo "- min distance: the closest two cars came, over all seeds (and in which seed);"
  echo "- fallbacks: planner fallbacks over all seeds; wall: seconds the run took here."
  for sec in "${SECTIONS[@]}"; do
    any=0
    for r in "${RUNS[@]}"; do
      IFS='|' read -r id q s _ <<<"$r"
      [ "$s" = "$sec" ] && [ -n "${want[$id]:-}" ] && any=1
    done
    [ "$any" = 1 ] || continue
    echo
    echo "## ${TITLE[$sec]}"
    echo
    echo "| run | model | id | seeds | booths | collisions | station entered | road left | stalled | decision steps | min distance | fallbacks | wall |"
    echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    for r in "${RUNS[@]}"; do
      IFS='|' read -r id q s label model file var flags <<<"$r"
      [ "$s" = "$sec" ] && [ -n "${want[$id]:-}" ] || continue
      c="${CELLS[$id]}"
      if [[ "$c" == FAILED:* ]]; then
        echo "| $label | $model | \`$id\` | $c | | | | | | | | | ${WALL[$id]} s |"
      else
        [ "${KIND[$id]}" = one ] && c="1 (one episode) ${c#1 }"
        echo "| $label | $model | \`$id\` | $c | ${WALL[$id]} s |"
      fi
    done
  done
  echo
  echo "## Commands"
  echo
  echo "Each run as og_sim ran it (\`--out\` and \`--quiet\` left out); a copy is the shipped file edited with sed:"
  echo
  for r in "${RUNS[@]}"; do
    IFS='|' read -r id _ <<<"$r"
    [ -n "${want[$id]:-}" ] || continue
    echo "- \`$id\`: \`${CMD[$id]}\`${NOTE[$id]:+; ${NOTE[$id]}}"
  done
  echo
  echo "## Per seed"
  for r in "${RUNS[@]}"; do
    IFS='|' read -r id q s label model file var flags <<<"$r"
    [ -n "${want[$id]:-}" ] && [ "${KIND[$id]}" = sweep ] && [[ "${CELLS[$id]}" != FAILED:* ]] || continue
    echo
    echo "### \`$id\`: $label, $model"
    echo
    echo "| seed | booths | min distance (m) | collision | station | road | decision steps | past the station (step) | fallbacks |"
    echo "|---|---|---|---|---|---|---|---|---|"
    seed_rows "$work/$id.csv"
  done
} >"$tmp"
mv -f -- "$tmp" "$out"
echo "report: wrote $out ($t_all s)" >&2
[ "$failed" = 0 ] || { echo "report: some runs failed (their rows say why)" >&2; exit 1; }
