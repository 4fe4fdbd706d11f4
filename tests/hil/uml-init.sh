#!/bin/sh
# PID 1 inside user-mode Linux (run-hil.sh): vcan0 up, the HIL suite run, results to the host.
PATH=/usr/sbin:/usr/bin:/sbin:/bin
export PATH
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t tmpfs tmpfs /dev/shm 2>/dev/null
OUT=$SKETCHBOT_HIL_OUT
M=/usr/lib/uml/modules/$(uname -r)/kernel
{
  for mod in net/can/can.ko net/can/can-raw.ko drivers/net/can/dev/can-dev.ko \
             drivers/net/can/vcan.ko; do
    insmod "$M/$mod" || echo "uml-init: insmod $mod failed"
  done
  ip link add dev vcan0 type vcan && ip link set up vcan0 && echo "uml-init: vcan0 up ($(uname -r))"
  "$SKETCHBOT_HIL_DIR/hil-inside.sh" "$SKETCHBOT_HIL_BIN"
  echo $? >"$OUT/rc.tmp"
} >"$OUT/log" 2>&1
mv "$OUT/rc.tmp" "$OUT/rc"
sync
# Power off. Not `halt`: a minimal Debian has no init system and so no halt command; the
# kernel's own power-off request needs nothing installed.
echo o >/proc/sysrq-trigger
sleep 5
