# The `can` tier: SocketCAN on a real kernel with vcan (the VM harness of tests/vm/ runs `ctest -L can` inside a
# qemu guest; this machine's kernel has no AF_CAN, so the default run, -L 'unit|replay|hil|external', leaves it out).
# IMURT_STATIC_CAN_TESTS=ON links the test programs statically for a busybox initramfs.
imurt_add_subfolders()
