#!/usr/bin/env bash
# Proves that a refactoring changed no numbers: runs every shipped scenario with
# the binaries of a base commit and with those of this tree, and compares the
# trajectory.csv records cell by cell.
#
#   deploy/compare_records.sh [--base REF] [--new-build DIR] [--base-build DIR]
#                             [--out DIR] [--skip-distributed] [--jobs N]
#   deploy/compare_records.sh --compare BASE.csv NEW.csv
#
# Options:
#   --base REF          base commit (default: the merge-base of HEAD and origin/main
#                       if origin/main exists, else HEAD~1)
#   --base-build DIR    an existing build of REF (default: REF is checked out with
#                       `git worktree add --detach` into ${TMPDIR:-/tmp}/og-compare-<sha>,
#                       reused if it is already there, and og_sim, og_world and og_agent
#                       are built into <worktree>/build)
#   --new-build DIR     the build of this tree (default: build/); never built here,
#                       build it first with deploy/build.sh
#   --out DIR           where the records go (default ${TMPDIR:-/tmp}/og-compare-out):
#                       OUT/<scenario>/{base,new}, OUT/<scenario>/seed-N/{base,new},
#                       OUT/<scenario>/distributed, each with the run's log
#   --skip-distributed  do not run the separate-process lockstep runs
#   --jobs N            parallel jobs for the base build (default 2)
#   --compare A B       only compare two CSV files and print the verdict (exit status
#                       0 identical, 1 within 1e-9, 2 differs, 3 a file cannot be read)
#
# What is compared, for every deploy/scenarios/*.yaml present in both trees (each
# tree's own copy of the file):
#   og_sim                base og_sim vs new og_sim
#   seed N og_sim         the same with --seed 1, 2, 3, for e2_heterogeneous,
#                         e3_l1_vs_l0 and every scenario whose name contains "robust"
#   distributed lockstep  this tree's deploy/launch.sh (og_world and one og_agent per
#                         vehicle, new binaries, DDS domain 150 + scenario index)
#                         vs the base og_sim record
# Two CSV files compare by header name: the headers must be identical, the row
# counts equal and every cell numerically equal ("nan" equals "nan"). A pair is
# IDENTICAL when every cell is the same text; otherwise the line gives the largest
# absolute difference and where it occurs (data row, counted from 0, and column).
# A pair passes when that difference is at most 1e-9. A run that fails counts as
# a comparison that differs.
# The last line is
#   compare_records: N comparisons, N identical, N within 1e-9, N differ
# and the exit status is 0 only when nothing differs (1 otherwise, 2 for bad usage
# or a failed base build).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

TOLERANCE=1e-9
DOMAIN_BASE=150
SEEDS=(1 2 3)

die() { echo "compare_records: $*" >&2; exit 2; }
say() { echo "compare_records: $*"; }
is_program() { [ -f "$1" ] && [ -x "$1" ]; }

usage() {
  sed -n '2,/^set -euo/{/^set -euo/d;s/^# \{0,1\}//;p}' "${BASH_SOURCE[0]}"
}

