#!/bin/sh
# The guest agent of the test VM (tests/support/vm.hpp), run by tests/vm/init chrooted into the host's tree.
# It reads commands from the virtio-serial port named imurt.ctl, one per line: "<id> <shell command>", runs each with
# /bin/sh -c, stdout and stderr into SCRATCH/<id>.out and SCRATCH/<id>.err, and answers "done <id> <exit status>".
# Its first line is "ready <kernel release>". The host ends it by closing the port or sending "0 exit".
scratch=$1
# SYSTEMD_IGNORE_CHROOT: udevadm and udevd refuse to act in a chroot; here the chroot is the whole guest system.
export PATH=/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin HOME=/tmp LC_ALL=C.UTF-8 SYSTEMD_IGNORE_CHROOT=1
port=
for n in /sys/class/virtio-ports/*/name; do
  [ "$(cat "$n" 2>/dev/null)" = imurt.ctl ] && port=/dev/$(basename "$(dirname "$n")")
done
if [ -z "$port" ]; then
  echo "guest-agent: no virtio-serial port named imurt.ctl" >&2
  exit 1
fi
exec 3<>"$port"
echo "ready $(uname -r)" >&3
while IFS= read -r line <&3; do
  id=${line%% *}
  cmd=${line#* }
  [ "$cmd" = exit ] && break
  /bin/sh -c "$cmd" >"$scratch/$id.out" 2>"$scratch/$id.err" </dev/null
  echo "done $id $?" >&3
done
exit 0
