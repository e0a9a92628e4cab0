#!/usr/bin/env bash
# Creates .venv at the repo root when missing and installs rp1m-bench with everything it needs,
# system packages included. Safe to rerun: it only reinstalls when pyproject.toml changed.
set -euo pipefail
cd "$(dirname "$0")/.."

# robopianist's pyaudio builds from source against PortAudio; its synthesizer needs FluidSynth;
# the leaderboard page's test runs in a real headless browser (chromium); MuJoCo renders offscreen with EGL;
# torch.compile (the DroQ update) builds its kernels with g++.
SYSTEM_PACKAGES=(portaudio19-dev libfluidsynth3 chromium libegl1 libgl1-mesa-dri g++)
missing=()
for pkg in "${SYSTEM_PACKAGES[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if ((${#missing[@]})); then
  echo "bootstrap: installing system packages: ${missing[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

PYTHON="${PYTHON:-python3.11}"
command -v "$PYTHON" >/dev/null || PYTHON=python3
if [ ! -x .venv/bin/python ]; then
  echo "bootstrap: creating .venv with $($PYTHON --version)"
  "$PYTHON" -m venv .venv
fi

stamp=.venv/.rp1m-installed
want="$(cat pyproject.toml plugins/lerobot_policy_rp1m/pyproject.toml | sha1sum | cut -d' ' -f1)"
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "bootstrap: installing rp1m-bench into .venv (first time: a few minutes; lerobot brings torch)"
  log=.venv/install.log
  if ! { .venv/bin/python -m pip install --upgrade pip && .venv/bin/python -m pip install -e ".[rl,test]" \
      && .venv/bin/python -m pip install --no-deps -e plugins/lerobot_policy_rp1m; } >"$log" 2>&1 \
    || ! .venv/bin/python -c "import rp1m_bench.env, rp1m_bench.evaluation" >>"$log" 2>&1; then
    tail -30 "$log" >&2
    echo "bootstrap: install failed; full log in $log" >&2
    exit 1
  fi
  echo "$want" > "$stamp"
fi
