# Sourced by the test scripts (make test runs them):
#
#   need_tools "<step>" "<how to install>" TOOL...  || exit 0
#
# returns 0 when every TOOL is on PATH. Otherwise it prints one line,
#   SKIPPED <step>: <tool> not installed (<how to install>)
# and returns 1, so the step is skipped and `make test` goes on. CI installs
# every tool and sets JETSHAPE_REQUIRE_ALL_TOOLS=1 (.ci/run): there a missing
# tool fails the run instead, so nothing is skipped unnoticed.
need_tools() {
  local step="$1" hint="$2" tool
  shift 2
  for tool in "$@"; do
    command -v "$tool" >/dev/null 2>&1 && continue
    skip_step "$step" "$tool not installed ($hint)"
    return 1
  done
}

# skip_step "<step>" "<reason>": the one SKIPPED line, or the failure under JETSHAPE_REQUIRE_ALL_TOOLS=1.
skip_step() {
  if [[ "${JETSHAPE_REQUIRE_ALL_TOOLS:-0}" == 1 ]]; then
    echo "FAIL $1: $2, and JETSHAPE_REQUIRE_ALL_TOOLS=1 allows no skipped step"
    exit 1
  fi
  echo "SKIPPED $1: $2"
}
