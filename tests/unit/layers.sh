#!/usr/bin/env bash
# The layers of the build: which folder's headers each CMake target exposes
# (og_headers, the top-level CMakeLists.txt) and which targets it links, read from a
# configure of the repository, never from a list kept by hand.
#
#   bash tests/unit/layers.sh [REPO_ROOT]   check every include (default: the
#                                           repository this script is in)
#   bash tests/unit/layers.sh --self-test   plant an upward include in a copy
#                                           of the repository: the check fails
#   bash tests/unit/layers.sh --print [REPO_ROOT]
#                                           print the targets bottom-up with
#                                           what each links (deploy/layers.sh)
#
# How: a configure of REPO_ROOT into a scratch folder gives the link graph
# (`cmake --graphviz`: every target, every link and its visibility), the
# sources of each compiled target (CMake's file API, codemodel-v2) and the
# headers each target exposes (the folder og_headers fills,
# <build>/include/<target>/). Then every `#include "..."` of every tracked
# .hpp/.h/.cpp/.c/.cxx file under common/, world/, agents/ and tests/ must name
# a header that the including file's target sees:
#   - a source file of target T (the file API says which): T's own headers, or
#     those of a target T links (any visibility), or what those re-export
#     through their PUBLIC/INTERFACE links;
#   - a header exposed by library T: T's own headers or what T's PUBLIC and
#     INTERFACE links bring (a header may not lean on a PRIVATE link: whoever
#     includes it would not see that folder); a header of an executable, like
#     a source of it;
#   - a header no target exposes (a test's helper next to the tests) is
#     checked with the visibility of each source that includes it;
#   - an include of a file in the includer's own folder is fine; "../" is not.
# It also fails if any compiled target has a folder of the source tree on its
# include path (only the build tree's og_headers folders, or generated code in
# the build tree, may be there), since such a folder would let any include
# through.
#
# And common/README.md's table of the layers (a code block starting "layer
# target") must be what `deploy/layers.sh` prints (but for the Cyclone DDS
# lines, which only a host with Cyclone DDS has).
#
# Each failure is printed as `file:line: ...`, saying which target exposes the
# header and whether the include goes up a layer (the exposing target links
# the includer's) or into a target not linked; exit status 1 if there is any.
# Needs bash, cmake and python3 (standard library); without python3 or cmake
# it exits 77, which ctest reports as skipped.
set -u

usage() { sed -n '2,/^set -u/p' "${BASH_SOURCE[0]}" | sed '$d' | sed 's/^# \{0,1\}//'; }

script_path=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")
default_root=$(cd "$(dirname "$script_path")/../.." && pwd)

mode=check
case "${1:-}" in
  -h|--help) usage; exit 0 ;;
  --self-test) mode=self-test; shift ;;
  --print) mode=print; shift ;;
esac
root=$(cd "${1:-$default_root}" && pwd) || exit 2

command -v python3 >/dev/null || { echo "layers.sh: python3 not found: skipped"; exit 77; }
command -v cmake >/dev/null || { echo "layers.sh: cmake not found: skipped"; exit 77; }

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

# configure SRC into BUILD with the graph and the file API's code model
configure() {  # configure SRC BUILD [cmake options...]
  local src=$1 build=$2; shift 2
  mkdir -p "$build/.cmake/api/v1/query"
  : >"$build/.cmake/api/v1/query/codemodel-v2"
  # one graph file, not one per target
  printf 'set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)\nset(GRAPHVIZ_GENERATE_DEPENDERS FALSE)\n' \
    >"$build/CMakeGraphVizOptions.cmake"
  if ! cmake -S "$src" -B "$build" "--graphviz=$build/layers.dot" "$@" >"$build/configure.log" 2>&1; then
    cat "$build/configure.log" >&2
    echo "layers.sh: configuring $src failed" >&2
    return 2
  fi
}

