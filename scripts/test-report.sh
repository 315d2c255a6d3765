#!/usr/bin/env bash
# Prints the table of what ran and what did not, at the end of scripts/test, from what it
# recorded in DIR:
#   DIR/rows          KIND<TAB>name<TAB>status<TAB>time, KIND one of phase, tool (a tool the
#                     tests need: installed or missing), failure (what fails the command)
#   DIR/pytest.tsv    file<TAB>passed<TAB>failed<TAB>skipped<TAB>errors<TAB>first skip reason
#                     (tests/conftest.py)
#   DIR/hardening.log scripts/hardening's output: its "!! WARNING: ... SKIPPED" lines
#   DIR/importers.err scripts/importers-toolchain.sh's messages: its "!!   - what" lines
# A part that is not there (the command stopped before it) is reported as not run.
#
# usage: scripts/test-report.sh DIR
set -uo pipefail
dir=${1:?usage: scripts/test-report.sh DIR}
row() { printf '  %-58s %s\n' "$1" "$2"; }

echo
echo "== what ran and what did not"
# rows of one kind: name, status[, time]
rows() {
    [[ -f $dir/rows ]] || return 0
    local kind name status time
    while IFS=$'\t' read -r kind name status time; do
        [[ $kind == "$1" ]] && row "$2$name" "$status${time:+, $time}"
    done <"$dir/rows"
}
rows phase ""
rows tool "tool: "
if [[ -f $dir/importers.err ]]; then
    grep '^!!   - ' "$dir/importers.err" | sed 's/^!!   - /    importers-toolchain: /'
fi
rows failure "FAILED: "
if [[ -f $dir/pytest.tsv ]]; then
    total=(0 0 0 0)
    while IFS=$'\t' read -r file passed failed skipped errors reason; do
        total=($((total[0] + passed)) $((total[1] + failed)) $((total[2] + skipped)) $((total[3] + errors)))
        status="$passed passed"
        [[ $failed == 0 ]] || status+=", $failed FAILED"
        [[ $errors == 0 ]] || status+=", $errors ERRORS"
        [[ $skipped == 0 ]] || status+=", $skipped SKIPPED: ${reason:0:90}"
        row "pytest $file" "$status"
    done <"$dir/pytest.tsv"
    row "pytest, all files" "${total[0]} passed, ${total[1]} failed, ${total[2]} skipped, ${total[3]} errors"
else
    row "pytest" "not run"
fi
if [[ -f $dir/hardening.log ]]; then
    if grep -q '^!! WARNING' "$dir/hardening.log"; then
        grep '^!! WARNING' "$dir/hardening.log" | sed 's/^!! WARNING: /hardening SKIPPED: /' |
            while IFS= read -r line; do row "${line%%:*}" "${line#*: }"; done
    else
        row "hardening: fuzz, ASan/LSan, valgrind, TSan" "none skipped"
    fi
else
    row "hardening" "not run"
fi
