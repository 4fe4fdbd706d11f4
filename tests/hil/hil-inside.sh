#!/bin/sh
# The HIL suite, on a machine where vcan0 is up (the host, or user-mode Linux).
#   hil-inside.sh BIN_DIR
set -u
BIN_DIR=$1
cd "$(dirname "$0")/../.." || exit 1
echo "hil: $(ip -brief link show vcan0 2>&1)"
start=$(date +%s)
if [ -n "${SKETCHBOT_HIL_GROUP:-}" ]; then
  "$BIN_DIR/test_hil" -c -v -g "$SKETCHBOT_HIL_GROUP"
else
  "$BIN_DIR/test_hil" -c -v
fi
rc=$?
echo "hil: suite took $(( $(date +%s) - start )) s, exit code $rc"
exit $rc
