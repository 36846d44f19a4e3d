#!/usr/bin/env bash
# Installs the optional packages used only by the gallery's headless-browser test
# (tests/test_gallery.cpp, GalleryBrowser.*): Debian's `chromium`. Without it those tests
# are skipped. Idempotent; run as root (or with sudo available).
# Usage: scripts/install-gallery-test-deps.sh
set -euo pipefail

PACKAGES=(
  chromium               # headless screenshot + DOM check of output/index.html
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-gallery-test-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else
    echo "install-gallery-test-deps: need root (or sudo) to install: ${missing[*]}" >&2; exit 1
  fi
fi

echo "install-gallery-test-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
