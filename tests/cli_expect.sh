# Sourced by the command-line tests (VIBRODEM set): fail, and expect STATUS FRAGMENT... -- ARGS,
# which runs vibrodem ARGS (at most 30 s: a hang fails) and wants the exit status and every
# fragment in its standard error.
fail() { echo "FAIL: $*"; exit 1; }

expect() {
  local want=$1; shift
  local fragments=()
  while [ "$1" != "--" ]; do fragments+=("$1"); shift; done
  shift
  timeout 30 "$VIBRODEM" "$@" > out.log 2> err.log < /dev/null
  local rc=$?
  [ "$rc" = "$want" ] || fail "vibrodem $*: exit status $rc, expected $want ($(tail -1 err.log))"
  for f in "${fragments[@]}"; do
    grep -qF -- "$f" err.log || fail "vibrodem $*: the error lacks '$f': $(cat err.log)"
  done
}
