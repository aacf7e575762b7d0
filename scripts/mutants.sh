#!/usr/bin/env bash
# Mutation check (issue 17, part 5): do the tests catch real bugs? Each
# mutant of scripts/mutants.list is one plausible bug (a sign, a transpose,
# an off-by-one, a dropped check) planted in one file. For each, this script
#   1. applies it in a scratch worktree of the committed HEAD (your working
#      tree is never touched: commit what you want checked),
#   2. rebuilds only the test targets the entry names, in one build directory
#      reused across mutants and runs (each mutant costs one incremental build),
#   3. runs the tests the entry names (a ctest regex), and
#   4. reverts the file,
# then reports each mutant killed (a named test failed), survived (they all
# passed: the tests miss that bug) or invalid (it did not build, which says
# nothing about the tests), and the score killed / (killed + survived).
# Before the mutants, the unmutated tree must build and pass every named test
# (baseline); otherwise a "kill" would mean nothing.
#
#   scripts/mutants.sh [ID...]     all mutants, or the ones named
#
# Environment: ROTAHRS_MUTANTS_LIST (default scripts/mutants.list),
# ROTAHRS_MUTANTS_DIR (scratch tree and build, default build/mutants),
# ROTAHRS_MUTANTS_JOBS (build jobs, default 2), ROTAHRS_MUTANTS_TIMEOUT
# (seconds per test, default 300). Exit status: 0 when every mutant was
# killed, 1 when one survived or was invalid, 2 on a broken list or baseline.
#
# List format: blocks of "key: value" lines separated by blank lines; '#'
# starts a comment line. Keys: id, file (from the repository root), from (a
# snippet that occurs exactly once in the file, one line), to (its
# replacement), targets (CMake targets to build, space-separated), tests (the
# ctest -R regex that should kill it), why (the bug, one line).
set -uo pipefail
shopt -u patsub_replacement 2>/dev/null || true  # a & in a replacement stays a &
repo=$(cd "$(dirname "$0")/.." && pwd)
list=${ROTAHRS_MUTANTS_LIST:-$repo/scripts/mutants.list}
work=${ROTAHRS_MUTANTS_DIR:-$repo/build/mutants}
jobs=${ROTAHRS_MUTANTS_JOBS:-2}
timeout_s=${ROTAHRS_MUTANTS_TIMEOUT:-300}
tree=$work/tree
build=$work/build
mkdir -p "$work"
# One run at a time on a scratch tree and build.
exec 9>"$work/lock"
flock -n 9 || {
  echo "mutants.sh: another run uses $work" >&2
  exit 2
}
log=$work/log.txt
: >"$log"

die() {
  echo "mutants.sh: $*" >&2
  exit 2
}

# 1. The list, into parallel arrays.
ids=() files=() froms=() tos=() targets=() tests=() whys=()
flush() {
  [ -z "${m_id:-}" ] && return
  for k in m_file m_from m_to m_targets m_tests m_why; do
    [ -n "${!k:-}" ] || die "$list: mutant '$m_id' has no '${k#m_}'"
  done
  ids+=("$m_id") files+=("$m_file") froms+=("$m_from") tos+=("$m_to")
  targets+=("$m_targets") tests+=("$m_tests") whys+=("$m_why")
  m_id='' m_file='' m_from='' m_to='' m_targets='' m_tests='' m_why=''
}
m_id=''
while IFS= read -r line || [ -n "$line" ]; do
  case "$line" in
    '#'*) continue ;;
    '') flush ;;
    *': '* | *':')
      key=${line%%:*} value=${line#*:} value=${value# }
      case "$key" in
        id | file | from | to | targets | tests | why) printf -v "m_$key" '%s' "$value" ;;
        *) die "$list: unknown key '$key'" ;;
      esac
      ;;
    *) die "$list: not a 'key: value' line: $line" ;;
  esac