# compare_csv BASE.csv NEW.csv: prints one verdict line; exit status 0 identical,
# 1 not identical but within the tolerance, 2 differs, 3 a file cannot be read
compare_csv() {
  python3 - "$1" "$2" "$TOLERANCE" <<'PY'
import csv
import math
import sys

base_path, new_path, tol = sys.argv[1], sys.argv[2], float(sys.argv[3])


def read(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path} is empty")
    return rows[0], rows[1:]


def number(text):
    try:
        return float(text)
    except ValueError:
        return None


try:
    base_header, base_rows = read(base_path)
    new_header, new_rows = read(new_path)
except (OSError, ValueError) as e:
    print(f"cannot compare: {e}")
    sys.exit(3)

problems = []
for header, which in ((base_header, "base"), (new_header, "new")):
    twice = sorted({c for c in header if header.count(c) > 1})
    if twice:
        problems.append(f"{which} header repeats {' '.join(twice)}")
missing = [c for c in base_header if c not in new_header]
extra = [c for c in new_header if c not in base_header]
if missing:
    problems.append("columns missing in new: " + " ".join(missing))
if extra:
    problems.append("extra columns in new: " + " ".join(extra))
if not missing and not extra and base_header != new_header:
    problems.append("columns in another order")
if len(base_rows) != len(new_rows):
    problems.append(f"{len(base_rows)} rows in base, {len(new_rows)} in new")

# compare cell by cell, by column name, over the rows and columns both have
common = [c for c in base_header if c in new_header]
base_col = {c: i for i, c in enumerate(base_header)}
new_col = {c: i for i, c in enumerate(new_header)}
identical = not problems
worst, where = 0.0, None  # largest |diff| and its first (row, column)
ragged = non_numeric = 0
for r, (a, b) in enumerate(zip(base_rows, new_rows)):
    if len(a) != len(base_header) or len(b) != len(new_header):
        if ragged == 0:
            problems.append(f"row {r} has {len(a)} cells in base, {len(b)} in new "
                            f"({len(base_header)} columns)")
        ragged += 1
        identical = False
        continue
    for c in common:
        x, y = a[base_col[c]], b[new_col[c]]
        if x == y:
            continue
        identical = False
        fx, fy = number(x), number(y)
        if fx is None or fy is None:
            if non_numeric == 0:
                problems.append(f"row {r} {c}: '{x}' vs '{y}' (not numbers)")
            non_numeric += 1
            continue
        if (math.isnan(fx) and math.isnan(fy)) or fx == fy:
            d = 0.0  # "nan" vs "-nan", "0" vs "-0", "1" vs "1.0", inf vs inf
        else:
            d = abs(fx - fy)
            if math.isnan(d):  # nan against a number
                d = math.inf
        if where is None or d > worst:
            worst, where = d, (r, c)
if ragged > 1:
    problems.append(f"{ragged} rows with a wrong number of cells")
if non_numeric > 1:
    problems.append(f"{non_numeric} non-numeric cells differ")

if identical:
    print("IDENTICAL")
    sys.exit(0)
parts = []
if where is not None:
    parts.append(f"max |diff| {worst:.3g} at row {where[0]} {where[1]}")
elif not problems:
    parts.append("max |diff| 0")
parts.extend(problems)
passed = not problems and worst <= tol
print(("" if passed else "DIFFERS: ") + "; ".join(parts))
sys.exit(1 if passed else 2)
PY
}

# ---- arguments ----
base_ref="" base_build="" new_build="$root/build" out="${TMPDIR:-/tmp}/og-compare-out"
distributed=1 jobs=2
need() { [ "$2" -ge 2 ] || die "$1 needs a value (see --help)"; }
while [ $# -gt 0 ]; do
  case "$1" in
    --base) need "$1" $#; base_ref="$2"; shift 2 ;;
    --base-build) need "$1" $#; base_build="$2"; shift 2 ;;
    --new-build) need "$1" $#; new_build="$2"; shift 2 ;;
    --out) need "$1" $#; out="$2"; shift 2 ;;
    --skip-distributed) distributed=0; shift ;;
    --jobs) need "$1" $#; jobs="$2"; shift 2 ;;
    --compare)
      [ $# -eq 3 ] || die "--compare takes exactly two files: --compare BASE.csv NEW.csv"
      rc=0
      compare_csv "$2" "$3" || rc=$?
      exit "$rc" ;;
    -h|--help) usage; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || die "--jobs: expected a positive integer, got '$jobs'"
[ -n "$out" ] || die "--out: empty directory name"
command -v python3 >/dev/null || die "python3 is needed for the comparison"
start=$SECONDS

