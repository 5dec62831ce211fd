#!/usr/bin/env bash
# The C-ABI tests under valgrind memcheck, against the release FMU binary.
#
#   scripts/valgrind.sh            # c_abi, complete_fmi, fmu_state, bad_input, conformance (200 random sequences per FMU), robustness
#   scripts/valgrind.sh c_abi      # only the named test binaries
#
# robustness runs its cases one by one, as its own child processes do (the case's test with ROBUSTNESS_CASE=…), against
# QuarterCar and Skyhook, through their FMI 2.0 and FMI 3.0 exports: forgotten_states (a master that never frees its FMU states: every byte
# must be freed with the instances) and the cases of bogus, stale and foreign handles and pointers
# (any read of freed or foreign memory is an error).
#
# Every test binary runs with --test-threads=1 under
#   valgrind --leak-check=full --error-exitcode=1 --errors-for-leak-kinds=definite,indirect
# so any invalid read or write, use of uninitialised memory, or definite or
# indirect leak fails the run. "Still reachable" blocks (the test harness,
# the dlopen'ed library that is never unloaded) are reported but are not errors.
# The summary lines of each binary are printed at the end; the full logs are
# in target/valgrind/<test>.log.
set -euo pipefail
cd "$(dirname "$0")/.."

command -v valgrind >/dev/null || { echo "valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
tests=("$@")
[ ${#tests[@]} -gt 0 ] || tests=(c_abi complete_fmi fmu_state bad_input conformance robustness)

cargo build --release --lib --quiet -p quartercar -p skyhook
export QUARTERCAR_SO="$PWD/target/release/libquartercar.so"
export SKYHOOK_SO="$PWD/target/release/libskyhook.so"
libs=("$QUARTERCAR_SO" "$SKYHOOK_SO")
# Each robustness case with its test (tests/robustness.rs), which its child process runs.
robustness_cases=(
    forgotten_states:states_never_freed_go_with_their_instance
    bogus_state_handles:invalid_state_handles_are_refused_without_a_crash
    other_instance_states:states_of_another_instance_are_usable_through_any_instance
    other_fmu_states:states_of_the_other_fmu_are_refused
    freed_instance:freed_and_bogus_instances_are_refused_without_a_crash
    two_threads:a_second_call_in_an_instance_is_refused
)
# conformance: a smaller random run (valgrind is some 30 times slower); it
# creates, serializes and frees thousands of FMU states.
export CONFORMANCE_SEQUENCES="${CONFORMANCE_SEQUENCES:-200}"
mkdir -p target/valgrind

failed=0
for t in "${tests[@]}"; do
    exe=$(cargo test --release --no-run --test "$t" --message-format=json 2>/dev/null |
        grep "\"name\":\"$t\"" | grep '"test":true' | sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -1)
    [ -n "$exe" ] || { echo "no test binary for $t" >&2; exit 2; }
    runs=("$t")
    if [ "$t" = robustness ]; then
        runs=()
        for c in "${robustness_cases[@]}"; do
            for k in 0 1; do runs+=("$c:$k:2" "$c:$k:3"); done
        done
    fi
    for run in "${runs[@]}"; do
        name="$t"
        env=()
        args=(--test-threads=1)
        if [ "$t" = robustness ]; then
            IFS=: read -r case_name test_name k fmi <<<"$run"
            name="robustness-$case_name-$k-fmi$fmi"
            env=(ROBUSTNESS_CASE="$case_name" ROBUSTNESS_FMU="$k" ROBUSTNESS_FMI="$fmi" ROBUSTNESS_LIB="${libs[$k]}"
                ROBUSTNESS_OTHER_LIB="${libs[$((1 - k))]}")
            args=("$test_name" --exact --nocapture --test-threads=1)
        fi
        log="target/valgrind/$name.log"
        echo "== $name: ${env[*]} valgrind --leak-check=full --error-exitcode=1 --errors-for-leak-kinds=definite,indirect $exe ${args[*]}"
        if env "${env[@]}" valgrind --leak-check=full --error-exitcode=1 --errors-for-leak-kinds=definite,indirect \
            --log-file="$log" "$exe" "${args[@]}" >"target/valgrind/$name.out" 2>&1; then
            status=passed
        else
            status=FAILED
            failed=1
        fi
        grep -h "test result\|robustness case" "target/valgrind/$name.out" || true
        grep -E "ERROR SUMMARY|definitely lost|indirectly lost|possibly lost|still reachable|All heap blocks were freed" "$log" |
            sed 's/^==[0-9]*== */   /'
        echo "   -> $status (log: $log)"
    done
done
exit $failed
