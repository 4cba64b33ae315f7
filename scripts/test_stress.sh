#!/usr/bin/env bash
# `make test-stress [RUNS=5]`: the test command RUNS times in a row in a clean clone of the
# current commit (its own .venv, set up from pip's cache) while one busy process keeps a core
# loaded; prints how many runs passed. Exit status 0 only if every run passed.
set -uo pipefail
runs=${1:-5}
repo=$(git rev-parse --show-toplevel)
commit=$(git -C "$repo" rev-parse HEAD)
work=$(mktemp -d -t ppts_stress.XXXXXX)
busy=''
cleanup() {
    [ -n "$busy" ] && kill "$busy" 2>/dev/null
    wait 2>/dev/null
    rm -rf "$work/clone"            # the logs stay in $work
}
trap cleanup EXIT INT TERM
git clone --quiet --no-hardlinks "$repo" "$work/clone" && git -C "$work/clone" checkout --quiet "$commit" \
    || { echo "test-stress: cannot clone $repo at $commit"; exit 2; }
# One core kept busy: a bounded loop (stops with the runs, at the latest after 40 min a run).
deadline=$((SECONDS + 2400 * runs))
( while [ "$SECONDS" -lt "$deadline" ]; do :; done ) &
busy=$!
passed=0
for i in $(seq 1 "$runs"); do
    log="$work/run_$i.log"
    start=$SECONDS
    if make -C "$work/clone" test PYTEST_ARGS="${PYTEST_ARGS:-}" > "$log" 2>&1; then
        passed=$((passed + 1)); result=passed
    else
        result="FAILED (log: $log)"
    fi
    summary=$(grep -E "[0-9]+ (passed|failed)" "$log" | tail -n 1)
    echo "test-stress: run $i/$runs $result in $((SECONDS - start)) s: ${summary:-$(tail -n 1 "$log")}"
    grep -E '^(FAILED|ERROR) ' "$log" | sed 's/^/    /'
done
echo "test-stress: $passed of $runs runs passed (commit ${commit:0:7}, one core kept busy)"
[ "$passed" -eq "$runs" ]