# ---- the base commit ----
git -C "$root" rev-parse --git-dir >/dev/null 2>&1 || die "$root is not a git repository"
if [ -z "$base_ref" ]; then
  if git -C "$root" rev-parse -q --verify "origin/main^{commit}" >/dev/null; then
    base_ref=$(git -C "$root" merge-base HEAD origin/main) \
      || die "no merge-base of HEAD and origin/main; name the base with --base REF"
    how="merge-base of HEAD and origin/main"
  else
    base_ref="HEAD~1"
    how="HEAD~1, no origin/main"
  fi
else
  how="--base $base_ref"
fi
case "$base_ref" in -*) die "--base: '$base_ref' is not a commit" ;; esac
sha=$(git -C "$root" rev-parse -q --verify "$base_ref^{commit}") \
  || die "--base: '$base_ref' is not a commit"
short=$(git -C "$root" rev-parse --short=12 "$sha")
say "base $short $(git -C "$root" log -1 --format=%s "$sha") ($how)"
dirty=""
[ -n "$(git -C "$root" status --porcelain --untracked-files=no)" ] && dirty=" plus uncommitted changes"
say "new  $(git -C "$root" rev-parse --short=12 HEAD) $(git -C "$root" log -1 --format=%s HEAD)$dirty"

# ---- the new build: only checked ----
[ -d "$new_build" ] || die "new build '$new_build' not found: build first (deploy/build.sh)"
new_build="$(cd "$new_build" && pwd)"
need_bins=(world/og_sim)
[ $distributed -eq 1 ] && need_bins+=(world/og_world agents/og_agent agents/og_external_driver)
for b in "${need_bins[@]}"; do
  is_program "$new_build/$b" || die "new build: $new_build/$b not found: build first (deploy/build.sh)"
done
new_sim="$new_build/world/og_sim"
for b in "${need_bins[@]}"; do
  stale=$(find "$root/common" "$root/world" "$root/agents" "$root/idl" -type f \
    \( -name '*.cpp' -o -name '*.hpp' -o -name '*.idl' -o -name CMakeLists.txt \) \
    -newer "$new_build/$b" -print -quit 2>/dev/null || true)
  [ -z "$stale" ] || say "warning: ${stale#"$root/"} is newer than $new_build/$b; is the new build current?"
done

mkdir -p "$out"
out="$(cd "$out" && pwd)"

# ---- the base build ----
if [ -n "$base_build" ]; then
  [ -d "$base_build" ] || die "--base-build '$base_build' not found"
  base_build="$(cd "$base_build" && pwd)"
  # the base tree's scenario files, from the commit itself
  base_tree="$out/base-tree-$short"
  rm -rf -- "$base_tree"
  mkdir -p "$base_tree"
  git -C "$root" archive "$sha" deploy/scenarios | tar -x -C "$base_tree" \
    || die "cannot extract deploy/scenarios of $short"
  say "base build $base_build (given; assumed to be of $short)"
else
  wt="${TMPDIR:-/tmp}/og-compare-$short"
  if [ -e "$wt" ]; then
    have=$(git -C "$wt" rev-parse -q --verify HEAD 2>/dev/null) \
      || die "$wt exists but is no git worktree; remove it or use --base-build"
    [ "$have" = "$sha" ] \
      || die "$wt is at $(git -C "$wt" rev-parse --short=12 HEAD), not $short; remove it (git worktree remove --force '$wt')"
    [ "$(cd "$(git -C "$wt" rev-parse --git-common-dir)" && pwd)" = \
      "$(cd "$(git -C "$root" rev-parse --git-common-dir)" && pwd)" ] \
      || die "$wt is a checkout of another repository; remove it"
    [ -z "$(git -C "$wt" status --porcelain --untracked-files=no)" ] \
      || die "$wt has local changes, so it is not $short any more; remove it (git worktree remove --force '$wt')"
    say "base worktree $wt (reused)"
  else
    git -C "$root" worktree add --detach "$wt" "$sha" >/dev/null 2>"$out/worktree.log" \
      || { cat "$out/worktree.log" >&2; die "git worktree add failed (a stale entry? see git worktree prune)"; }
    say "base worktree $wt (new)"
  fi
  base_tree="$wt"
  base_build="$wt/build"
  log="$out/base-build.log"
  say "building og_sim og_world og_agent of $short in $base_build (-j $jobs, log $log)"
  t0=$SECONDS
  { cmake -S "$wt" -B "$base_build" -DCMAKE_BUILD_TYPE=Release \
      -DOG_BUILD_TESTS=OFF -DOG_BUILD_BENCHMARKS=OFF \
    && cmake --build "$base_build" --target og_sim og_world og_agent -j "$jobs"; } >"$log" 2>&1 \
    || { tail -n 30 "$log" >&2; die "the base build failed; see $log"; }
  say "base build done in $((SECONDS - t0)) s"
