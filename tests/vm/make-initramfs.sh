#!/bin/sh
# Builds the test VM's initramfs: busybox-static, tests/vm/init, and the modules the guest needs before it can reach
# the host tree (virtio-pci, 9p over virtio, virtio-serial), in dependency order (modprobe --show-depends). Every
# other module a test needs is loaded later by modprobe from the host tree, which holds the same kernel's modules.
# Usage: make-initramfs.sh KERNEL_RELEASE OUTPUT
set -eu
kver=$1
out=$2
here=$(cd "$(dirname "$0")" && pwd)
busybox=/bin/busybox
[ -x "$busybox" ] || { echo "make-initramfs: $busybox missing (Debian package busybox-static)" >&2; exit 1; }
[ -d "/lib/modules/$kver" ] || { echo "make-initramfs: /lib/modules/$kver missing (Debian package linux-image-amd64)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$tmp/bin" "$tmp/dev" "$tmp/proc" "$tmp/sys" "$tmp/host" "$tmp/lib/modules"
cp "$busybox" "$tmp/bin/busybox"
for a in sh mount insmod cat chroot poweroff echo mkdir; do ln -s busybox "$tmp/bin/$a"; done
: >"$tmp/modorder"
for m in virtio_pci 9pnet_virtio 9p virtio_console; do
  modprobe -S "$kver" --show-depends "$m" | awk '$1 == "insmod" { print $2 }'
done | awk '!seen[$0]++' | while read -r ko; do
  cp "$ko" "$tmp/lib/modules/"
  basename "$ko" >>"$tmp/modorder"
done
cp "$here/init" "$tmp/init"
chmod +x "$tmp/init"
(cd "$tmp" && find . | cpio -o -H newc --quiet | gzip -1) >"$out.tmp"
mv "$out.tmp" "$out"
