#!/usr/bin/env bash
# Install Debian's `chromium` (the headless browser the HTML report test opens its page in) when
# it is missing. Needs root (apt-get); every apt step runs under a timeout so a stuck mirror
# fails the step instead of hanging CI. Prints the browser's path.
set -euo pipefail
if ! command -v chromium >/dev/null; then
  if [[ $(id -u) -ne 0 ]]; then
    echo "chromium is missing and installing it needs root (apt-get install chromium)" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  timeout 300 apt-get update -q >/dev/null
  timeout 900 apt-get install -y -q --no-install-recommends chromium >/dev/null
fi
command -v chromium