analyse() {  # analyse MODE SRC BUILD
  python3 - "$@" <<'PY'
import json, os, re, subprocess, sys
from collections import defaultdict

mode, src, build = sys.argv[1], os.path.realpath(sys.argv[2]), os.path.realpath(sys.argv[3])

# --- the link graph: cmake --graphviz ----------------------------------------
# nodes: "nodeN" [ label = "name", shape = ... ];  edges: "nodeA" -> "nodeB"
# [ style = dotted ] with no style a PUBLIC link, dashed INTERFACE, dotted
# PRIVATE (the legend of the file says so)
kinds = {"egg": "executable", "octagon": "static", "doubleoctagon": "shared",
         "tripleoctagon": "module", "pentagon": "interface", "hexagon": "object",
         "septagon": "external", "box": "custom"}
names, kind, links = {}, {}, defaultdict(list)  # links[t] = [(dep, visibility)]
node_re = re.compile(r'^\s*"(node\d+)" \[ label = "((?:[^"\\]|\\.)*)", shape = (\w+) \];')
edge_re = re.compile(r'^\s*"(node\d+)" -> "(node\d+)"(?: \[ style = (\w+) \])?')
with open(os.path.join(build, "layers.dot")) as f:
    for line in f:
        m = node_re.match(line)
        if m:
            names[m[1]] = m[2].replace('\\"', '"')
            kind[m[2]] = kinds.get(m[3], m[3])
            continue
        m = edge_re.match(line)
        if m and m[1] in names and m[2] in names:
            vis = {None: "public", "solid": "public", "dashed": "interface",
                   "dotted": "private"}.get(m[3], m[3])
            links[names[m[1]]].append((names[m[2]], vis))

# --- what each target exposes: <build>/include/<target>/ (og_headers) --------
farm = os.path.join(build, "include")
exposes = defaultdict(set)   # target -> relative names ("cost", "world/referee.hpp")
owner_of = []                # (real source path, target, exposed name)
if os.path.isdir(farm):
    for t in sorted(os.listdir(farm)):
        for dirpath, dirnames, filenames in os.walk(os.path.join(farm, t)):
            for e in dirnames + filenames:
                p = os.path.join(dirpath, e)
                if os.path.islink(p):
                    rel = os.path.relpath(p, os.path.join(farm, t))
                    exposes[t].add(rel)
                    owner_of.append((os.path.realpath(p), t, rel))
            dirnames[:] = [d for d in dirnames if not os.path.islink(os.path.join(dirpath, d))]
project = set(exposes)  # the project's own targets: those that expose headers ...

# --- sources and include paths of compiled targets: the file API ------------
reply = os.path.join(build, ".cmake", "api", "v1", "reply")
sources = defaultdict(set)   # real source path -> targets compiling it
include_dirs = {}            # target -> [real include paths]
test_targets = set()         # defined under tests/
index = [f for f in os.listdir(reply) if f.startswith("index-")]
with open(os.path.join(reply, sorted(index)[-1])) as f:
    idx = json.load(f)
cm = next(r for r in idx["reply"].values() if isinstance(r, dict) and r.get("kind") == "codemodel")
with open(os.path.join(reply, cm["jsonFile"])) as f:
    codemodel = json.load(f)
for cfg in codemodel["configurations"][:1]:
    for tref in cfg["targets"]:
        with open(os.path.join(reply, tref["jsonFile"])) as f:
            tgt = json.load(f)
        name = tgt["name"]
        if (os.path.realpath(os.path.join(src, tgt["paths"]["source"])) + os.sep).startswith(src + os.sep):
            project.add(name)  # ... and every target defined in the tree
        if tgt["paths"]["source"].split("/")[0] == "tests":
            test_targets.add(name)
        for s in tgt.get("sources", []):
            p = s["path"]
            p = os.path.realpath(p if os.path.isabs(p) else os.path.join(src, p))
            sources[p].add(name)
        include_dirs[name] = sorted({os.path.realpath(i["path"])
                                     for g in tgt.get("compileGroups", []) for i in g.get("includes", [])})
# --- closure ------------------------------------------------------------------
usage_memo = {}
def usage(t):
    """what a target's headers bring to whoever links it: its own and its
    PUBLIC/INTERFACE links' usage, transitively"""
    if t not in usage_memo:
        usage_memo[t] = {t}  # a cycle of links ends here
        seen = {t}
        for d, vis in links.get(t, []):
            if vis in ("public", "interface"):
                seen |= usage(d)
        usage_memo[t] = seen
    return usage_memo[t]

def visible_to_sources(t):
    seen = {t}
    for d, _ in links.get(t, []):
        seen |= usage(d)
    return seen

def above(t):
    """every target that links t, directly or not"""
    out, todo = set(), [t]
    while todo:
        x = todo.pop()
        for y, ds in links.items():
            if y not in out and any(d == x for d, _ in ds):
                out.add(y); todo.append(y)
    return out

def covers(exposed, inc):
    return any(inc == e or inc.startswith(e + "/") for e in exposed)

def providers(inc):
    return sorted(t for t in exposes if covers(exposes[t], inc))

# =============================================================================
def layers_table():
    """the targets bottom up (not the tests' own), what each exposes and links"""
    level = {}
    def lev(t):
        if t not in level:
            level[t] = 0
            level[t] = 1 + max((lev(d) for d, _ in links.get(t, []) if d in project), default=-1)
        return level[t]
    shown = sorted((t for t in project if kind.get(t) not in (None, "custom") and t not in test_targets),
                   key=lambda t: (lev(t), t))
    def headers(t):
        return " ".join(sorted(e + ("/" if os.path.isdir(os.path.join(farm, t, e)) else "")
                               for e in exposes.get(t, []))) or "-"
    rows = [("layer", "target", "kind", "headers", "links")]
    for t in shown:
        ours_first = sorted(links.get(t, []), key=lambda dv: (dv[0] not in project, dv[0]))
        pub = [d for d, v in ours_first if v != "private"]
        priv = [d for d, v in ours_first if v == "private"]
        if kind[t] == "executable":
            pub, priv = pub + priv, []  # an executable has no users: all its links are its own
        ln = " ".join(pub) + (("  (private: " + " ".join(priv) + ")") if priv else "")
        rows.append((str(lev(t)), t, kind[t], headers(t), ln.strip() or "-"))
    w = [max(len(r[i]) for r in rows) for i in range(4)]
    return [f"{r[0]:>{w[0]}}  {r[1]:<{w[1]}}  {r[2]:<{w[2]}}  {r[3]:<{w[3]}}  {r[4]}".rstrip() for r in rows]

if mode == "print":
    print("\n".join(layers_table()))
    sys.exit(0)

# =============================================================================
failures, checked_includes = [], 0

def real(p):
    return os.path.realpath(p)

def owner(path):
    """(target, exposed name of this file) if a target exposes it"""
    for target_path, t, rel in owner_of:
        if path == target_path:
            return t, rel
        if path.startswith(target_path + os.sep):
            return t, os.path.join(rel, os.path.relpath(path, target_path))
    return None

include_re = re.compile(r'^\s*#\s*include\s+"([^"]+)"')
def includes(path):
    out = []
    with open(path, errors="replace") as f:
        for n, line in enumerate(f, 1):
            m = include_re.match(line)
            if m:
                out.append((n, m[1]))
    return out

def rel(p):
    return os.path.relpath(p, src)

def check_file(path, who, visible, farm_name=None, own=None, reached=None):
    """check the includes of `path` as seen by target `who`, which sees the
    targets `visible`; farm_name: the file's exposed name if `own` (the exposing
    target's names) exposes it; reached: unowned headers already followed"""
    global checked_includes
    for n, inc in includes(path):
        checked_includes += 1
        where = f"{rel(path)}:{n}: #include \"{inc}\""
        if ".." in inc.split("/"):
            failures.append(f"{where} climbs out of its folder: include it as \"folder/file\" "
                            "from a target this one links")
            continue
        # a file of the includer's own folder (as the compiler sees that folder)
        here = os.path.join(os.path.dirname(path), inc)
        if os.path.isfile(here):
            if farm_name is None or covers(own, os.path.join(os.path.dirname(farm_name), inc)):
                h = real(here)
                if owner(h) is None and reached is not None and h not in reached:
                    reached.add(h)
                    check_file(h, who, visible, reached=reached)
                continue
        ps = providers(inc)
        if not ps:
            failures.append(f"{where}: no target exposes it (og_headers in the CMakeLists "
                            "of the folder that holds it)")
            continue
        if any(p in visible for p in ps):
            continue
        ups = [p for p in ps if p in above(who)]
        if ups:
            failures.append(f"{where} goes up a layer: {' '.join(ups)} (which exposes it) "
                            f"links {who}, directly or not")
        else:
            failures.append(f"{where}: it is {' or '.join(ps)}'s, which {who} does not link"
                            + ("" if farm_name is None else " PUBLIC") +
                            " (link it, or move the code to where it belongs)")

def tracked_files():
    try:
        out = subprocess.run(["git", "-C", src, "ls-files", "--cached", "--others", "--exclude-standard",
                              "common", "world", "agents", "tests"],
                             capture_output=True, text=True, check=True).stdout.split()
        if out:
            return [os.path.join(src, p) for p in out]
    except (OSError, subprocess.CalledProcessError):
        pass
    out = []
    for top in ("common", "world", "agents", "tests"):
        for dirpath, _, filenames in os.walk(os.path.join(src, top)):
            out += [os.path.join(dirpath, f) for f in filenames]
    return out

code = [real(p) for p in tracked_files()
        if p.endswith((".hpp", ".h", ".cpp", ".c", ".cxx")) and os.path.isfile(p)]
headers = [p for p in code if p.endswith((".hpp", ".h"))]
reached, skipped = set(), []
for p in code:
    if p.endswith((".hpp", ".h")):
        continue
    ts = sources.get(p)
    if not ts:
        skipped.append(rel(p))  # not built in this configure (e.g. Cyclone DDS absent)
        continue
    for t in sorted(ts):
        check_file(p, t, visible_to_sources(t), reached=reached)
unowned = []
for h in headers:
    o = owner(h)
    if o is None:
        if h not in reached:
            unowned.append(rel(h))
        continue
    t, name = o
    vis = visible_to_sources(t) if kind.get(t) == "executable" else usage(t)
    check_file(h, t, vis, farm_name=name, own=exposes[t], reached=reached)

# no folder of the source tree on any include path: og_headers' folders only
for t, dirs in sorted(include_dirs.items()):
    for d in dirs:
        if (d == src or d.startswith(src + os.sep)) and not (d == build or d.startswith(build + os.sep)):
            failures.append(f"target {t} has the source folder {rel(d) or '.'} on its include path: "
                            "expose headers with og_headers (the top-level CMakeLists.txt)")

# common/README.md shows the table deploy/layers.sh prints: still this one?
# (the Cyclone DDS lines only where it is installed, so they are not compared)
readme = os.path.join(src, "common", "README.md")
def no_cyclone(lines):
    return [l for l in lines if "cyclone" not in l]
if os.path.isfile(readme):
    text = open(readme).read()
    m = re.search(r"^```\n(layer  target .*?)^```", text, re.S | re.M)
    want = no_cyclone(layers_table())
    if not m:
        failures.append("common/README.md: no table of the layers (a code block starting "
                        "\"layer  target\"): paste the output of deploy/layers.sh")
    elif no_cyclone(m[1].rstrip("\n").split("\n")) != want:
        got = no_cyclone(m[1].rstrip("\n").split("\n"))
        diff = [f"  README: {a}\n  build:  {b}" for a, b in zip(got + [""] * len(want), want + [""] * len(got))
                if a != b][:3]
        failures.append("common/README.md: the table of the layers differs from the build's; "
                        "paste the output of deploy/layers.sh. First differences:\n" + "\n".join(diff))

for f in failures:
    print(f)
for s in skipped:
    print(f"note: {s} is not compiled in this configure: not checked")
for u in unowned:
    print(f"note: {u} is neither exposed by a target nor included by a compiled file: not checked")
print(f"layers: {len(failures)} failure(s); {checked_includes} includes of {len(code)} files, "
      f"{len(exposes)} targets exposing headers, {sum(len(v) for v in links.values())} links")
sys.exit(1 if failures else 0)
PY
}

