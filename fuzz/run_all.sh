#!/bin/sh
# Runs the fuzz targets one after another at the lowest priority, so the rest
# of the machine's work goes on (docs/testing.md, "Fuzzing").
#
#   fuzz/run_all.sh [RUNS] [TARGET...]     (default: 10000000 runs, every target)
#   MAX_TIME=SECONDS fuzz/run_all.sh ...    (also stop each target after SECONDS)
#   NICE=N fuzz/run_all.sh ...              (priority, default 19: the lowest)
#
# libFuzzer's -timeout counts wall time: at nice 19, other work that fills both cores
# (a parallel rustc) can starve the fuzzer for seconds and stop the run with a false
# "timeout" (docs/testing.md, "Session 12"); give NICE=0 for a long run on a busy machine.
#
# Each target: `RUSTC_BOOTSTRAP=1 nice -n $NICE cargo fuzz run TARGET -s none --
# -runs=RUNS`; its output goes to fuzz/logs/TARGET.log, and one summary line
# (target, executions, execs/s, exit status, seconds) is appended to
# fuzz/logs/summary.tsv. The corpus grows in fuzz/corpus/TARGET, crashes land in
# fuzz/artifacts/TARGET. Run from anywhere; stop with `kill -- -PID` of the job.
set -u
cd "$(dirname "$0")"
RUNS=${1:-10000000}
MAX_TIME=${MAX_TIME:-0}
NICE=${NICE:-19}
[ $# -gt 0 ] && shift
TARGETS=${*:-"parse_script token_stream parse_tokens session_lines session_fast session_threads mediapipe_lines mediapipe_typed real_hands scene ir calibration circle_arena circle_robot_lines tactile_config tactile_forces"}
mkdir -p logs
for t in $TARGETS; do
    start=$(date +%s)
    # Seed inputs kept in the repository (fuzz/seeds/TARGET), read besides the corpus.
    seeds=""
    [ -d "seeds/$t" ] && seeds="seeds/$t"
    mkdir -p "corpus/$t"
    RUSTC_BOOTSTRAP=1 nice -n "$NICE" cargo fuzz run "$t" -s none "corpus/$t" $seeds -- \
        -runs="$RUNS" -max_total_time="$MAX_TIME" -print_final_stats=1 -timeout=10 -rss_limit_mb=2048 \
        >"logs/$t.log" 2>&1
    rc=$?
    end=$(date +%s)
    execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "logs/$t.log" | tail -1)
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "logs/$t.log" | tail -1)
    if [ -z "$execs" ]; then
        # stopped or crashed before the final stats: the last status line
        execs=$(grep -o '^#[0-9]*' "logs/$t.log" | tail -1 | tr -d '#')
        rate=$(grep -o 'exec/s: [0-9]*' "logs/$t.log" | tail -1 | sed 's/exec\/s: //')
    fi
    printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$t" "${execs:-0}" "${rate:-0}" "$rc" "$((end - start))" "$(date -u +%FT%TZ)" >>logs/summary.tsv
done