fi
base_sim="$base_build/world/og_sim"
is_program "$base_sim" || die "base build: $base_sim not found"

# ---- the scenarios both trees have ----
names=() only=()
for f in "$root"/deploy/scenarios/*.yaml; do
  [ -f "$f" ] || continue
  n=$(basename "$f")
  if [ -f "$base_tree/deploy/scenarios/$n" ]; then names+=("$n"); else only+=("$n (new only)"); fi
done
for f in "$base_tree"/deploy/scenarios/*.yaml; do
  [ -f "$f" ] || continue
  n=$(basename "$f")
  [ -f "$root/deploy/scenarios/$n" ] || only+=("$n (base only)")
done
[ ${#names[@]} -gt 0 ] || die "no scenario file is in both trees"
[ ${#only[@]} -eq 0 ] || say "not compared: ${only[*]}"
[ $((DOMAIN_BASE + ${#names[@]} - 1)) -le 232 ] || die "too many scenarios for distinct DDS domains"
say "${#names[@]} scenarios: ${names[*]%.yaml}; records in $out"
width=0  # of the name column: the longest scenario name
for f in "${names[@]}"; do n="${f%.yaml}"; [ "${#n}" -le "$width" ] || width=${#n}; done

total=0 identical=0 within=0 differ=0 failed=0
# report NAME WHAT VERDICT KIND: one result line; KIND identical|within|differ|failed
report() {
  printf "%-${width}s %-22s %s\n" "$1" "$2" "$3"
  total=$((total + 1))
  case "$4" in
    identical) identical=$((identical + 1)) ;;
    within) within=$((within + 1)) ;;
    failed) differ=$((differ + 1)); failed=$((failed + 1)) ;;
    *) differ=$((differ + 1)) ;;
  esac
}

# run_sim BIN SCENARIO DIR [ARGS...]: one og_sim run into DIR (emptied first),
# its output in DIR/run.log; the exit status of og_sim
run_sim() {
  local bin="$1" scen="$2" dir="$3"
  shift 3
  rm -rf -- "$dir"
  mkdir -p "$dir"
  local rc=0
  "$bin" --scenario "$scen" --out "$dir" --quiet "$@" >"$dir/run.log" 2>&1 || rc=$?
  [ $rc -eq 0 ] && [ -f "$dir/trajectory.csv" ] && return 0
  [ $rc -ne 0 ] || rc=1
  return $rc
}

# compare_pair NAME WHAT BASE.csv NEW.csv: compares and reports
compare_pair() {
  local verdict rc=0
  verdict=$(compare_csv "$3" "$4") || rc=$?
  case $rc in
    0) report "$1" "$2" "$verdict" identical ;;
    1) report "$1" "$2" "$verdict" within ;;
    3) report "$1" "$2" "FAILED: $verdict" failed ;;
    *) report "$1" "$2" "$verdict" differ ;;
  esac
}

# sim_pair NAME WHAT DIR [ARGS...]: base and new og_sim into DIR/base and DIR/new
sim_pair() {
  local n="$1" what="$2" dir="$3" rc=0
  shift 3
  run_sim "$base_sim" "$base_tree/deploy/scenarios/$n.yaml" "$dir/base" "$@" || rc=$?
  if [ $rc -ne 0 ]; then
    report "$n" "$what" "FAILED: base og_sim exited $rc (see $dir/base/run.log)" failed
    return 0
  fi
  run_sim "$new_sim" "$root/deploy/scenarios/$n.yaml" "$dir/new" "$@" || rc=$?
  if [ $rc -ne 0 ]; then
    report "$n" "$what" "FAILED: new og_sim exited $rc (see $dir/new/run.log)" failed
    return 0
  fi
  compare_pair "$n" "$what" "$dir/base/trajectory.csv" "$dir/new/trajectory.csv"
}

for f in "${names[@]}"; do
  n="${f%.yaml}"
  sim_pair "$n" "og_sim" "$out/$n"
  case "$n" in
    e2_heterogeneous|e3_l1_vs_l0|*robust*)
      for s in "${SEEDS[@]}"; do
        sim_pair "$n" "seed $s og_sim" "$out/$n/seed-$s" --seed "$s"
      done ;;
  esac
done

# stop_leftovers PIDFILE NAME: launch.sh stops its processes, but a process stuck
# at its exit (seen: og_agent deadlocked in DDS teardown) outlives it. Every
# process of PIDFILE ("ROLE PID" lines) still running one of the new build's
# programs after 10 s gets SIGTERM, then SIGKILL, and a warning.
stop_leftovers() {
  local role pid exe t rp left=()
  [ -f "$1" ] || return 0
  while read -r role pid; do
    [[ "$pid" =~ ^[0-9]+$ ]] || continue
    exe=$(readlink "/proc/$pid/exe" 2>/dev/null) || continue
    exe="${exe% (deleted)}"
    case "$exe" in "$new_build"/*|"$(cd -P "$new_build" && pwd)"/*) left+=("$role:$pid") ;; esac
  done <"$1"
  [ ${#left[@]} -gt 0 ] || return 0
  for t in $(seq 100); do
    local alive=()
    for rp in "${left[@]}"; do kill -0 "${rp#*:}" 2>/dev/null && alive+=("$rp"); done
    [ ${#alive[@]} -gt 0 ] || return 0
    [ "$t" -eq 100 ] || { sleep 0.1; continue; }
    for rp in "${alive[@]}"; do
      say "warning: $2: ${rp%%:*} (pid ${rp#*:}) still running 10 s after launch.sh; stopping it"
      kill -TERM "${rp#*:}" 2>/dev/null || true
    done
    sleep 2
    for rp in "${alive[@]}"; do kill -KILL "${rp#*:}" 2>/dev/null || true; done
  done
}

if [ $distributed -eq 1 ]; then
  i=0
  for f in "${names[@]}"; do
    n="${f%.yaml}"
    domain=$((DOMAIN_BASE + i))
    i=$((i + 1))
    dir="$out/$n/distributed"
    rm -rf -- "$dir"
    mkdir -p "$dir"
    if [ ! -f "$out/$n/base/trajectory.csv" ]; then
      report "$n" "distributed lockstep" "FAILED: no base og_sim record to compare with" failed
      continue
    fi
    rc=0
    "$root/deploy/launch.sh" --scenario "$root/deploy/scenarios/$f" --out "$dir" \
      --domain "$domain" --bin "$new_build" --pidfile "$dir/pids" >"$dir/launch.log" 2>&1 || rc=$?
    stop_leftovers "$dir/pids" "$n"
    if [ $rc -ne 0 ]; then
      report "$n" "distributed lockstep" \
        "FAILED: launch.sh exited $rc, domain $domain (see $dir/launch.log and $dir/logs/)" failed
      continue
    fi
    compare_pair "$n" "distributed lockstep" "$out/$n/base/trajectory.csv" "$dir/trajectory.csv"
  done
fi

elapsed=$((SECONDS - start))
[ $failed -eq 0 ] || say "$failed runs failed (counted as differ)"
say "records in $out; took $((elapsed / 60))m$((elapsed % 60))s"
echo "compare_records: $total comparisons, $identical identical, $within within $TOLERANCE, $differ differ"
[ $differ -eq 0 ]