done <"$list"
flush
[ ${#ids[@]} -gt 0 ] || die "$list: no mutants"

# Which to run: all, or the ids named on the command line.
selected=()
for i in "${!ids[@]}"; do
  if [ $# -eq 0 ]; then
    selected+=("$i")
  else
    for want in "$@"; do [ "$want" = "${ids[$i]}" ] && selected+=("$i"); done
  fi
done
[ ${#selected[@]} -gt 0 ] || die "no mutant of that id in $list"

# 2. The scratch worktree at HEAD (made once, moved to HEAD on later runs), and its build.
head=$(git -C "$repo" rev-parse HEAD)
if [ ! -e "$tree/.git" ]; then
  git -C "$repo" worktree add --detach "$tree" "$head" >>"$log" 2>&1 || die "cannot add the worktree $tree"
fi
git -C "$tree" reset -q --hard && git -C "$tree" checkout -q --detach "$head" || die "cannot move $tree to $head"
# Every DDS participant the tests start stays on loopback.
export CYCLONEDDS_URI="file://$tree/config/cyclonedds-loopback.xml"
if [ ! -f "$build/CMakeCache.txt" ]; then
  # Release as CI; no -Werror: a mutant that only warns must still run.
  nice -n 10 cmake -S "$tree" -B "$build" -DCMAKE_BUILD_TYPE=Release -DROTAHRS_BUILD_BENCH=OFF >>"$log" 2>&1 ||
    die "cmake configure failed (see $log)"
fi

# Each entry's snippet occurs exactly once in its file (checked before anything runs).
for i in "${selected[@]}"; do
  f=$tree/${files[$i]}
  [ -f "$f" ] || die "${ids[$i]}: no file ${files[$i]}"
  text=$(<"$f")
  [[ $text == *"${froms[$i]}"* ]] || die "${ids[$i]}: snippet not found in ${files[$i]}: ${froms[$i]}"
  rest=${text#*"${froms[$i]}"}
  [[ $rest == *"${froms[$i]}"* ]] && die "${ids[$i]}: snippet occurs more than once in ${files[$i]}"
done

build_targets() { # targets...
  # shellcheck disable=SC2086
  nice -n 10 cmake --build "$build" -j"$jobs" --target "$@" >>"$log" 2>&1
}
run_tests() { # ctest arguments selecting the tests
  (cd "$build" && nice -n 10 ctest "$@" -LE long --no-tests=error --timeout "$timeout_s" --output-on-failure) \
    >>"$log" 2>&1
}

# 3. Baseline: every named target builds and every named test passes unmutated.
all_targets=()
for i in "${selected[@]}"; do
  read -ra t <<<"${targets[$i]}"
  all_targets+=("${t[@]}")
done
mapfile -t all_targets < <(printf '%s\n' "${all_targets[@]}" | sort -u)
echo "== baseline: building ${all_targets[*]}"
build_targets "${all_targets[@]}" || die "the unmutated tree does not build (see $log)"
# Each distinct regex once (CMake's regex takes too few groups for one
# alternation of them all, and ctest's test numbers change with discovery).
mapfile -t regexes < <(for i in "${selected[@]}"; do printf '%s\n' "${tests[$i]}"; done | sort -u)
for r in "${regexes[@]}"; do
  echo "== baseline: running $r"
  run_tests -R "$r" || die "a test of '$r' fails without any mutant (see $log)"
done

# 4. The mutants.
killed=0 survived=0 invalid=0
report=$work/report.txt
: >"$report"
for i in "${selected[@]}"; do
  id=${ids[$i]} f=$tree/${files[$i]}
  start=$(date +%s)
  echo "== mutant $id (${files[$i]}): ${whys[$i]}" | tee -a "$log"
  text=$(<"$f")
  printf '%s\n' "${text/"${froms[$i]}"/"${tos[$i]}"}" >"$f"
  read -ra t <<<"${targets[$i]}"
  if ! build_targets "${t[@]}"; then
    status=invalid
    invalid=$((invalid + 1))
  elif run_tests -R "${tests[$i]}"; then
    status=SURVIVED
    survived=$((survived + 1))
  else
    status=killed
    killed=$((killed + 1))
  fi
  git -C "$tree" checkout -q -- "${files[$i]}"
  line=$(printf '%-28s %-9s %4ss  %s' "$id" "$status" "$(($(date +%s) - start))" "${whys[$i]}")
  echo "$line" | tee -a "$report"
done
# The tree back as HEAD built (the next run's first build is then incremental too).
build_targets "${all_targets[@]}" || true

judged=$((killed + survived))
echo
echo "mutants: ${#selected[@]}, killed $killed, survived $survived, invalid $invalid"
if [ "$judged" -gt 0 ]; then
  echo "score: $killed / $judged = $((100 * killed / judged)) %"
fi
echo "report: $report, build and test output: $log"
[ "$survived" -eq 0 ] && [ "$invalid" -eq 0 ]
