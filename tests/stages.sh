# Sourced by tests/run-all.sh: timed stages in the foreground, jobs in the background, and one
# table of durations at the end (also when a stage fails). Needs $LOGS, a folder for the
# background jobs' logs.
#
#   stage NAME ... stage_end        a foreground stage; prints its duration at the end
#   background NAME CMD [ARG...]    CMD under nice, output to $LOGS/NAME.log
#   join NAME                       waits for NAME, prints its whole log and duration, fails if it did

STAGE_NAMES=()
STAGE_SECONDS=()
STAGE_NAME=""
STAGE_T0=0
RUN_T0=$(date +%s)
declare -A BG_PID BG_T0

stage() {
  STAGE_NAME="$1"
  STAGE_T0=$(date +%s)
  printf '\n=== %s (%s UTC)\n' "$1" "$(date -u +%H:%M:%S)"
}

stage_end() {
  local s=$(( $(date +%s) - STAGE_T0 ))
  STAGE_NAMES+=("$STAGE_NAME")
  STAGE_SECONDS+=("$s")
  printf '=== %s: done in %s\n' "$STAGE_NAME" "$(mmss "$s")"
  STAGE_NAME=""
}

# Ends a background job and everything it started (cargo, rustc, apt), children first.
kill_tree() {
  local child
  for child in $(pgrep -P "$1" 2>/dev/null); do kill_tree "$child"; done
  kill "$1" 2>/dev/null || true
}

mmss() { printf '%d min %02d s' $(( $1 / 60 )) $(( $1 % 60 )); }

background() {
  local name="$1"
  shift
  BG_T0[$name]=$(date +%s)
  ( set +e; nice -n 19 "$@" >"$LOGS/$name.log" 2>&1; echo $? >"$LOGS/$name.rc"; date +%s >"$LOGS/$name.end" ) &
  BG_PID[$name]=$!
  printf -- '--- background job %s started: %s\n' "$name" "$*"
}

join() {
  local name="$1" rc s
  wait "${BG_PID[$name]}" || true
  unset "BG_PID[$name]"
  rc=$(cat "$LOGS/$name.rc" 2>/dev/null || echo 1)
  s=$(( $(cat "$LOGS/$name.end" 2>/dev/null || date +%s) - BG_T0[$name] ))
  printf -- '--- background job %s: its log\n' "$name"
  cat "$LOGS/$name.log"
  STAGE_NAMES+=("  $name (background, from start to end)")
  STAGE_SECONDS+=("$s")
  printf -- '--- background job %s: exit %s after %s\n' "$name" "$rc" "$(mmss "$s")"
  [ "$rc" = 0 ] || { echo "background job $name failed (exit $rc)" >&2; return 1; }
}

stage_summary() {
  local rc=$? i pid
  for pid in "${BG_PID[@]}"; do kill_tree "$pid"; done
  if [ -n "$STAGE_NAME" ]; then
    STAGE_NAMES+=("$STAGE_NAME (FAILED)")
    STAGE_SECONDS+=("$(( $(date +%s) - STAGE_T0 ))")
  fi
  printf '\n=== stage times (background jobs overlap the stages they ran beside)\n'
  printf '| %-72s | %12s |\n' stage time
  printf '|%s|%s|\n' "$(printf -- '-%.0s' {1..74})" "$(printf -- '-%.0s' {1..14})"
  for i in "${!STAGE_NAMES[@]}"; do
    printf '| %-72s | %12s |\n' "${STAGE_NAMES[$i]}" "$(mmss "${STAGE_SECONDS[$i]}")"
  done
  printf '| %-72s | %12s |\n' "whole run (exit $rc)" "$(mmss $(( $(date +%s) - RUN_T0 )))"
  return "$rc"
}
