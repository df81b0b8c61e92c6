#!/usr/bin/env bash
# dipe's one entry point. From a fresh clone (Python 3.11 and git are all it needs):
#   ./run.sh repro   # set up .venv if needed, then the default pipeline: `python -m dipe repro`
#                    # (`dvc repro` with the training stages side by side, --jobs N)
#   ./run.sh test    # set up .venv if needed, then `pytest` (unit, notebook --nbval, end-to-end)
#   ./run.sh setup   # only create/refresh the environment
#   ./run.sh <cmd>   # run any command inside the environment, e.g. ./run.sh dvc metrics show
#                    # (./run.sh dvc status alone: python -m dipe status, the default pipeline's
#                    # stale stages and the study's count; any other dvc status goes to DVC)
# The environment is reused while requirements.txt and pyproject.toml are unchanged.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

VENV=${DIPE_VENV:-.venv}
PY=${PYTHON:-}
if [ -z "$PY" ]; then
  for candidate in python3.11 python3 python; do
    if command -v "$candidate" >/dev/null 2>&1; then PY=$candidate; break; fi
  done
fi
[ -n "$PY" ] || { echo "run.sh: no python3 found; install Python 3.11" >&2; exit 1; }

setup() {
  local stamp="$VENV/.dipe-installed"
  local want
  want=$(cat requirements.txt pyproject.toml | "$PY" -c 'import hashlib,sys; print(hashlib.sha256(sys.stdin.buffer.read()).hexdigest())')
  if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ] && [ -x "$VENV/bin/python" ]; then
    return 0
  fi
  "$PY" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "run.sh: Python >= 3.11 is required, found " + sys.version.split()[0])'
  echo "run.sh: setting up $VENV (first run, or requirements changed)..." >&2
  [ -x "$VENV/bin/python" ] || "$PY" -m venv "$VENV"
  "$VENV/bin/python" -m pip install --quiet --upgrade pip
  "$VENV/bin/python" -m pip install --quiet -r requirements.txt
  "$VENV/bin/python" -m pip install --quiet --no-deps --no-build-isolation -e .
  "$VENV/bin/python" -m ipykernel install --sys-prefix --name python3 >/dev/null
  echo "$want" > "$stamp"
}

export PATH="$PWD/$VENV/bin:$PATH"  # dvc stages find papermill, python and dvc of the environment
cmd=${1:-}
[ $# -gt 0 ] && shift
case "$cmd" in
  setup) setup ;;
  repro) setup; exec "$VENV/bin/python" -m dipe repro "$@" ;;
  test)  setup; exec "$VENV/bin/python" -m pytest "$@" ;;
  dvc)   setup  # `./run.sh dvc status` alone: the default pipeline's stale stages and the study's count
         if [ "$*" = "status" ]; then exec "$VENV/bin/python" -m dipe status; fi
         exec dvc "$@" ;;
  "")    sed -n '2,10p' "$0"; exit 2 ;;
  *)     setup; exec "$cmd" "$@" ;;
esac