case $mode in
  print)
    configure "$root" "$scratch/build" -DOG_BUILD_TESTS=OFF -DOG_BUILD_BENCHMARKS=OFF || exit 2
    analyse print "$root" "$scratch/build"
    ;;
  check)
    configure "$root" "$scratch/build" -DOG_BUILD_TESTS=ON -DOG_BUILD_BENCHMARKS=ON || exit 2
    analyse check "$root" "$scratch/build"
    ;;
  self-test)
    # a copy of the tree (git's files); the check passes on it, then fails
    # once a header of cost/ includes from episode/ (above it), once a unit
    # test includes dds/ (not linked), once common/README.md's table of the
    # layers lacks a line, once og_cost puts common/ on its include path
    copy=$scratch/repo
    mkdir -p "$copy"
    if git -C "$root" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
      (cd "$root" && git ls-files -z --cached --others --exclude-standard |
         tar --null -T - --ignore-failed-read -cf - 2>/dev/null) | (cd "$copy" && tar -xf -)
    else
      (cd "$root" && tar --exclude=./build --exclude=./.git -cf - .) | (cd "$copy" && tar -xf -)
    fi
    status=0
    expect() {  # expect WHAT PATTERN: the check fails and prints PATTERN
      local out rc
      out=$(analyse check "$copy" "$scratch/build" 2>&1); rc=$?
      if [ $rc -ne 1 ] || ! grep -q -- "$2" <<<"$out"; then
        echo "self-test FAILED: $1: status $rc, expected 1 and a line matching '$2'; got:"
        echo "$out"
        status=1
      else
        echo "ok: $1: $(grep -- "$2" <<<"$out" | head -n 1)"
      fi
    }
    configure "$copy" "$scratch/build" -DOG_BUILD_TESTS=ON -DOG_BUILD_BENCHMARKS=OFF || exit 2
    out=$(analyse check "$copy" "$scratch/build" 2>&1) ||
      { echo "self-test FAILED: the unchanged copy does not pass:"; echo "$out"; exit 1; }
    echo "ok: the unchanged copy passes"
    # plant in whatever files cost/ and the unit tests have at the time
    cost_h=$(ls "$copy"/common/cost/*.hpp | head -n 1)
    cp "$cost_h" "$scratch/planted"
    printf '#include "episode/problem.hpp"\n' >>"$cost_h"
    expect "cost/ including episode/" \
      "${cost_h#"$copy/"}:[0-9]*: #include \"episode/problem.hpp\" goes up a layer: og_episode"
    cp "$scratch/planted" "$cost_h"
    unit_cpp=$(grep -L '#include "dds/' "$copy"/tests/unit/*_test.cpp | head -n 1)
    printf '#include "dds/participant.hpp"\n' >>"$unit_cpp"
    expect "a unit test including dds/" \
      "${unit_cpp#"$copy/"}:[0-9]*: #include \"dds/participant.hpp\": it is og_dds's, which [a-z_]* does not link"
    sed -i '$d' "$unit_cpp"
    cp "$copy/common/README.md" "$scratch/planted"
    sed -i '/^ *[0-9]*  og_cost  /d' "$copy/common/README.md"
    expect "the README's table of the layers without og_cost" \
      "common/README.md: the table of the layers differs from the build's"
    cp "$scratch/planted" "$copy/common/README.md"
    printf 'target_include_directories(og_cost PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})\n' >>"$copy/common/CMakeLists.txt"
    configure "$copy" "$scratch/build" -DOG_BUILD_TESTS=ON -DOG_BUILD_BENCHMARKS=OFF || exit 2
    expect "a source folder on an include path" 'target og_cost has the source folder common on its include path'
    exit $status
    ;;
esac
