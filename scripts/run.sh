#!/usr/bin/env bash
# Run a command inside the project's environment (install/setup.bash, localhost-only DDS).
set -eo pipefail
cd "$(dirname "$0")/.."
# shellcheck disable=SC1091
source scripts/env.sh
exec "$@"
