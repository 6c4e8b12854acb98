# imurtd configuration (docs/daemon.md, "Configuration"). Check it with: imurtd --check-config FILE
imus:
  - port: /dev/imu              # serial port (udev symlink, see 99-imurt.rules); can: is reserved for CAN
    rate: 400                   # Hz
    namespace: imu              # topics rt/imu/data_raw (ROS /imu/data_raw)
    frame_id: imu_link
    rt_priority: 80             # SCHED_FIFO of the real-time loop; 0: normal scheduling
    cpu: -1                     # pin the driver and RT threads; -1: none
    threads: 1                  # 1: corrector on the driver thread (least CPU); 2: on its own RT thread
    read_period_ms: 0           # 0: wake for every frame; N: read every N ms (less CPU, up to N ms more latency)
    noise:                      # white-noise densities (Allan N, e.g. from `imurt allan`): the covariances
      gyro: [1.7e-4, 1.7e-4, 1.7e-4]      # rad/s/sqrt(Hz)
      accel: [1.2e-3, 1.2e-3, 1.2e-3]     # m/s^2/sqrt(Hz)
    # outputs: [quaternion, mag, temperature]   # also rt/imu/data (orientation), rt/imu/mag, rt/imu/temperature
    # recording:                # rolling raw capture, replayable by `imurt replay`
    #   directory: /var/lib/imurt         # the unit's StateDirectory
    #   max_file_bytes: 67108864
    #   max_file_seconds: 3600
    #   max_files: 24
publication:
  network: loopback             # loopback (default), auto, or the robot network's interface (eth0 / 192.168.1.10)
  # domain_id: 0                # default: ROS_DOMAIN_ID, else 0
  depth: 50                     # keep-last history of the sample writers
socket: /run/imurt/imurt.sock   # JSON lines for imurt echo / imurt monitor; "" for none
